// GasSolver: the locally averaged gas of Feng & Yu 2004 (eqs 1, 2a, 2b; PHYSICS.md 3) on the
// partitioned structured grid: staggered (MAC) finite volumes, semi-implicit interphase drag
// (partial elimination), and a pressure projection whose equation is one PETSc matrix solved
// with KSP. Owns the gas fields; knows nothing of particles (the coupling layer passes the
// voidage, the interphase coefficient beta, the particle velocity and a source per cell).
//
// Equations (dynamic pressure p = P - rho g.x, so gravity cancels; PHYSICS.md 3.1):
//   d(eps)/dt + div(eps u) = 0
//   rho d(eps u)/dt + div(rho eps u u) = -theta grad p - beta (u - u_s) + div(eps tau) + S + theta G
//   tau = mu [grad u + (grad u)^T] - (2/3) mu (div u) I
// theta = eps for model A (and A-surface), 1 for model B; beta >= 0 is already in the A or B
// form; G is an optional imposed mean pressure gradient (-d p/d x of a periodic channel,
// included in pressure_gradient()).
//
// Discretization (Patankar 1980; Kuipers et al. 1992; PHYSICS.md 3.2):
// - Cells of gas.cells over the domain box; p, eps, beta, u_s, S at cell centres. The velocity
//   component along axis a lives on the a-faces; cell c stores the face on its high side
//   (face c + e_a/2). An axis with a single cell carries no velocity, no derivative and no wall
//   shear (quasi-2D bed). Face values of eps, beta, u_s, S: mean of the two cells.
// - Momentum per face control volume (between two cell centres), written in the convective form
//   rho eps (u^{n+1} - u^n)/dt + rho eps u.grad u, which equals the conservative flux form
//   whenever discrete continuity holds (the projection enforces it to the solver tolerance).
//   Convection: first-order upwind with the mass fluxes of step n; the inflow coefficients are
//   implicit in the diagonal and the upwind neighbours lagged, so convection is bounded at any
//   CFL. Viscous term: central; the diagonal part of d_b(eps mu d_b u_a) implicit (neighbours
//   lagged), the transpose and dilatation parts of tau explicit. Drag: beta on the diagonal
//   (partial elimination), beta u_s in the source. Hence with
//     a_f = rho eps_f^{n+1}/dt + beta_f + sum(inflow mass flux)/V + sum(viscous coeff)/V,
//     u_f^{n+1} = u**_f - (theta_f / a_f) (grad p^{n+1})_f,
//   stable for any beta dt / (rho eps) (a packed bed at eps = 0.4 at any gas step).
// - Projection: discrete continuity of every cell,
//     V (eps^{n+1} - eps^n)/dt + sum_faces eps_f A_f u_f^{n+1} (outward) = 0,
//   gives one SPD system for p^{n+1} (coefficient eps_f A_f theta_f / (a_f h)): one PETSc MPIAIJ
//   matrix, rows = the partition's cells in the halo's rank-contiguous ("packed") numbering,
//   nonzero pattern fixed at set-up. Solved with KSP for the change p^{n+1} - p^n from zero
//   (A dp = b - A p^n, the rows' product with p^n formed as they are built: warm started from
//   p^n without KSP's initial-residual product; with no outlet, the singular system for p^{n+1}
//   itself from p^n): default CG + GAMG
//   (on one rank with a small grid, CG + a Cholesky factor: a band factor stored in float when
//   the half bandwidth is at most 40, as on the paper's grid, else PETSc's sparse one, which any
//   -pc_* option also selects; on several ranks with a small grid whose natural cell order has a
//   half bandwidth of at most 40, the same band factor of the whole matrix on every rank, each
//   application gathering the whole vector); no options prefix,
//   every option of gas.solver.petsc_options and of the command line honoured (e.g. -pc_type
//   hypre), unused options reported as an error after the first solve. Converged when the true
//   residual 2-norm <= rtol * max(||rhs||, ||gross volume flux per cell||). The preconditioner is
//   rebuilt at most every pc_lag matrix updates (see GasParams). The final face velocities satisfy
//   the momentum equation with p^{n+1}, and continuity to the KSP tolerance.
// - Optional implicit momentum (GasParams::implicit_momentum): the neighbour faces implicit too
//   (one BiCGStab + ILU solve per component, options prefix gas_momentum_), incremental pressure
//   with SIMPLEC coefficients d = theta / (a_f - sum k); reaches a steady state in a few huge
//   steps (used by the channel tests).
// Boundaries: z lo = inlet (superficial flux eps u = U, ramped from the previous value over
// ramp_time; tangential velocity 0; inflowing velocity U/eps of the bottom cell); z hi = outlet,
// p = 0 on the face, zero-gradient velocity, eps = 1 for backflow; x, y faces = walls
// (no-slip: ghost u = -u, shear 2 eps mu u / h; free-slip: no shear), normal velocity 0;
// a periodic axis has neither walls nor inlet/outlet. With z periodic the flow is driven by G
// or S only.
#pragma once
#include <mpi.h>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "ccdm/case/case.hpp"
#include "ccdm/core/cell_grid.hpp"
#include "ccdm/core/vec3.hpp"
#include "ccdm/parallel/cell_halo.hpp"

