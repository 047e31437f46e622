// Stability of the gas solver in a packed bed (eps = 0.4, Ergun beta of 2 mm particles) under
// the paper's 20 x 1 x 80 grid, from the paper's gas step 2.5e-6 s up to 1e-3 s: every step
// converges, the mass residual stays at the solver tolerance and does not grow, velocities stay
// bounded, and at the larger steps the bed reaches the analytic steady pressure drop.
#include <cmath>

#include "../mpi/test_gas_common.hpp"

namespace ccdm::gas::test {
namespace {

const auto* const petsc_env = ::testing::AddGlobalTestEnvironment(new PetscEnvironment);

constexpr double kW = 0.065, kT = 0.0081, kH = 0.26, kBed = 0.08, kU = 1.3, kD = 0.002;
constexpr double kRho = 1.205, kMu = 1.8e-5;

// Ergun (Gidaspow eps < 0.8) beta at the interstitial slip w, model-B form beta_A / eps.
double ergun_beta_b(double eps, double w) {
  const double es = 1 - eps;
  return (150 * es * es * kMu / (eps * kD * kD) + 1.75 * es * kRho * w / kD) / eps;
}

struct Run {
  double dp = 0;
  double max_rel_mass = 0;
  double max_u = 0;
  double dp_change_last = 0;  // relative change of the pressure drop over the last 10 % of steps
};

Run packed_bed(double dt, int steps, Formulation f) {
  MPI_Comm comm = MPI_COMM_WORLD;
  const auto g = make_grid({0, 0, 0}, {kW, kT, kH}, {20, 1, 80});
  const Partition part = irregular_partition(g, comm);
  parallel::CellHalo halo(part, 1, comm);
  GasParams prm;
  prm.grid = g;
  prm.formulation = f;
  prm.walls = GasWalls::no_slip;
  GasSolver gas(prm, halo, comm);
  const double eps = 0.4, beta = ergun_beta_b(eps, kU / eps);
  const double beta_in = f == Formulation::B ? beta : beta * eps;  // A form: beta_A = eps beta_B
  for (int c = 0; c < halo.n_owned(); ++c) {
    const double z = (g.ijk(halo.global_of_local(c))[2] + 0.5) * kH / 80;
    gas.voidage()[std::size_t(c)] = z < kBed ? eps : 1.0;
    gas.beta()[std::size_t(c)] = z < kBed ? beta_in : 0.0;
  }
  Run r;
  double dp_mark = 0;
  for (int s = 0; s < steps; ++s) {
    const auto st = gas.step(dt, kU);
    EXPECT_TRUE(st.converged) << "dt " << dt << " step " << s;
    // every cell's mass balance is within the solve's residual bound
    EXPECT_LE(st.max_mass_residual, st.tolerance * (1 + 1e-9) + 1e-18) << "dt " << dt << " step " << s;
    r.max_rel_mass = std::max(r.max_rel_mass, st.relative_mass_residual);
    if (s == steps - steps / 10 - 1) dp_mark = gas.pressure_drop();
  }
  for (int c = 0; c < halo.n_owned(); ++c) r.max_u = std::max(r.max_u, norm(gas.cell_velocity()[std::size_t(c)]));
  MPI_Allreduce(MPI_IN_PLACE, &r.max_u, 1, MPI_DOUBLE, MPI_MAX, comm);
  r.dp = gas.pressure_drop();
  r.dp_change_last = std::abs(r.dp - dp_mark) / std::abs(r.dp);
  return r;
}

void check_stable(double dt, int steps, Formulation f) {
  const Run r = packed_bed(dt, steps, f);
  // PHYSICS.md 3.2: mass residual below 1e-6 rho U A in every cell, at every step
  EXPECT_LT(r.max_rel_mass, 1e-6) << "dt " << dt;
  EXPECT_LT(r.max_u, 3 * kU / 0.4) << "dt " << dt;  // interstitial velocity in the bed is 3.25 m/s
  // Steady bed: -dp/dz = beta u (B) or beta_A u / eps (A), u = U / eps, over the bed height
  // less half a cell (bottom-cell centre) plus the freeboard's small inertial/viscous share.
  const double eps = 0.4, grad = ergun_beta_b(eps, kU / eps) * kU / eps;
  const double dp_bed = grad * (kBed - 0.5 * kH / 80);
  const double t_end = dt * steps;
  if (t_end >= 0.1) {  // many relaxation times rho eps / beta ~ 1e-4 s and flow-through times
    EXPECT_NEAR(r.dp, dp_bed, 0.02 * dp_bed) << "dt " << dt;
    EXPECT_LT(r.dp_change_last, 1e-6) << "dt " << dt;
  } else {
    EXPECT_GT(r.dp, 0.0);  // the ramp has pushed gas through the bed
    EXPECT_LT(r.dp, 1.5 * dp_bed);
  }
}

TEST(GasStability, PackedBedModelB) {
  check_stable(2.5e-6, 300, Formulation::B);
  check_stable(2.5e-5, 400, Formulation::B);
  check_stable(1e-4, 1000, Formulation::B);
  check_stable(1e-3, 1000, Formulation::B);
}

TEST(GasStability, PackedBedModelA) {
  check_stable(2.5e-6, 200, Formulation::A);
  check_stable(1e-3, 300, Formulation::A);
}

}  // namespace
}  // namespace ccdm::gas::test
