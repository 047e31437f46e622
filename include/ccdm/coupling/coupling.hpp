// The particle-fluid coupling step: voidage and particle moments to cells, cell fields for the
// gas (eps, beta, u_s), and the particle-fluid force on every owned particle, for the
// formulations A / A-surface / B and coupling schemes 1 / 2 / 3 of Feng & Yu (2004)
// (PHYSICS.md 2.1-2.3, 3.1-3.2). No MPI: every function works on this rank's owned particles
// and local (owned + ghost) cell arrays; the driver does the halo sums.
//
// One coupling step (driver):
//   1. deposit(c, store, map, prev, moments)        per-particle k_i from the PREVIOUS field
//                                                   (eps, u interpolated at the particle), and
//                                                   per-cell moments into local cells
//   2. halo: sum every CellMoments field of ghost cells into their owners, then copy the
//      owners' sums back to the ghosts (CellMoments::for_each_field lists the arrays)
//   3. cell_fields(c, moments, map, u_prev, fields) eps (clipped), beta, u_s, d_mean per local
//      cell -> gas solve with  rho d(eps u)/dt + ... = -theta grad p - beta (u - u_s) + S,
//      theta = eps (A, A-surface) or 1 (B), S = 0 (the coupling adds no explicit source)
//   4. gas: u, p, grad p on local cells (owned + ghost)
//   5. particle_forces(c, store, map, fields, u, grad_p, forces) -> store.fluid_force
//   (the next step's `prev` = fields.eps, fields.d_mean and this u.)
// At the very first step there is no previous eps: run 1-3 once to get it, then the step.
// Particles must not move or be reordered between 1 and 5 (weights and k_i are kept in c).
//
// Forces on particle i (p = dynamic pressure, g gravity, V_i = pi d_i^3 / 6):
//   f_pf,i = -rho_g V_i g + f_press,i + f_drag,i
//   f_press: B: 0 (the dynamic-pressure force is carried by the model-B drag);
//            A: -V_i grad p(x_i) (interpolated with the chosen option);
//            A-surface: sum_c w_ic [-(sum_k w_kc V_k) grad p_c] d_i^2 / (sum_k w_kc d_k^2)
//            (PHYSICS.md 2.3: the cell total is unchanged, shared by surface area).
//   k_i = k_A (A, A-surface) or k_B (B) of the drag law at (d_i, eps(x_i), |u(x_i) - v_i|),
//         with eps, u of the previous field, interpolated with the chosen option.
//   f_drag by scheme (u^c = the cell value, u(x_i) = interpolated with the chosen option):
//     3 (default, eq. 7): f_drag,i = k_i (u(x_i) - v_i) with the SAME k_i and v_i that built
//        beta_c = sum_i w_ic k_i / dV and u_s,c = sum_i w_ic k_i v_i / sum_i w_ic k_i. With
//        Interpolation::cell, u(x_i) = sum_c w_ic u_c and sum_i f_drag,i equals the force of
//        the gas sink sum_c beta_c dV (u_c - u_s,c) to round-off (Newton 3); with trilinear it
//        differs by the interpolation error.
//     2 (eq. 6): cell force from cell averages, F_c dV = beta_c dV (u_c - u_s,c), beta_c from
//        the drag law at the cell's Sauter diameter, eps_c and the slip |u_c - vbar_c|
//        (vbar_c volume-weighted), u_s,c = vbar_c; shared among the cell's particles by number:
//        f_drag,i = sum_c w_ic F_c dV / (sum_k w_kc). Conservative by construction.
//     1: the gas uses scheme 2's cell-average beta_c, u_s,c; each particle gets
//        k_i (u(x_i) - v_i) from its own velocity: NOT momentum-conservative (the mismatch is
//        reported in ForceReport).
#pragma once
#include <cstddef>
#include <string>
#include <vector>

#include "ccdm/case/case.hpp"
#include "ccdm/core/error.hpp"
#include "ccdm/coupling/cell_map.hpp"
#include "ccdm/coupling/drag/drag_law.hpp"
#include "ccdm/coupling/interpolation.hpp"
#include "ccdm/coupling/voidage.hpp"
#include "ccdm/particles/particle_store.hpp"

namespace ccdm::coupling {

struct CouplingParams {
  double rho_g = 1.205;  // kg/m^3
  double mu = 1.8e-5;    // Pa s
  Vec3 gravity{0.0, 0.0, -9.81};
  Formulation formulation = Formulation::B;
  int scheme = 3;  // 1 | 2 | 3
  VoidageMethod voidage = VoidageMethod::divided;
  Interpolation interpolation = Interpolation::cell;
  // Voidage floor: eps = max(1 - V_s/dV, eps_min); every clipped cell is counted
  // (CellFields::n_clipped). 0.2 is below any physical random packing (eps >= ~0.26 for
  // monosized spheres with exact divided volumes), so it only guards centroid artefacts.
  double eps_min = 0.2;

  static CouplingParams from_case(const Case& c);
};

// Per local cell; filled by deposit (this rank's particles only), then summed by the halo.
struct CellMoments {
  std::vector<double> solid_volume;  // sum_i w_ic V_i, m^3
  std::vector<double> count;         // sum_i w_ic
  std::vector<double> sum_d2;        // sum_i w_ic d_i^2 (A-surface)
  std::vector<double> sum_d3;        // sum_i w_ic d_i^3 (Sauter mean = sum_d3 / sum_d2)
  std::vector<double> sum_k;         // sum_i w_ic k_i, kg/s
  std::vector<Vec3> sum_kv;          // sum_i w_ic k_i v_i, N
  std::vector<Vec3> sum_vv;          // sum_i w_ic V_i v_i (volume-weighted velocity), m^4/s