namespace ccdm::gas {

struct GasParams {
  double density = 1.205;                    // rho_g, kg/m^3
  double viscosity = 1.8e-5;                 // mu, Pa s
  CellGrid grid;                             // the CFD grid (must equal the halo's grid)
  Formulation formulation = Formulation::B;  // theta = eps for A and A-surface, 1 for B
  GasWalls walls = GasWalls::no_slip;
  std::array<bool, 3> periodic{false, false, false};
  double rtol = 1e-8;                // KSP relative tolerance (relative to the larger of the right-hand
                                     // side and the gross volume flux through the cells)
  double atol = 1e-50;               // KSP absolute tolerance (m^3/s of mass-balance residual)
  std::string petsc_options;         // inserted into the PETSc options database (e.g. "-pc_type hypre")
  Vec3 driving_pressure_gradient{};  // G = imposed mean -grad p (Pa/m), applied as theta G
  double inlet_ramp_time = 5e-3;     // s; 0 = jump to a new inlet velocity at once (step() may
                                     // give another ramp time with a new inlet velocity)
  // Preconditioner set-up at most every pc_lag matrix updates (sooner if the KSP iterations grow
  // by half); the matrix itself is always current, so accuracy is unaffected. 1 = every step
  // and no reuse of multigrid interpolation: the solver is then history-free, and a restart from
  // state() continues to rounding (bitwise where PETSc's set-up is deterministic, e.g. one rank
  // with the default direct factor); otherwise a restart agrees to the KSP tolerance. 150: in the
  // fluidized paper bed the one-rank band factor, 150 steps old, still leaves CG one iteration
  // per step in ~99 % of the steps, two in the rest (docs/performance-gas-coupling.md "Session
  // 16" for 60, "Session 21" for 150).
  int pc_lag = 150;
  // The band factor preconditioners (one rank, or redundant on several, on narrow-band grids)
  // with pc_lag > 1: set up again after at most max(pc_lag, factor_pc_lag) updates, and when
  // the stale factor's extra CG iterations of the last 32 solves cost more per solve than the
  // factor has cost on average since its set-up, a set-up counted as factor_pc_cost iterations
  // (0: no such rule). In the paper's bed a set-up costs ~6 extra iterations (~70 against ~11 us
  // since session 26, ~16 before): the factor is kept ~200-400 steps in the bed's first lift and
  // up to 1000 in calmer states, at 1.00-1.03 iterations per step ("Session 24", "Session 26").
  int factor_pc_lag = 1000;
  int factor_pc_cost = 6;
  // Neighbour faces of the momentum equation implicit (one BiCGStab solve per velocity
  // component and step, options prefix gas_momentum_; incremental pressure) instead of lagged.
  // Both are stable at any step; implicit reaches a steady state in a few large steps.
  bool implicit_momentum = false;
  double momentum_rtol = 1e-10;  // KSP relative tolerance of the implicit momentum solves
  // The solver takes a volumetric source S per cell (source()). false: S = 0 for the solver's
  // life, source() throws, and no step reads or checks it (the driver: the particle-fluid force
  // enters through beta and u_s alone).
  bool source = true;

  // The case's gas block: grid over the domain box, periodic axes from domain.boundaries.
  static GasParams from_case(const Case& c);
};

struct GasStepStats {
  int ksp_iterations = 0;
  int ksp_reason = 0;  // KSPConvergedReason (> 0 converged)
  bool converged = false;
  double residual_norm = 0;           // true residual 2-norm of the pressure system (m^3/s)
  double rhs_norm = 0;                // 2-norm of its right-hand side (m^3/s)
  double tolerance = 0;               // residual bound of the solve: rtol * max(rhs_norm, gross flux norm)
  double max_mass_residual = 0;       // max over cells of |V deps/dt + sum eps A u| (m^3/s)
  double relative_mass_residual = 0;  // max_mass_residual / reference flux (inlet flux, or max face flux)
  double inlet_velocity = 0;          // superficial inlet velocity applied this step (after the ramp)
  bool matrix_rebuilt = false;        // pressure matrix values changed this step
};

// One named per-owned-cell field of the checkpoint state.
struct StateField {
  std::string name;
  std::vector<double> values;  // n_owned values
};
struct GasState {
  std::vector<StateField> cell_fields;
  std::vector<std::pair<std::string, double>> scalars;  // same on every rank
};

class GasSolver;
namespace detail {
std::vector<std::pair<const char*, double>> phase_ticks(const GasSolver& g);
bool matrix_operator_used(const GasSolver& g);
}  // namespace detail

class GasSolver {
 public:
  // Collective over comm (the halo's communicator). PETSc must be initialised.
  GasSolver(const GasParams& params, const parallel::CellHalo& halo, MPI_Comm comm);
  ~GasSolver();
  GasSolver(const GasSolver&) = delete;
  GasSolver& operator=(const GasSolver&) = delete;

