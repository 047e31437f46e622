// The gas half of the driver: set-up of the cell halo, gas solver and coupling state, one
// coupling step, and the gas parts of outputs, checkpoints and run.json. Nothing here runs
// (and no PETSc object exists) when the case has no gas block.
#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "ccdm/core/error.hpp"
#include "ccdm/diagnostics/diagnostics.hpp"
#include "ccdm/io/snapshot.hpp"
#include "ccdm/parallel/collectives.hpp"
#include "ccdm/parallel/particle_exchange.hpp"
#include "ccdm/parallel/partitioner.hpp"
#include "driver.hpp"

namespace ccdm::sim {

Driver::~Driver() {
  gas_.reset();
  halo_.reset();
  if (petsc_started_) gas::petsc_finalize();
}

void Driver::build_gas_on_partition() {
  // Halo width 2: a particle may drift up to skin/2 out of its owner's cells between
  // migrations, and its trilinear / divided-volume stencil reaches one cell further.
  gas_.reset();  // the solver refers to the halo
  halo_ = std::make_unique<parallel::CellHalo>(exchange_->partition(), 2, comm_, periodic_);
  gas::GasParams prm = gas::GasParams::from_case(c_);
  prm.source = false;  // the particle-fluid force: beta and u_s (coupling.hpp); no other source
  gas_ = std::make_unique<gas::GasSolver>(prm, *halo_, comm_);
  local_of_global_.resize(std::size_t(grid_.count()));
  for (std::int64_t g = 0; g < grid_.count(); ++g) local_of_global_[std::size_t(g)] = halo_->local_of_global(g);
  map_.grid = grid_;
  map_.local_of_global = local_of_global_.data();
  map_.n_local = std::size_t(halo_->n_local());
  map_.n_owned = std::size_t(halo_->n_owned());
  map_.periodic = periodic_;
}

void Driver::setup_gas() {
  if (!gas_enabled_) return;
  gas::petsc_initialize(opts_.petsc_args);
  petsc_started_ = true;
  build_gas_on_partition();
  coupling_ = std::make_unique<coupling::Coupling>(c_);
  if (!restored_gas_.empty()) {
    gas::GasState st;
    const std::size_t no = map_.n_owned;
    for (auto& f : restored_gas_) {
      if (f.name == "coupling_eps_prev" || f.name == "coupling_dmean_prev") {
        auto& dst = f.name == "coupling_eps_prev" ? eps_prev_ : dmean_prev_;
        dst.assign(map_.n_local, 0.0);
        std::copy(f.values.begin(), f.values.begin() + std::ptrdiff_t(no), dst.begin());
        halo_->update_ghosts(dst);
        continue;
      }
      st.cell_fields.push_back({f.name, std::move(f.values)});
    }
    for (const auto& [k, v] : restored_scalars_)
      if (k.rfind("gas:", 0) == 0) st.scalars.emplace_back(k.substr(4), v);
    if (auto it = restored_scalars_.find("coupling_have_prev"); it != restored_scalars_.end())
      have_prev_ = it->second != 0.0;
    gas_->set_state(st);
    restored_gas_.clear();
  }
}

// The owned cells of a halo are in ascending global order (CellHalo), which is the order
// parallel::redistribute_cells reads and writes.
void Driver::repartition_gas(const std::vector<int>& old_owner) {
  const std::vector<int>& new_owner = exchange_->partition().owner;
  const std::size_t no_old = map_.n_owned;
  // Everything per cell that outlives this step, packed cell-major under the old partition:
  // the gas state, the previous coupling field, the last good copies of both (for a failure
  // checkpoint) and the fluid force per cell of the last coupling (for snapshots).
  std::vector<std::vector<double>*> cols;
  gas::GasState st = gas_->state();
  for (auto& f : st.cell_fields) cols.push_back(&f.values);
  const bool good = !good_gas_.cell_fields.empty();
  if (good)
    for (auto& f : good_gas_.cell_fields) cols.push_back(&f.values);
  std::vector<Vec3> force(map_.n_local);
  if (forces_.total.size() == map_.n_local) force = forces_.total;
  halo_->reduce_to_owners(force);
  std::vector<double> extra[7];
  const std::vector<double>* prev_src[4] = {&eps_prev_, &dmean_prev_, &good_eps_prev_, &good_dmean_prev_};
  for (int k = 0; k < 4; ++k) {
    extra[k].assign(no_old, 0.0);
    if (prev_src[k]->size() >= no_old) std::copy_n(prev_src[k]->begin(), no_old, extra[k].begin());
  }
  for (int a = 0; a < 3; ++a) {
    extra[4 + a].resize(no_old);
    for (std::size_t c = 0; c < no_old; ++c) extra[4 + a][c] = force[c][a];
  }
  for (auto& e : extra) cols.push_back(&e);
  const int width = int(cols.size());
  std::vector<double> packed(no_old * std::size_t(width));
  for (std::size_t c = 0; c < no_old; ++c)
    for (int k = 0; k < width; ++k) packed[c * std::size_t(width) + std::size_t(k)] = (*cols[std::size_t(k)])[c];
  const std::vector<double> moved = parallel::redistribute_cells(old_owner, new_owner, packed, width, comm_);

  build_gas_on_partition();
  const std::size_t no = map_.n_owned, nl = map_.n_local;
  CCDM_CHECK(moved.size() == no * std::size_t(width), "repartition_gas: moved cells do not match the new partition");
  for (int k = 0; k < width; ++k) {
    std::vector<double>& col = *cols[std::size_t(k)];
    col.resize(no);
    for (std::size_t c = 0; c < no; ++c) col[c] = moved[c * std::size_t(width) + std::size_t(k)];
  }
  gas_->set_state(st);
  std::vector<double>* prev_dst[4] = {&eps_prev_, &dmean_prev_, &good_eps_prev_, &good_dmean_prev_};
  for (int k = 0; k < 4; ++k) {
    if (prev_dst[k]->empty()) continue;  // never set (no coupling step yet, or no good copy)
    prev_dst[k]->assign(nl, 0.0);
    std::copy_n(extra[k].begin(), no, prev_dst[k]->begin());
    halo_->update_ghosts(*prev_dst[k]);
  }
  forces_.total.assign(nl, Vec3{});  // owners hold the sums, ghosts nothing (write_gas_fields sums again)
  forces_.drag.clear();              // not kept by the driver (particle_forces with cell_drag = false)
  for (std::size_t c = 0; c < no; ++c) forces_.total[c] = {extra[4][c], extra[5][c], extra[6][c]};
  fields_.eps.clear();  // the per-cell coupling fields are recomputed from the particles when next needed
}

// deposit -> halo sums -> cell fields, with (or without) the previous gas field.
void Driver::update_cell_fields(bool with_prev) {
  coupling::PreviousField prev;
  if (with_prev && have_prev_) {
    prev.eps = eps_prev_.data();
    prev.u = gas_->cell_velocity().data();
    prev.d_mean = dmean_prev_.data();
  }
  {
    CpuTimer cpu(cpu_compute_);  // per-particle work: part of the load-balance measure
    coupling::deposit(*coupling_, store_, map_, prev, moments_);
  }
  // Halo sums of all moments in one message each way (they are part of the coupling time):
  // pack the fields cell-major into one buffer, sum ghosts into owners, copy back to ghosts.
  // Without ghost cells (one rank) there is nothing to sum.
  if (halo_->size() > 1 || halo_->n_local() != halo_->n_owned()) {
    const std::size_t nl = map_.n_local;
    int width = 0;
    moments_.for_each_field([&](const char*, double*, int ncomp) { width += ncomp; });
    halo_buffer_.resize(nl * std::size_t(width));
    int off = 0;
    moments_.for_each_field([&](const char*, double* data, int ncomp) {
      for (std::size_t l = 0; l < nl; ++l)
        for (int k = 0; k < ncomp; ++k)
          halo_buffer_[l * std::size_t(width) + std::size_t(off + k)] = data[l * std::size_t(ncomp) + std::size_t(k)];
      off += ncomp;
    });
    halo_->reduce_to_owners(halo_buffer_.data(), width);
    halo_->update_ghosts(halo_buffer_.data(), width);
    off = 0;
    moments_.for_each_field([&](const char*, double* data, int ncomp) {
      for (std::size_t l = 0; l < nl; ++l)
        for (int k = 0; k < ncomp; ++k)
          data[l * std::size_t(ncomp) + std::size_t(k)] = halo_buffer_[l * std::size_t(width) + std::size_t(off + k)];
      off += ncomp;
    });
  }
  coupling::cell_fields(*coupling_, moments_, map_, with_prev && have_prev_ ? gas_->cell_velocity().data() : nullptr,
                        fields_);
}

// One coupling step: particles -> cells, gas solve, cells -> particles (coupling.hpp recipe).
void Driver::couple(const Phase& phase) {
  {
    ScopedTimer t(timers_.coupling);
    if (!have_prev_) {
      // First gas step: the voidage of the packing itself is the previous field.
      update_cell_fields(false);
      eps_prev_ = fields_.eps;
      dmean_prev_ = fields_.d_mean;
      have_prev_ = true;
    }
    update_cell_fields(true);
    const std::size_t nl = map_.n_local;
    auto& eps = gas_->voidage();
    auto& beta = gas_->beta();
    auto& us = gas_->particle_velocity();
    for (std::size_t l = 0; l < nl; ++l) {
      eps[l] = fields_.eps[l];
      beta[l] = fields_.beta[l];
      us[l] = fields_.u_s[l];
    }
    clipped_cells_ += fields_.n_clipped_owned;
  }
  {
    ScopedTimer t(timers_.gas);
    last_gas_ = gas_->step(dt_ * c_.gas->coupling_interval, phase.inlet_velocity, phase.inlet_ramp);
    ++gas_steps_;
    ksp_iterations_ += last_gas_.ksp_iterations;
    max_rel_mass_residual_ = std::max(max_rel_mass_residual_, last_gas_.relative_mass_residual);
  }
  {
    ScopedTimer t(timers_.coupling);
    CpuTimer cpu(cpu_compute_);
    last_report_ = coupling::particle_forces(*coupling_, store_, map_, fields_, gas_->cell_velocity().data(),
                                             gas_->pressure_gradient().data(), forces_, /*cell_drag=*/false);
    eps_prev_ = fields_.eps;
    dmean_prev_ = fields_.d_mean;
  }
}

double Driver::current_pressure_drop() {
  if (!gas_enabled_ || phase_ >= int(c_.phases.size()) || !c_.phases[std::size_t(phase_)].gas)
    return std::numeric_limits<double>::quiet_NaN();
  return gas_->pressure_drop();
}

io::SnapshotInfo Driver::write_gas_fields() {
  if (fields_.eps.size() != map_.n_local) update_cell_fields(false);
  const std::size_t no = map_.n_owned;
  std::vector<std::int64_t> owned(halo_->global_of_local().begin(),
                                  halo_->global_of_local().begin() + std::ptrdiff_t(no));
  // Particle-fluid force per unit volume: ghost contributions summed into the owners.
  std::vector<Vec3> force(map_.n_local);
  if (forces_.total.size() == map_.n_local) force = forces_.total;
  halo_->reduce_to_owners(force);
  const double inv_dv = 1.0 / grid_.cell_volume();
  for (auto& f : force) f = f * inv_dv;
  std::vector<double> eps(fields_.eps.begin(), fields_.eps.begin() + std::ptrdiff_t(no));
  std::vector<double> count(fields_.count.begin(), fields_.count.begin() + std::ptrdiff_t(no));
  std::vector<double> p(gas_->pressure().begin(), gas_->pressure().begin() + std::ptrdiff_t(no));
  std::vector<Vec3> u(gas_->cell_velocity().begin(), gas_->cell_velocity().begin() + std::ptrdiff_t(no));
  force.resize(no);
  std::vector<io::CellField> fields{io::CellField::scalar("voidage", eps), io::CellField::vector("gas_velocity", u),
                                    io::CellField::scalar("pressure", p), io::CellField::vector("fluid_force", force),
                                    io::CellField::scalar("particle_count", count)};
  return io::write_fields(io::fields_file_name(out_, step_), grid_, owned, fields, time_, step_, comm_);
}

void Driver::gas_checkpoint_fields(std::vector<std::int64_t>& owned_cells, std::vector<io::CellField>& fields,
                                   io::SimState& st, bool last_good) {
  owned_cells.clear();
  fields.clear();
  ckpt_buffers_.clear();
  if (!gas_enabled_) return;
  const std::size_t no = map_.n_owned;
  owned_cells.assign(halo_->global_of_local().begin(), halo_->global_of_local().begin() + std::ptrdiff_t(no));
  const gas::GasState gs = last_good ? good_gas_ : gas_->state();
  for (const auto& f : gs.cell_fields) ckpt_buffers_.push_back(f.values);
  const auto& ep = last_good ? good_eps_prev_ : eps_prev_;
  const auto& dp = last_good ? good_dmean_prev_ : dmean_prev_;
  const bool hp = last_good ? good_have_prev_ : have_prev_;
  ckpt_buffers_.emplace_back(no, 1.0);
  ckpt_buffers_.emplace_back(no, 0.0);
  if (hp) {
    std::copy(ep.begin(), ep.begin() + std::ptrdiff_t(no), ckpt_buffers_[ckpt_buffers_.size() - 2].begin());
    std::copy(dp.begin(), dp.begin() + std::ptrdiff_t(no), ckpt_buffers_.back().begin());
  }
  std::size_t k = 0;
  for (const auto& f : gs.cell_fields) fields.push_back(io::CellField::scalar(f.name, ckpt_buffers_[k++]));
  fields.push_back(io::CellField::scalar("coupling_eps_prev", ckpt_buffers_[k++]));
  fields.push_back(io::CellField::scalar("coupling_dmean_prev", ckpt_buffers_[k++]));
  for (const auto& [name, v] : gs.scalars) st.extra["gas:" + name] = v;
  st.extra["coupling_have_prev"] = hp ? 1.0 : 0.0;
}

void Driver::save_gas_good() {
  if (!gas_enabled_) return;
  good_gas_ = gas_->state();
  good_eps_prev_ = eps_prev_;
  good_dmean_prev_ = dmean_prev_;
  good_have_prev_ = have_prev_;
}

void Driver::add_gas_run_json(nlohmann::json& j, std::int64_t clipped) const {
  if (!gas_enabled_) {
    j["gas"] = "off: no gas block";
    return;
  }
  nlohmann::json g;
  g["steps"] = gas_steps_;
  g["ksp_iterations_total"] = ksp_iterations_;
  g["ksp_iterations_per_step"] = gas_steps_ > 0 ? double(ksp_iterations_) / double(gas_steps_) : 0.0;
  g["last_ksp_iterations"] = last_gas_.ksp_iterations;
  g["max_relative_mass_residual"] = max_rel_mass_residual_;
  g["voidage_clipped_cell_steps"] = clipped;
  g["cells"] = {grid_.n[0], grid_.n[1], grid_.n[2]};
  // profiling builds (CCDM_GAS_PHASE_TIMERS): the gas timer split by the step's phases, in
  // proportion to their TSC ticks (this rank; us per step, over the solver's life)
  const auto phases = gas::detail::phase_ticks(*gas_);
  double ticks = 0;
  for (const auto& ph : phases) ticks += ph.second;
  if (ticks > 0 && gas_steps_ > 0) {
    nlohmann::json ph;
    for (const auto& [name, t] : phases) ph[name] = 1e6 * timers_.gas * (t / ticks) / double(gas_steps_);
    g["phase_us_per_step"] = ph;
  }
  j["gas"] = g;
}

}  // namespace ccdm::sim