  void reset(std::size_t n_local);  // resize and zero
  // fn(name, double* data, components) for each array (Vec3 arrays as 3 doubles per cell).
  template <class Fn>
  void for_each_field(Fn&& fn) {
    fn("solid_volume", solid_volume.data(), 1);
    fn("count", count.data(), 1);
    fn("sum_d2", sum_d2.data(), 1);
    fn("sum_d3", sum_d3.data(), 1);
    fn("sum_k", sum_k.data(), 1);
    fn("sum_kv", reinterpret_cast<double*>(sum_kv.data()), 3);
    fn("sum_vv", reinterpret_cast<double*>(sum_vv.data()), 3);
  }
};

// What the gas solver needs, per local cell (owned + ghost).
struct CellFields {
  std::vector<double> eps;                          // gas volume fraction, clipped at eps_min
  std::vector<double> beta;                         // interphase coefficient (model A or B form), kg m^-3 s^-1
  std::vector<Vec3> u_s;                            // particle velocity the gas is dragged towards, m/s
  std::vector<double> d_mean;                       // Sauter mean diameter (0 in empty cells), m
  std::vector<double> solid_volume, count, sum_d2;  // copies of the summed moments
  std::vector<double> sum_k;                        // (the cell totals of particle_forces)
  std::vector<Vec3> sum_kv;
  std::size_t n_clipped = 0;        // local cells whose voidage was clipped
  std::size_t n_clipped_owned = 0;  // of which owned (sum this over ranks for the log)
};

// The previous gas field at the local cells (nullptr eps: eps = 1; nullptr u: u = 0;
// nullptr d_mean: every particle is its own mean diameter).
struct PreviousField {
  const double* eps = nullptr;
  const Vec3* u = nullptr;
  const double* d_mean = nullptr;
};

// Per local cell forces of the particles (N, divide by dV for N/m^3); owners sum ghosts.
struct CellForces {
  std::vector<Vec3> drag;   // drag part
  std::vector<Vec3> total;  // total particle-fluid force (buoyancy + pressure + drag)
};

struct ForceReport {
  Vec3 particle_drag;                // sum over owned particles of f_drag,i
  Vec3 gas_drag;                     // sum over owned cells of beta_c dV (u_c - u_s,c): minus the gas sink
  Vec3 particle_total;               // sum over owned particles of f_pf,i
  std::size_t n_interp_missing = 0;  // trilinear stencils that fell back to the cell value
  // After summing the vectors over ranks: |particle_drag - gas_drag| / max(|gas_drag|, tiny).
  static double mismatch(const Vec3& particle_drag, const Vec3& gas_drag) {
    const double s = std::max(norm(gas_drag), 1e-300);
    return norm(particle_drag - gas_drag) / s;
  }
};

// The coupling state kept between deposit and particle_forces.
struct Coupling {
  CouplingParams params;
  DragLawVariant law;
  ParticleWeights weights;
  std::vector<double> k;      // per owned particle, model A or B form as the formulation
  std::vector<double> eps_p;  // voidage used for k_i
  std::vector<double> vp;     // particle volume (sphere_volume of the diameter)
  std::vector<Vec3> v;        // particle velocity used for k_i v_i (frozen for the step)
  // Scratch of deposit (kept to avoid allocations per step; no meaning outside deposit).
  std::vector<double> scratch_moments, scratch_ones;
  std::vector<Vec3> scratch_zeros;
  mutable std::vector<double> scratch_forces;  // of particle_forces

  Coupling(const CouplingParams& p, const DragLawVariant& l) : params(p), law(l) {}
  explicit Coupling(const Case& c);
  bool model_b() const { return params.formulation == Formulation::B; }
  // Every weight row has one entry (its home cell): centroid voidage.
  bool single_rows() const { return params.voidage == VoidageMethod::centroid; }
};

// (i) particles -> cells. Resets and fills `out` (local cells).
void deposit(Coupling& c, const ParticleStore& store, const CellMap& map, const PreviousField& prev, CellMoments& out);

// Cell fields from halo-summed moments; u_prev (cell gas velocity, may be nullptr = 0) is
// needed by schemes 1 and 2 (cell-average slip).
void cell_fields(const Coupling& c, const CellMoments& m, const CellMap& map, const Vec3* u_prev, CellFields& out);

// (ii) cells -> particles after the gas solve: writes store.fluid_force[0, n_owned), fills
// `out` (local cells; owners sum ghosts for output) and returns the momentum diagnostic.
// With Interpolation::cell the owned cells of `out` hold the whole cell's force, from the
// halo-summed moments in `fields`, and the ghosts 0; with trilinear each rank's particles'
// shares (ghosts included) as before. Either way the owners' sums after a ghost reduction.
// cell_drag = false leaves out.drag empty (the driver outputs only out.total; one cell update
// per entry fewer).
ForceReport particle_forces(const Coupling& c, ParticleStore& store, const CellMap& map, const CellFields& fields,
                            const Vec3* u, const Vec3* grad_p, CellForces& out, bool cell_drag = true);

// The CFD grid of a case (domain box, gas.cells) and its periodic axes, for building a CellMap.
inline CellGrid gas_grid(const Case& c) {
  CCDM_CHECK(c.gas.has_value(), "coupling: the case has no gas block");
  return CellGrid{c.domain.lo, c.domain.hi, c.gas->cells};
}
inline std::array<bool, 3> periodic_axes(const Case& c) {
  std::array<bool, 3> p{};
  for (int a = 0; a < 3; ++a) p[a] = c.domain.boundaries[a] == BoundaryKind::periodic;
  return p;
}

// One-line description of the chosen coupling (for `ccdm check` and the log).
std::string describe(const Coupling& c);

}  // namespace ccdm::coupling
