// The simulation driver: owns all state of a run and runs the case's phases (SPEC.md).
//
// Per DEM step (DESIGN.md):
//   integrate_first_half -> [rebuild: migrate + ghosts + neighbour list | forward ghosts]
//   -> contact forces -> [every coupling_interval steps, gas on: deposit, halo sums, gas solve,
//   particle-fluid forces] -> integrate_second_half -> health check -> outputs
// (the second half kick is done in the next step's first-half pass when no health check or
// output reads the velocities in between: Driver::complete_step)
//
// Exact restarts: a checkpoint holds the state at the end of a step, including the forces of
// that step (velocity Verlet's next half kick uses them). After writing a checkpoint the run
// forces a neighbour rebuild at the next step, and a restarted run does the same, so both
// continue through the identical sequence of operations.
#include "ccdm/sim/simulation.hpp"

#include <fmt/format.h>
#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <numbers>
#include <thread>

#include "ccdm/case/load.hpp"
#include "ccdm/core/error.hpp"
#include "ccdm/dem/contact_forces.hpp"
#include "ccdm/dem/contact_model.hpp"
#include "ccdm/dem/health.hpp"
#include "ccdm/dem/insertion.hpp"
#include "ccdm/dem/integrator.hpp"
#include "ccdm/dem/neighbor_list.hpp"
#include "ccdm/dem/time_scales.hpp"
#include "ccdm/dem/walls.hpp"
#include "ccdm/diagnostics/diagnostics.hpp"
#include "ccdm/io/checkpoint.hpp"
#include "ccdm/io/run_files.hpp"
#include "ccdm/io/snapshot.hpp"
#include "ccdm/io/xdmf.hpp"
#include "ccdm/parallel/collectives.hpp"
#include "ccdm/parallel/particle_exchange.hpp"
#include "ccdm/parallel/partitioner.hpp"
#include "driver.hpp"
#include "progress.hpp"

#ifndef CCDM_VERSION
#define CCDM_VERSION "unknown"
#endif
#include "ccdm_git_revision.hpp"  // CCDM_GIT_REVISION, written at build time