  const GasParams& params() const;
  const parallel::CellHalo& halo() const;

  // Inputs per local cell (n_local entries; owned values must be valid, ghosts are filled by
  // step()). voidage in (0, 1], default 1; beta >= 0 (kg m^-3 s^-1), default 0; particle
  // velocity u_s (m/s) and volumetric source S (N/m^3), default 0 (source() throws an Error if
  // the solver was made with GasParams::source = false).
  std::vector<double>& voidage();
  std::vector<double>& beta();
  std::vector<Vec3>& particle_velocity();
  std::vector<Vec3>& source();

  // Advance by dt with the target superficial inlet velocity. Collective. Throws
  // ccdm::NumericalError (naming the cell and the residual) on a diverged solve or NaN, and
  // ccdm::InputError if the PETSc options database holds an option nobody used (after the first
  // solve, so misspelled options never pass).
  // ramp_time >= 0: the ramp to a NEW inlet velocity takes this time instead of
  // inlet_ramp_time (a ramp in progress keeps the time it started with).
  GasStepStats step(double dt, double inlet_velocity, double ramp_time = -1);

  // Outputs per local cell (owned and ghosts valid after step()).
  const std::vector<Vec3>& cell_velocity() const;      // interstitial u at centres (face means)
  const std::vector<double>& pressure() const;         // dynamic pressure p, Pa
  const std::vector<Vec3>& pressure_gradient() const;  // grad p - G at centres, Pa/m
  // Face velocities: component a of entry c is u_a on the high a-face of cell c (0 on a wall or
  // along an axis with one cell).
  const std::vector<Vec3>& face_velocity() const;
  // Superficial inlet velocity (after the ramp) applied in the last step.
  double inlet_velocity() const;
  double time() const;  // gas time advanced so far (s)
  // Mass-balance residual of every owned cell for the last step, m^3/s.
  const std::vector<double>& mass_residual() const;

  // Area-averaged p of the bottom cell layer minus that of the top cell layer (Pa). Collective.
  double pressure_drop() const;

  // Checkpoint: every per-owned-cell field (including the old voidage) and the ramp scalars.
  GasState state() const;
  void set_state(const GasState& s);
  // Replace the linear solvers by fresh ones (as a newly built GasSolver has): the driver calls
  // it right after writing a checkpoint, so that the uninterrupted run and a run restarted from
  // that checkpoint continue bit-identically (a lagged preconditioner depends on its history).
  void reset_linear_solvers();

 private:
  friend std::vector<std::pair<const char*, double>> detail::phase_ticks(const GasSolver& g);
  friend bool detail::matrix_operator_used(const GasSolver& g);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// PETSc start-up / shut-down (after MPI_Init, before MPI_Finalize). args are PETSc
// command-line options, e.g. {"-ksp_monitor"}. Calling initialize twice is harmless.
void petsc_initialize(const std::vector<std::string>& args = {});
void petsc_finalize();

namespace detail {
// Tests: allow (true, the default unless CCDM_GAS_LANES=0) or forbid the gas step's AVX-512F
// kernels: the predictor's for the interior faces in rows of the grid, and the per-cell ones
// (correction, mass residual, fluxes, cell fields, div u) for runs of interior cells (the scalar
// loops' doubles either way); returns whether they are now used.
bool set_predict_lanes(bool vector);
// Whether solvers made from now on take wall faces as lanes of the one-sided per-cell kernels
// and of the predictor's rows (the default; false: the boundary code for every cell next to a
// wall, as before). The same doubles either way; for tests. Returns the setting.
bool set_side_runs(bool enabled);
// Whether solvers made from now on keep the pressure matrix as its stencil where the pressure
// solver takes it (the default; one rank, the band factor preconditioner, a CG method): its
// products from the face coefficients and the diagonal, its values written only for a
// preconditioner set-up. The same doubles either way; for tests. Returns the setting.
bool set_matrix_operator(bool enabled);
// Whether g's pressure matrix is now kept as its stencil (set_matrix_operator).
bool matrix_operator_used(const GasSolver& g);
// Profiling builds (CMake option CCDM_GAS_PHASE_TIMERS): the TSC ticks of each phase of
// GasSolver::step summed over g's steps so far, in the step's order (name, ticks); empty in other
// builds.
std::vector<std::pair<const char*, double>> phase_ticks(const GasSolver& g);
}  // namespace detail

}  // namespace ccdm::gas