namespace ccdm {

namespace {
volatile std::sig_atomic_t g_stop_signal = 0;
extern "C" void on_stop_signal(int sig) { g_stop_signal = sig; }

namespace fs = std::filesystem;
}  // namespace

namespace sim {

namespace {
// The step rule of the case inspection (src/case/inspect.cpp, PHYSICS.md 1.4) at impact speed
// v: time.dt <= 0.2 x the smallest Rayleigh time and <= 1/10 of the smallest collision time of
// any species pair or species-wall contact (Hertz: t_c ~ v^(-1/5); linear spring: no v).
struct StepRule {
  double safe_dt = 0;         // the largest step the rule allows
  double collision_time = 0;  // smallest collision time at speed v
};
StepRule step_rule(const Case& c, double v) {
  StepRule r{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  v = std::max(v, 1e-3);
  auto mass = [&](const Species& s) {
    return c.materials[std::size_t(s.material)].density * std::numbers::pi / 6.0 * s.diameter * s.diameter * s.diameter;
  };
  auto inv_e = [&](const Material& m) { return (1 - m.poisson_ratio * m.poisson_ratio) / m.youngs_modulus; };
  auto tc = [&](double m_eff, double r_eff, double e_eff) {
    return c.contact.model == ContactModel::linear_spring_dashpot
               ? std::numbers::pi * std::sqrt(m_eff / c.contact.normal_stiffness)
               : input::hertz_collision_time(m_eff, r_eff, e_eff, v);
  };
  const Material& wall = c.materials[std::size_t(c.wall_material)];
  for (std::size_t i = 0; i < c.species.size(); ++i) {
    const Species& si = c.species[i];
    const Material& mi = c.materials[std::size_t(si.material)];
    r.safe_dt = std::min(
        r.safe_dt, 0.2 * input::rayleigh_time(0.5 * si.diameter, mi.density, mi.youngs_modulus, mi.poisson_ratio));
    const double ri = 0.5 * si.diameter, ma = mass(si);
    for (std::size_t j = i; j < c.species.size(); ++j) {
      const Species& sj = c.species[j];
      const double rj = 0.5 * sj.diameter, mb = mass(sj);
      r.collision_time =
          std::min(r.collision_time, tc(ma * mb / (ma + mb), ri * rj / (ri + rj),
                                        1.0 / (inv_e(mi) + inv_e(c.materials[std::size_t(sj.material)]))));
    }
    r.collision_time = std::min(r.collision_time, tc(ma, ri, 1.0 / (inv_e(mi) + inv_e(wall))));
  }
  r.safe_dt = std::min(r.safe_dt, r.collision_time / 10);
  return r;
}
}  // namespace

Driver::Driver(const Case& c, const RunOptions& opts) : c_(c), opts_(opts), comm_(MPI_COMM_WORLD) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
  model_ = dem::make_contact_model(c_);
  walls_ = dem::make_walls(c_);
  double d_max = 0;
  for (const auto& s : c_.species) d_max = std::max(d_max, s.diameter);
  skin_ = dem::neighbor_skin(c_);
  cutoff_ = d_max + skin_;
  nlist_ = dem::NeighborList(skin_, dem::has_friction(model_));
  for (int a = 0; a < 3; ++a) periodic_[a] = c_.domain.boundaries[std::size_t(a)] == BoundaryKind::periodic;
  gas_enabled_ = c_.gas_used();
  if (gas_enabled_) {
    grid_ = CellGrid{c_.domain.lo, c_.domain.hi, c_.gas->cells};
  } else {
    grid_ = parallel::make_dem_grid(c_, cutoff_);
  }
  dt_ = c_.dt;
  ts_every_ = std::max<long long>(1, std::llround(c_.output.timeseries_every / dt_));
  snap_every_ = c_.output.snapshot_every > 0 ? std::max<long long>(1, std::llround(c_.output.snapshot_every / dt_)) : 0;
  ckpt_every_ =
      c_.output.checkpoint_every > 0 ? std::max<long long>(1, std::llround(c_.output.checkpoint_every / dt_)) : 0;
  for (const auto& ph : c_.phases) total_steps_ += std::max<long long>(1, std::llround(ph.duration / dt_));
  out_ = opts_.out_dir.empty() ? "runs/" + c_.name : opts_.out_dir;
  if (const char* e = std::getenv("CCDM_INJECT_NAN_STEP")) inject_nan_step_ = std::atoll(e);
}

std::string Driver::phase_name() const {
  return phase_ < int(c_.phases.size()) ? c_.phases[std::size_t(phase_)].name : std::string("end");
}

// ---------------------------------------------------------------------------------------
// Set-up

void Driver::insert_particles() {
  std::vector<dem::InsertedParticle> all;
  std::vector<input::PackedParticle> packed;
  if (c_.insertion.method == InsertionMethod::random) {
    all = dem::random_insertion(c_, c_.insertion.region_lo, c_.insertion.region_hi, c_.insertion.seed);
  } else if (c_.insertion.method == InsertionMethod::file) {
    packed = input::read_packing_csv(c_.insertion.file, c_);
    all.resize(packed.size());
    for (std::size_t i = 0; i < packed.size(); ++i) all[i] = {packed[i].species, packed[i].x};
  }
  // Partition weighted by the particles per cell (every rank holds the same list).
  std::vector<double> weight(std::size_t(grid_.count()), 1.0);
  for (const auto& p : all) weight[std::size_t(grid_.cell_of(p.x))] += 1.0;
  Partition part = parallel::make_partition(grid_, weight, comm_);
  std::size_t n = 0;
  for (const auto& p : all)
    if (part.owner_of_point(p.x) == rank_) ++n;
  store_.resize(n);
  store_.n_owned = n;
  std::size_t k = 0;
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (part.owner_of_point(all[i].x) != rank_) continue;
    store_.id[k] = std::int64_t(i);
    store_.species[k] = all[i].species;
    store_.x[k] = all[i].x;
    if (!packed.empty()) {
      store_.v[k] = packed[i].v;
      store_.omega[k] = packed[i].omega;
    }
    ++k;
  }
  exchange_ =
      std::make_unique<parallel::ParticleExchange>(std::move(part), c_.domain.lo, c_.domain.hi, periodic_, comm_);
}

// Reads a checkpoint. continue_phases: --restart (continue the phase list where it stopped);
// otherwise `insertion: checkpoint` (take the particles only, start the phases anew).
void Driver::restore(const std::string& path, bool continue_phases) {
  // With the same rank count (--restart), reuse the checkpoint's own partition, so that every
  // rank reads back its own block in its own order (bit-identical restart); otherwise start from
  // a uniform partition and rebalance by particles once they are read.
  io::SimState header;
  const io::CheckpointReadInfo head = io::read_checkpoint_header(path, comm_, header);
  Partition part;
  if (continue_phases && head.ranks_written == size_ && header.partition_owner.size() == std::size_t(grid_.count())) {
    part.grid = grid_;
    part.owner = header.partition_owner;
    part.rank = rank_;
    part.size = size_;
  } else {
    std::vector<double> weight(std::size_t(grid_.count()), 1.0);
    part = parallel::make_partition(grid_, weight, comm_);
  }
  ParticleStore loaded;
  loaded.has_wall_history = dem::has_friction(model_);
  std::vector<ContactHistoryEntry> history;
  std::vector<std::int64_t> owned_cells;
  for (std::int64_t g = 0; g < grid_.count(); ++g)
    if (part.owner[std::size_t(g)] == rank_) owned_cells.push_back(g);
  std::vector<io::GasFieldValues> gas_fields;
  io::SimState state;
  const Partition* pp = &part;
  auto owner_of = [pp](const Vec3& x) { return pp->owner_of_point(x); };
  const io::CheckpointReadInfo info =
      io::read_checkpoint(path, comm_, owner_of, loaded, history, owned_cells, gas_fields, state);
  if (!gas_enabled_ || info.gas_cells != grid_.n || !continue_phases) gas_fields.clear();
  store_ = std::move(loaded);
  exchange_ =
      std::make_unique<parallel::ParticleExchange>(std::move(part), c_.domain.lo, c_.domain.hi, periodic_, comm_);
  if (!(continue_phases && info.same_layout) && size_ > 1) {
    // Another rank count, or a new case from a packing: balance the particles per rank.
    const std::vector<int> read_owner = exchange_->partition().owner;
    dem::init_particle_properties(store_, c_);
    const auto w = parallel::particle_cell_weights(grid_, store_, 1.0, comm_);
    parallel::repartition(*exchange_, store_, history, w);
    if (!gas_fields.empty()) {
      // The gas fields were read for the cells of the partition they were read with: move
      // them to the new owners (cell-major, ascending global index on both sides).
      int width = 0;
      for (const auto& f : gas_fields) width += f.components;
      const std::size_t n_read = owned_cells.size();
      std::vector<double> packed(n_read * std::size_t(width));
      int col = 0;
      for (const auto& f : gas_fields) {
        CCDM_CHECK(f.values.size() == n_read * std::size_t(f.components),
                   "restore: gas field " + f.name + " does not match the cells read");
        for (std::size_t i = 0; i < n_read; ++i)
          for (int k = 0; k < f.components; ++k)
            packed[i * std::size_t(width) + std::size_t(col + k)] =
                f.values[i * std::size_t(f.components) + std::size_t(k)];
        col += f.components;
      }
      const std::vector<double> moved =
          parallel::redistribute_cells(read_owner, exchange_->partition().owner, packed, width, comm_);
      const std::size_t n_new = moved.size() / std::size_t(std::max(width, 1));
      col = 0;
      for (auto& f : gas_fields) {
        f.values.assign(n_new * std::size_t(f.components), 0.0);
        for (std::size_t i = 0; i < n_new; ++i)
          for (int k = 0; k < f.components; ++k)
            f.values[i * std::size_t(f.components) + std::size_t(k)] =
                moved[i * std::size_t(width) + std::size_t(col + k)];
        col += f.components;
      }
    }
  }
  if (continue_phases) {
    phase_ = state.phase_index;
    step_ = state.step;
    time_ = state.total_time;
    phase_step_ = std::llround(state.time_in_phase / dt_);
    if (auto it = state.extra.find("rebuilds"); it != state.extra.end()) n_rebuilds_ = std::llround(it->second);
    if (auto it = state.extra.find("repartitions"); it != state.extra.end()) repartitions_ = std::llround(it->second);
    pending_history_ = std::move(history);
    have_pending_history_ = true;
    restored_gas_ = std::move(gas_fields);
    restored_scalars_ = state.extra;
  } else {
    // A new case from a packing: velocities kept, history kept, time starts at 0.
    pending_history_ = std::move(history);
    have_pending_history_ = true;
  }
}

void Driver::setup() {
  const bool restart = !opts_.restart_file.empty();
  if (restart) {
    restore(opts_.restart_file, true);
  } else if (c_.insertion.method == InsertionMethod::checkpoint) {
    restore(c_.insertion.file, false);
  } else {
    insert_particles();
  }
  dem::init_particle_properties(store_, c_);
  dem::enable_wall_history(store_, model_);
  n_global_ = parallel::sum(std::int64_t(store_.n_owned), comm_);
  if (restart) {
    // The state is that at the end of a step that rebuilt the neighbour list (the run forces a
    // rebuild in every step that ends with a checkpoint), so every particle lies in its owner's
    // cells and rebuilding here reproduces that step's ghosts, list and reference positions.
    // (no load-balance check here: the run that wrote the checkpoint made its check at the
    // next step's rebuild, which the restarted run repeats)
    lb_check_off_ = true;
    rebuild(false);
    lb_check_off_ = false;
    --n_rebuilds_;
    fluid_force_on_ = true;
  } else {
    // A new run (also one inserted from another run's checkpoint) starts without fluid forces:
    // the gas, if any, computes them at its first coupling; a stored force of another run
    // must not act (a DEM-only run would otherwise carry it for ever).
    for (auto& ff : store_.fluid_force) ff = Vec3{};
    rebuild(true);
    if (size_ > 1 && !gas_enabled_) balance_work_at_setup();
    last_contact_ = dem::compute_contact_forces(store_, nlist_, model_, walls_, dt_);
  }
  setup_gas();
}

// ---------------------------------------------------------------------------------------
// Neighbour rebuild: migrate owned particles (with their contact history) to their owners,
// rebuild ghosts and the neighbour list.
void Driver::rebuild(bool sort) {
  std::vector<ContactHistoryEntry> history;
  bool history_is_extract = false;  // the list's own history (not a restart's or a rollback's)
  // One rank: no history travels, so the list keeps its own and extracts it only if its rows
  // do not match by index at the build (NeighborList::rebuild_keep_history).
  bool keep_own = false;
  {
    ScopedTimer t(timers_.neighbor);
    CpuTimer cpu(cpu_compute_);
    if (have_pending_history_) {
      history = std::move(pending_history_);
      pending_history_.clear();
      have_pending_history_ = false;
    } else if (nlist_.builds() > 0 && size_ == 1) {
      keep_own = true;
    } else if (nlist_.builds() > 0) {
      history = nlist_.extract_history();
      history_is_extract = true;
    }
  }
  const int every = c_.parallel.rebalance_every;
  const bool check =
      !lb_check_off_ && c_.parallel.rebalance_threshold > 0 && size_ > 1 && n_rebuilds_ > 0 && n_rebuilds_ % every == 0;
  bool repartitioned = false;
  {
    ScopedTimer t(timers_.comm);
    if (check) repartitioned = rebalance_check(history);  // migrates when it repartitions
    if (!repartitioned) exchange_->migrate(store_, history);
  }
  if (sort || repartitioned) {
    ScopedTimer t(timers_.neighbor);
    CpuTimer cpu(cpu_compute_);
    // Sort owned particles by bin for memory locality.
    nlist_.sort_by_bin(store_);
  }
  {
    ScopedTimer t(timers_.comm);
    exchange_->build_ghosts(store_, cutoff_);
  }
  {
    ScopedTimer t(timers_.neighbor);
    CpuTimer cpu(cpu_compute_);
    if (keep_own)
      nlist_.rebuild_keep_history(store_);
    else
      nlist_.build(store_, history, history_is_extract);
  }
  ++n_rebuilds_;
}

// Particle imbalance max/mean over ranks of the particles in each rank's cells (counts: per
// global cell, replicated).
double Driver::particle_imbalance(const std::vector<int>& owner, const std::vector<double>& counts) const {
  const auto pw = parallel::part_weights(owner, counts, size_);
  double mx = 0, sum = 0;
  for (double w : pw) {
    mx = std::max(mx, w);
    sum += w;
  }
  return sum > 0 ? mx * double(size_) / sum : 1.0;
}

// Load-balance check at a neighbour rebuild (collective; before the migration). Measures the
// imbalance of the window since the last check: per-rank compute CPU seconds (contact,
// neighbour, integrate) and particles per rank under the current partition. Above the
// threshold (in the case's measure) a new METIS partition weighted by the particles per cell
// (DEM-only runs with the time measure: by their estimated work) replaces the old one, if it
// lowers the imbalance of those weights by more than 0.02, and the particles migrate with
// their contact history.
bool Driver::rebalance_check(std::vector<ContactHistoryEntry>& history) {
  const double window = cpu_compute_ - cpu_window_start_;
  cpu_window_start_ = cpu_compute_;
  const double gas_window = timers_.gas - gas_window_start_;
  gas_window_start_ = timers_.gas;
  const double time_imb = parallel::imbalance(window, comm_);
  const auto counts = parallel::particle_cell_weights(grid_, store_, 0.0, comm_);
  const double part_imb = particle_imbalance(exchange_->partition().owner, counts);
  ++lb_checks_;
  last_time_imbalance_ = time_imb;
  last_particle_imbalance_ = part_imb;
  if (!lb_events_.empty() && lb_events_.back().time_imbalance_after < 0)
    lb_events_.back().time_imbalance_after = time_imb;
  const double measured = c_.parallel.rebalance_measure == "particles" ? part_imb : time_imb;
  if (!(measured > c_.parallel.rebalance_threshold)) return false;
  // METIS weight of a cell = its particles + cell_cost. Without gas an empty cell costs
  // (almost) nothing (a small cost keeps METIS's integer weights positive and the parts
  // compact). With gas every cell costs its share of the gas solve, measured over the window
  // in particle units: (gas seconds per cell) / (particle-work seconds per particle), summed
  // over the ranks (the gas seconds include waits in the solver's reductions, so this leans
  // to more even cell counts). With the particles measure the run must stay deterministic, so
  // there a cell costs one particle (as in the partition made at a restart).
  double cell_cost = 0.01;
  if (gas_enabled_ && c_.parallel.rebalance_measure == "particles") {
    cell_cost = 1.0;
  } else if (gas_enabled_) {
    double loc[2] = {gas_window, window}, tot[2] = {0, 0};
    MPI_Allreduce(loc, tot, 2, MPI_DOUBLE, MPI_SUM, comm_);
    const double per_cell = tot[0] / double(grid_.count());
    const double per_particle = n_global_ > 0 ? tot[1] / double(n_global_) : 0.0;
    cell_cost = per_cell > 0 && per_particle > 0 ? std::clamp(per_cell / per_particle, 0.01, 1000.0) : 1.0;
  }
  // DEM-only with the time measure: the cells weighed by their particles' estimated work
  // (work_cell_weights: pairs and contacts, so that a settling bed's dense bottom is not cut as
  // if it cost what its loose top does); otherwise by their particles.
  const bool work = !gas_enabled_ && c_.parallel.rebalance_measure != "particles";
  std::vector<double> w;
  if (work) {
    w = work_cell_weights(cell_cost);
  } else {
    w = counts;
    for (double& x : w) x += cell_cost;
  }
  Partition cand = parallel::make_partition(grid_, w, comm_);
  const double after = particle_imbalance(cand.owner, counts);
  // Hysteresis: keep the partition unless the weights themselves are out of balance beyond
  // the threshold and the new partition balances them clearly better: a time imbalance that
  // the weights do not explain cannot be fixed by this weighting (repartitioning for it made
  // a fluidized bed repartition 23 times in 0.1 s without gaining time). With the particles
  // measure and no gas the weights are the particles.
  const double w_before = gas_enabled_ || work ? particle_imbalance(exchange_->partition().owner, w) : part_imb;
  const double w_after = gas_enabled_ || work ? particle_imbalance(cand.owner, w) : after;
  if (!(w_before > c_.parallel.rebalance_threshold) || !(w_after < w_before - 0.02)) {
    ++lb_skipped_;
    return false;
  }
  const std::vector<int> old_owner = exchange_->partition().owner;
  exchange_->set_partition(std::move(cand));
  exchange_->migrate(store_, history);
  if (gas_enabled_) repartition_gas(old_owner);
  RebalanceEvent ev;
  ev.step = step_;
  ev.time_imbalance_before = time_imb;
  ev.particle_imbalance_before = part_imb;
  ev.particle_imbalance_after = after;
  ev.cell_cost = cell_cost;
  ev.work_weights = work;
  ev.weighted_imbalance_before = w_before;
  ev.weighted_imbalance_after = w_after;
  lb_events_.push_back(ev);
  ++repartitions_;
  if (rank_ == 0 && !opts_.quiet)
    std::fprintf(stderr,
                 "ccdm: step %lld: load imbalance %.3g (time) %.3g (particles) > %g: repartitioned (particles %.3g, "
                 "weights %.3g -> %.3g, cell cost %.3g)\n",
                 step_, time_imb, part_imb, c_.parallel.rebalance_threshold, after, w_before, w_after, cell_cost);
  return true;
}

// Estimated DEM work per global cell (replicated), from the current neighbour list and
// positions, in units of one particle's own per-step work (integration, binning, migration):
// per owned particle 1, kPairWork per listed pair of its row (the distance test), kContactWork
// per touching pair of its row and per wall it touches (the contact law); plus cell_cost per
// cell. Pairs with a ghost are in the rows of both ranks, as their work is. The factors were
// chosen by measurement: on the dense bench bed at 2 ranks (docs/performance-dem.md "Session
// 16") they left the ranks' compute times 1.00-1.01 apart (max / mean), against 1.14 with the
// particle-count partition and 1.05-1.11 with a law-heavy weighting (kContactWork 1.5-5,
// kPairWork 0.1). Deterministic, so a partition made from them is too.
std::vector<double> Driver::work_cell_weights(double cell_cost) const {
  constexpr double kPairWork = 0.5, kContactWork = 1.0;
  std::vector<double> w(std::size_t(grid_.count()), 0.0);
  const std::uint32_t* off = nlist_.offsets().data();
  const std::uint32_t* nbr = nlist_.neighbors().data();
  const bool have_list = nlist_.builds() > 0 && nlist_.n_rows() == store_.n_owned;
  for (std::size_t i = 0; i < store_.n_owned; ++i) {
    const Vec3& xi = store_.x[i];
    const double ri = store_.radius[i];
    double work = 1.0;
    if (have_list) {
      int touching = 0;
      for (std::uint32_t k = off[i]; k < off[i + 1]; ++k) {
        const std::size_t j = nbr[k];
        const double rs = ri + store_.radius[j];
        touching += norm2(store_.x[j] - xi) < rs * rs ? 1 : 0;
      }
      work += kPairWork * double(off[i + 1] - off[i]) + kContactWork * double(touching);
    }
    for (int face = 0; face < 6; ++face) {
      if (walls_.active[std::size_t(face)] && ri > dem::wall_gap(walls_, face, xi)) work += kContactWork;
    }
    w[std::size_t(grid_.cell_of(xi))] += work;
  }
  if (!w.empty()) MPI_Allreduce(MPI_IN_PLACE, w.data(), int(w.size()), MPI_DOUBLE, MPI_SUM, comm_);
  for (double& x : w) x += cell_cost;
  return w;
}

// A new run's partition is weighted by the particles per cell (insertion), which in a packed
// bed leaves the rank with the dense bottom (more contacts per particle, the floor's) with more
// work: METIS cuts such a bed across its height (the shorter cut). Once the first neighbour
// list exists, the partition is made again from the work weights above when their imbalance
// (max / mean over the ranks) passes 1.05 and the new partition lowers it by more than 0.02;
// the particles move with their contact history and the list is rebuilt. Deterministic (the
// same case and rank count give the same partition); a restart keeps its checkpoint's.
void Driver::balance_work_at_setup() {
  Partition cand;
  {
    ScopedTimer t(timers_.comm);
    const double cell_cost = 0.01;  // an empty cell: (almost) nothing, as in the rebalancer
    const std::vector<double> w = work_cell_weights(cell_cost);
    const auto counts = parallel::particle_cell_weights(grid_, store_, 0.0, comm_);
    setup_balance_.checked = true;
    setup_balance_.work_before = setup_balance_.work_after = particle_imbalance(exchange_->partition().owner, w);
    setup_balance_.particles_before = setup_balance_.particles_after =
        particle_imbalance(exchange_->partition().owner, counts);
    if (!(setup_balance_.work_before > 1.05)) return;
    cand = parallel::make_partition(grid_, w, comm_);
    const double after = particle_imbalance(cand.owner, w);
    if (!(after < setup_balance_.work_before - 0.02)) return;
    setup_balance_.repartitioned = true;
    setup_balance_.work_after = after;
    setup_balance_.particles_after = particle_imbalance(cand.owner, counts);
  }
  pending_history_ = nlist_.extract_history();
  have_pending_history_ = true;
  exchange_->set_partition(std::move(cand));
  lb_check_off_ = true;
  rebuild(true);  // migrates with the history, sorts, ghosts, list
  lb_check_off_ = false;
  --n_rebuilds_;  // one set-up rebuild, as without the repartition
}

// ---------------------------------------------------------------------------------------
// One DEM step.
void Driver::step(const Phase& phase, bool gas_on) {
  const Vec3 g = c_.domain.gravity;
  // The first half kick and drift, with the neighbour list's displacement test in the same
  // pass (NeighborList::needs_rebuild on the new positions, without a second pass).
  const bool layout = force_rebuild_ || nlist_.layout_changed(store_);
  bool moved = false;
  {
    ScopedTimer t(timers_.integrate);
    CpuTimer cpu(cpu_compute_);
    // the last step's second half kick, if pending, in the same pass (the forces are unchanged)
    if (layout && kick_pending_)
      dem::integrate_pending_and_first_half(store_, dt_, g, fluid_force_on_);
    else if (layout)
      dem::integrate_first_half(store_, dt_, g, fluid_force_on_);
    else if (kick_pending_)
      moved = dem::integrate_pending_and_first_half_moved(store_, dt_, g, fluid_force_on_,
                                                          nlist_.build_positions().data(), nlist_.rebuild_limit2());
    else
      moved = dem::integrate_first_half_moved(store_, dt_, g, fluid_force_on_, nlist_.build_positions().data(),
                                              nlist_.rebuild_limit2());
    kick_pending_ = false;
  }
  bool need = force_rebuild_;
  if (!need) {
    ScopedTimer t(timers_.comm);
    need = parallel::any(layout || moved, comm_);
  }
  force_rebuild_ = false;
  if (need) {
    rebuild(n_rebuilds_ % 20 == 0);
  } else {
    ScopedTimer t(timers_.comm);
    exchange_->forward(store_);
  }
  {
    ScopedTimer t(timers_.contact);
    CpuTimer cpu(cpu_compute_);
    last_contact_ = dem::compute_contact_forces(store_, nlist_, model_, walls_, dt_);
  }
  if (gas_on) {
    if (step_ % c_.gas->coupling_interval == 0) couple(phase);
    fluid_force_on_ = true;
  } else if (fluid_force_on_) {
    for (std::size_t i = 0; i < store_.n_owned; ++i) store_.fluid_force[i] = Vec3{};
    fluid_force_on_ = false;
  }
  kick_pending_ = true;  // the second half kick: complete_step() or the next step's first pass
  ++step_;
  ++phase_step_;
  ++steps_this_run_;
  time_ = double(step_) * dt_;
}

void Driver::complete_step() {
  if (!kick_pending_) return;
  ScopedTimer t(timers_.integrate);
  CpuTimer cpu(cpu_compute_);
  dem::integrate_second_half(store_, dt_, c_.domain.gravity, fluid_force_on_);
  kick_pending_ = false;
}

// ---------------------------------------------------------------------------------------
// Health: NaN/Inf, escaped particles, overlap beyond the limit; reduced so that all ranks stop
// together with one message.
void Driver::check_health() {
  if (inject_nan_step_ >= 0 && step_ >= inject_nan_step_) {
    // Fault injection for the robustness tests (CCDM_INJECT_NAN_STEP): one particle of the
    // highest rank gets a NaN velocity, to be caught by this very check.
    int last = -1;
    int me = store_.n_owned > 0 ? rank_ : -1;
    MPI_Allreduce(&me, &last, 1, MPI_INT, MPI_MAX, comm_);
    if (rank_ == last) store_.v[0].x = std::numeric_limits<double>::quiet_NaN();
    inject_nan_step_ = -1;
  }
  // Fault injection (CCDM_INJECT_FAIL_RANK=R, CCDM_INJECT_FAIL_STEP=K): rank R alone throws at
  // the first health check at or after step K, as a local I/O or library failure would; the
  // other ranks go on into the next collective, and src/app/main.cpp must MPI_Abort the job.
  static const char* fail_rank_env = std::getenv("CCDM_INJECT_FAIL_RANK");
  static const char* fail_step_env = std::getenv("CCDM_INJECT_FAIL_STEP");
  if (fail_rank_env && fail_step_env && rank_ == std::atoi(fail_rank_env) && step_ >= std::atoll(fail_step_env))
    throw Error(ExitCode::other,
                fmt::format("injected failure of rank {} at step {} (CCDM_INJECT_FAIL_RANK/STEP, a test-only fault)",
                            rank_, step_));
  parallel::HealthRecord rec;
  std::string msg;
  std::array<bool, 3> axes{!periodic_[0], !periodic_[1], !periodic_[2]};
  // Fastest owned particle (finite speeds only): a contact at that speed must span at least
  // kMinStepsPerCollision steps, or velocity Verlet gains energy in every collision.
  constexpr double kMinStepsPerCollision = 3;
  double v_max = 0;
  std::size_t i_fast = 0;
  for (std::size_t i = 0; i < store_.n_owned; ++i) {
    const double v = norm(store_.v[i]);
    if (std::isfinite(v) && v > v_max) {
      v_max = v;
      i_fast = i;
    }
  }
  double v_unresolved = 0;  // v_max when the collision-resolution check fails on this rank
  const int bad = dem::find_unhealthy(store_, c_.domain.lo, c_.domain.hi, &msg, axes);
  if (bad >= 0) {
    rec.bad = 1;
    rec.particle_id = store_.id[std::size_t(bad)];
    rec.what = msg;
  } else if (dem::overlap_exceeded(last_contact_, overlap_limit_, &msg)) {
    rec.bad = 1;
    rec.particle_id = last_contact_.max_overlap_id_a;
    rec.what = msg;
  } else if (v_max > 0) {
    const StepRule rule = step_rule(c_, v_max);
    if (dt_ * kMinStepsPerCollision > rule.collision_time) {
      v_unresolved = v_max;
      rec.bad = 1;
      rec.particle_id = store_.id[i_fast];
      rec.what = fmt::format(
          "particle id {} moves at {:.4g} m/s; a collision at that speed lasts {:.4g} s, which time.dt = {:.4g} s "
          "resolves with only {:.2f} steps (unstable below {}: contacts gain energy)",
          rec.particle_id, v_max, rule.collision_time, dt_, rule.collision_time / dt_, kMinStepsPerCollision);
    }
  }
  rec.step_time = time_;
  const parallel::HealthRecord r = parallel::reduce_health(rec, comm_);
  if (r.bad) {
    // The safe step: the case inspection's rule at 1 m/s (that of `ccdm check`), or at the speed
    // of an unresolved collision if that was the failure; halved once more if the step already
    // obeys it. (After a blow-up the speeds mean nothing, hence not the current fastest one.)
    const double v = std::max(parallel::max(v_unresolved, comm_), 1.0);
    const StepRule rule = step_rule(c_, v);
    const double safe = dt_ <= rule.safe_dt ? 0.5 * dt_ : rule.safe_dt;
    throw NumericalError(fmt::format(
        "numerical failure at step {} (t = {:.6g} s): {}. Use a smaller step: time.dt <= {:.3g} s (now {:.4g} s; {})",
        step_, time_, r.what, safe, dt_,
        dt_ <= rule.safe_dt ? "the step already obeys the collision-time rule of `ccdm check`: halve it, or check "
                              "the contact parameters and the initial state"
                            : fmt::format("1/10 of the collision time {:.4g} s at {:.3g} m/s and 0.2 of the Rayleigh "
                                          "time, the rule of `ccdm check`",
                                          rule.collision_time, v)));
  }
}

// Keeps a copy of the state that just passed the health check, for the checkpoint written on
// a numerical failure.
void Driver::save_last_good() {
  good_store_ = store_;
  good_store_.clear_ghosts();
  good_history_ = nlist_.extract_history();
  good_step_ = step_;
  good_phase_ = phase_;
  good_phase_step_ = phase_step_;
  good_rebuilds_ = n_rebuilds_;
  save_gas_good();
}

// ---------------------------------------------------------------------------------------
// Outputs

void Driver::write_timeseries_row() {
  ScopedTimer t(timers_.output);
  const int ns = int(c_.species.size());
  std::vector<double> sums;
  sums.push_back(diagnostics::kinetic_energy(store_));
  const auto sp = diagnostics::species_sums(store_, ns, c_.domain.gravity);
  sums.insert(sums.end(), sp.begin(), sp.end());
  diagnostics::LaceySampling ls{CellGrid{c_.domain.lo, c_.domain.hi, c_.output.lacey.cells},
                                c_.output.lacey.min_particles};
  const auto lacey = diagnostics::lacey_local_sums(store_, ls);
  sums.insert(sums.end(), lacey.begin(), lacey.end());
  parallel::sum_in_place(sums, comm_);
  const double max_overlap = parallel::max(last_contact_.max_overlap_ratio, comm_);
  const double dp = current_pressure_drop();
  if (rank_ != 0) return;
  io::TimeseriesRow row;
  row.time = time_;
  row.step = step_;
  row.phase = phase_name();
  row.n_particles = n_global_;
  row.kinetic_energy = sums[0];
  row.max_overlap_ratio = max_overlap;
  row.pressure_drop = dp;
  const auto stats =
      diagnostics::finish_species_stats(std::span<const double>(sums).subspan(1, std::size_t(4 * ns)), ns);
  row.lacey_index = diagnostics::finish_lacey(std::span<const double>(sums).subspan(std::size_t(1 + 4 * ns)), ls, ns);
  row.mean_z = stats.mean_z;
  row.fz_fluid_over_weight = stats.fz_fluid_over_weight;
  timeseries_->write(row);
}

void Driver::write_profile(const Phase& phase) {
  ScopedTimer t(timers_.output);
  const int ns = int(c_.species.size());
  auto ext = diagnostics::bed_extent_local(store_);
  std::vector<double> e{ext[0], ext[1]};
  MPI_Allreduce(MPI_IN_PLACE, e.data(), 2, MPI_DOUBLE, MPI_MIN, comm_);
  const double z_lo = e[0], z_hi = -e[1];
  const int layers = c_.output.profile_layers;
  auto sums = diagnostics::profile_local_sums(store_, ns, z_lo, z_hi, layers);
  parallel::sum_in_place(sums, comm_);
  if (rank_ != 0) return;
  const auto prof = diagnostics::finish_profile(sums, ns, z_lo, z_hi, layers);
  std::vector<std::string> names;
  for (const auto& s : c_.species) names.push_back(s.name);
  io::write_profile_csv(out_ + "/profile_" + phase.name + ".csv", names, prof.z_edges, prof.count, prof.mass_fraction);
}

void Driver::write_snapshot() {
  ScopedTimer t(timers_.output);
  const auto info = io::write_particles(io::particles_file_name(out_, step_), store_, time_, step_, comm_);
  if (rank_ == 0) particles_xdmf_->add(info);
  if (gas_enabled_) {
    const auto finfo = write_gas_fields();
    if (rank_ == 0) fields_xdmf_->add(finfo);
  }
}

void Driver::write_checkpoint(const std::string& path, bool last_good) {
  ScopedTimer t(timers_.output);
  io::SimState st;
  st.case_yaml = c_.resolved_yaml;
  st.partition_owner = exchange_->partition().owner;
  if (last_good) {
    st.phase_index = good_phase_;
    st.step = good_step_;
    st.total_time = double(good_step_) * dt_;
    st.time_in_phase = double(good_phase_step_) * dt_;
    st.extra["rebuilds"] = double(good_rebuilds_);
    st.extra["repartitions"] = double(repartitions_);
  } else {
    st.phase_index = phase_;
    st.step = step_;
    st.total_time = time_;
    st.time_in_phase = double(phase_step_) * dt_;
    st.extra["rebuilds"] = double(n_rebuilds_);
    st.extra["repartitions"] = double(repartitions_);
  }
  std::vector<std::int64_t> owned_cells;
  std::vector<io::CellField> fields;
  gas_checkpoint_fields(owned_cells, fields, st, last_good);
  if (last_good) {
    io::write_checkpoint(path, good_store_, good_history_, grid_, owned_cells, fields, st, comm_);
  } else {
    const auto history = nlist_.extract_history();
    io::write_checkpoint(path, store_, history, grid_, owned_cells, fields, st, comm_);
    if (gas_) gas_->reset_linear_solvers();
  }
  if (rank_ == 0) io::keep_last_checkpoints(out_, 2);
}

void Driver::write_run_json(const std::string& status) {
  ScopedTimer t(timers_.output);
  double wall = wall_now() - wall_start_;
  std::vector<double> tm{timers_.contact,  timers_.neighbor, timers_.integrate, timers_.gas,
                         timers_.coupling, timers_.comm,     timers_.output};
  std::vector<double> tmax = tm;
  MPI_Allreduce(MPI_IN_PLACE, tmax.data(), int(tmax.size()), MPI_DOUBLE, MPI_MAX, comm_);
  const std::int64_t clipped = gas_enabled_ ? parallel::sum(std::int64_t(clipped_cells_), comm_) : 0;
  const double run_time_imbalance = parallel::imbalance(cpu_compute_, comm_);
  const double run_particle_imbalance = parallel::imbalance(double(store_.n_owned), comm_);
  if (rank_ != 0) return;
  io::RunInfo info;
  info.version = CCDM_VERSION;
  info.git_revision = CCDM_GIT_REVISION;
  info.ranks = size_;
  info.resolved_case = c_.resolved_yaml;
  info.status = status;
  info.steps = step_;
  info.simulated_time = time_;
  info.wall_seconds = wall;
  info.particle_steps_per_second = wall > 0 ? double(n_global_) * double(steps_this_run_) / wall : 0.0;
  info.timers = {tmax[0], tmax[1], tmax[2], tmax[3], tmax[4], tmax[5], tmax[6]};
  auto j = io::make_run_json(info);
  j["n_particles"] = n_global_;
  j["neighbor_rebuilds"] = n_rebuilds_;
  j["command_line"] = opts_.command_line;
  j["restarted_from"] = opts_.restart_file;
  j["loop_wall_seconds"] = loop_seconds_ >= 0 ? loop_seconds_ : (loop_start_ >= 0 ? wall_now() - loop_start_ : 0.0);
  {
    nlohmann::json lb;
    lb["measure"] = c_.parallel.rebalance_measure;
    lb["threshold"] = c_.parallel.rebalance_threshold;
    lb["every_rebuilds"] = c_.parallel.rebalance_every;
    lb["compute_time_imbalance"] = run_time_imbalance;  // whole run (this process), max/mean CPU s
    lb["particle_imbalance"] = run_particle_imbalance;  // owned particles now, max/mean
    lb["checks"] = lb_checks_;
    lb["repartitions"] = repartitions_;
    lb["skipped"] = lb_skipped_;  // checks above the threshold where METIS found no clearly better partition
    lb["last_check"] = {{"time_imbalance", last_time_imbalance_}, {"particle_imbalance", last_particle_imbalance_}};
    nlohmann::json ev = nlohmann::json::array();
    for (const auto& e : lb_events_) {
      nlohmann::json x;
      x["step"] = e.step;
      x["time_imbalance_before"] = e.time_imbalance_before;
      x["particle_imbalance_before"] = e.particle_imbalance_before;
      x["particle_imbalance_after"] = e.particle_imbalance_after;
      x["cell_cost"] = e.cell_cost;
      x["weights"] = e.work_weights ? "work" : "particles";
      x["weighted_imbalance_before"] = e.weighted_imbalance_before;
      x["weighted_imbalance_after"] = e.weighted_imbalance_after;
      if (e.time_imbalance_after >= 0)
        x["time_imbalance_after"] = e.time_imbalance_after;
      else
        x["time_imbalance_after"] = nullptr;
      ev.push_back(x);
    }
    lb["events"] = ev;
    if (setup_balance_.checked)
      lb["setup"] = {{"weights", "work"},
                     {"repartitioned", setup_balance_.repartitioned},
                     {"work_imbalance_before", setup_balance_.work_before},
                     {"work_imbalance_after", setup_balance_.work_after},
                     {"particle_imbalance_before", setup_balance_.particles_before},
                     {"particle_imbalance_after", setup_balance_.particles_after}};
    j["load_balance"] = lb;
  }
  add_gas_run_json(j, clipped);
  io::write_run_json(out_ + "/run.json", j);
  last_run_json_ = std::move(j);
}

// Not collective: a failure that is not numerical (a write to a full disk, an error on some
// ranks only) may leave the ranks apart. Rank 0 rewrites the last run.json it wrote with the
// failure as its status; another rank (which may fail alone, and then aborts the job, rank 0
// included) reads run.json back from the run folder a second later and, unless rank 0 has
// recorded a failure already, does the same, naming itself. If it can: a full disk may refuse
// even that (then it says so on stderr).
void Driver::record_failure(const std::string& msg) noexcept {
  try {
    nlohmann::json j;
    if (rank_ == 0) {
      if (last_run_json_.is_null()) return;
      j = last_run_json_;
      j["status"] = "failed: " + msg;
    } else {
      // A failure of every rank (a full disk) is rank 0's to record: give it a moment, and
      // leave a run.json that already says "failed" as it is.
      std::this_thread::sleep_for(std::chrono::seconds(1));
      std::ifstream in(out_ + "/run.json");
      if (!in) return;  // not written yet (the run stopped in its set-up)
      j = nlohmann::json::parse(in);
      if (j.value("status", "").starts_with("failed")) return;
      j["status"] = fmt::format("failed (rank {}): {}", rank_, msg);
    }
    io::write_run_json(out_ + "/run.json", j, rank_ == 0 ? "" : std::to_string(rank_));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ccdm: the failure could not be recorded in %s/run.json either: %s\n", out_.c_str(), e.what());
  }
}

// ---------------------------------------------------------------------------------------
int Driver::run() {
  wall_start_ = wall_now();
  std::signal(SIGTERM, on_stop_signal);
  std::signal(SIGINT, on_stop_signal);
  setup();
  // The run folder, after the set-up: a bad --restart file or packing stops the run before it
  // exists (validation already passed: an invalid case never gets here).
  int ok = 1;
  std::string why;
  if (rank_ == 0) {
    std::error_code ec;
    fs::create_directories(out_, ec);
    if (ec) {
      ok = 0;
      why = ec.message();
    } else {
      const std::string probe = out_ + "/.ccdm_write_test";
      FILE* f = std::fopen(probe.c_str(), "w");
      if (!f) {
        ok = 0;
        why = "cannot write into it";
      } else {
        std::fclose(f);
        fs::remove(probe, ec);
      }
    }
  }
  MPI_Bcast(&ok, 1, MPI_INT, 0, comm_);
  if (!ok) {
    int len = int(why.size());
    MPI_Bcast(&len, 1, MPI_INT, 0, comm_);
    why.resize(std::size_t(len));
    MPI_Bcast(why.data(), len, MPI_CHAR, 0, comm_);
  }
  if (!ok) throw Error(ExitCode::other, fmt::format("cannot use the run folder '{}': {}", out_, why));

  const bool restart = !opts_.restart_file.empty();
  std::vector<std::string> names;
  for (const auto& s : c_.species) names.push_back(s.name);
  if (rank_ == 0) {
    timeseries_ = restart ? std::make_unique<io::TimeseriesWriter>(out_ + "/timeseries.csv", names, time_)
                          : std::make_unique<io::TimeseriesWriter>(out_ + "/timeseries.csv", names);
    particles_xdmf_ = std::make_unique<io::XdmfSeries>(out_ + "/particles.xdmf", io::XdmfSeries::Kind::particles);
    fields_xdmf_ = std::make_unique<io::XdmfSeries>(out_ + "/fields.xdmf", io::XdmfSeries::Kind::fields);
    if (restart) {
      particles_xdmf_->rebuild_from_files(out_, time_);
      if (gas_enabled_) fields_xdmf_->rebuild_from_files(out_, time_);
    }
  }
  write_run_json("running");
  if (!restart) {
    write_timeseries_row();
    if (snap_every_ > 0) write_snapshot();
  }

  Progress progress(rank_ == 0 && !opts_.quiet, double(total_steps_) * dt_);
  loop_start_ = wall_now();
  try {
    for (std::size_t p = std::size_t(phase_); p < c_.phases.size(); ++p) {
      const Phase& ph = c_.phases[p];
      phase_ = int(p);
      const long long n = std::max<long long>(1, std::llround(ph.duration / dt_));
      const bool gas_on = gas_enabled_ && ph.gas;
      while (phase_step_ < n) {
        // A step that ends with a checkpoint rebuilds its neighbour list, so that a restart
        // from it continues exactly (see the comment at the top).
        const bool last_step = phase_step_ + 1 >= n && p + 1 == c_.phases.size();
        const bool ckpt_due = (ckpt_every_ > 0 && (step_ + 1) % ckpt_every_ == 0) || last_step || stop_pending_;
        if (ckpt_due) force_rebuild_ = true;
        step(ph, gas_on);
        const bool health_due = step_ % health_every_ == 0 || ckpt_due;
        const bool ts_due = step_ % ts_every_ == 0;
        const bool snap_due = snap_every_ > 0 && step_ % snap_every_ == 0;
        // Everything below that reads the velocities (health check, last-good copy, timeseries,
        // snapshot, checkpoint, the phase's profile and what follows the loop) gets the
        // completed step; otherwise the second half kick rides on the next step's first pass.
        if (health_due || ts_due || snap_due || phase_step_ >= n) complete_step();
        if (health_due) {
          check_health();
          if (step_ % (10 * health_every_) == 0) save_last_good();
        }
        if (ts_due) write_timeseries_row();
        if (snap_due) write_snapshot();
        if (ckpt_due && !last_step) {
          const std::string path = io::checkpoint_file_name(out_, step_);
          write_checkpoint(path, false);
          if (stop_pending_) {
            progress.finish();
            const std::string msg = fmt::format(
                "stopped by signal {} at step {} (t = {:.6g} s); checkpoint written: {}; continue with "
                "`ccdm run CASE --out {} --restart {}`",
                stop_signal_, step_, time_, path, out_, path);
            write_run_json("failed: " + msg);
            failure_recorded_ = true;
            throw Error(ExitCode::other, msg);
          }
          write_run_json("running");
        }
        progress.update(ph.name, time_, step_);
        if (step_ % health_every_ == 0) {
          // A signal may reach only some ranks (kill of one process): every rank learns it.
          const std::int64_t sig = parallel::max(std::int64_t(g_stop_signal), comm_);
          if (sig != 0) {
            stop_pending_ = true;
            stop_signal_ = int(sig);
          }
        }
      }
      write_profile(ph);
      phase_step_ = 0;
    }
    phase_ = int(c_.phases.size());
    loop_seconds_ = wall_now() - loop_start_;
  } catch (const NumericalError& e) {
    progress.finish();
    std::string where = "(no healthy state was recorded yet)";
    if (good_step_ >= 0) {
      const std::string path = io::checkpoint_file_name(out_, good_step_);
      write_checkpoint(path, true);
      where = "checkpoint of the last good state (step " + std::to_string(good_step_) + "): " + path;
    }
    write_run_json(std::string("failed: ") + e.what());
    throw NumericalError(std::string(e.what()) + "\n" + where);
  } catch (const Error& e) {
    // Anything else (the signal stop above recorded its own status, and passes through as is)
    progress.finish();
    if (!failure_recorded_) record_failure(e.what());
    throw;
  }
  progress.finish();
  try {
    if (step_ % ts_every_ != 0) write_timeseries_row();
    if (snap_every_ > 0 && step_ % snap_every_ != 0) write_snapshot();
    write_checkpoint(io::checkpoint_file_name(out_, step_), false);
  } catch (const Error& e) {
    record_failure(e.what());
    throw;
  }
  const double wall_seconds = wall_now() - wall_start_;
  write_run_json("completed");
  if (rank_ == 0 && !opts_.quiet) {
    std::fprintf(stderr,
                 "ccdm: finished %lld steps, %.6g s simulated, %.1f s wall, %.3g particle-steps/s; run folder %s\n",
                 step_, time_, wall_seconds, double(n_global_) * double(steps_this_run_) / std::max(wall_seconds, 1e-9),
                 out_.c_str());
  }
  return 0;
}

}  // namespace sim

int run_simulation(const Case& c, const RunOptions& opts) {
  sim::Driver d(c, opts);
  return d.run();
}

}  // namespace ccdm
