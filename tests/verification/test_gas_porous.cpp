// Through-flow verification of the gas solver: a fixed uniform porous medium with inlet U
// (analytic pressure gradient for models A and B), the inlet ramp, and a moving low-voidage
// piston (discrete continuity in every cell to the KSP tolerance).
#include <cmath>
#include <cstdio>

#include "../mpi/test_gas_common.hpp"

namespace ccdm::gas::test {
namespace {

const auto* const petsc_env = ::testing::AddGlobalTestEnvironment(new PetscEnvironment);

GasParams through_flow_params(const CellGrid& g, Formulation f) {
  GasParams prm;
  prm.grid = g;
  prm.formulation = f;
  prm.walls = GasWalls::free_slip;  // uniform flow: no wall shear
  prm.rtol = 1e-12;
  return prm;
}

// The 5 x 1 x 30 column of the moving-band tests: no-slip side walls, rtol 1e-10.
constexpr int kColumnNx = 5, kColumnNz = 30;
constexpr double kColumnW = 0.0163, kColumnH = 0.0975, kColumnT = 0.0081;
CellGrid column_grid() { return make_grid({0, 0, 0}, {kColumnW, kColumnT, kColumnH}, {kColumnNx, 1, kColumnNz}); }
GasParams column_params(const CellGrid& g, Formulation f) {
  GasParams prm = through_flow_params(g, f);
  prm.walls = GasWalls::no_slip;
  prm.rtol = 1e-10;
  return prm;
}

// Steady uniform flow u = U/eps: model B  -dp/dz = beta u,  model A  -eps dp/dz = beta u.
void uniform_porous_medium(Formulation f) {
  MPI_Comm comm = MPI_COMM_WORLD;
  const auto g = make_grid({0, 0, 0}, {0.013, 0.0081, 0.052}, {4, 1, 16});
  const Partition part = irregular_partition(g, comm);
  parallel::CellHalo halo(part, 1, comm);
  GasParams prm = through_flow_params(g, f);
  prm.inlet_ramp_time = 0;
  GasSolver gas(prm, halo, comm);
  const double eps = 0.4, beta = 6263.0, U = 0.5;
  std::fill(gas.voidage().begin(), gas.voidage().end(), eps);
  std::fill(gas.beta().begin(), gas.beta().end(), beta);
  for (int s = 0; s < 60; ++s) {
    const auto st = gas.step(1e-3, U);
    ASSERT_TRUE(st.converged);
  }
  const double u = U / eps;
  const double dpdz = -(f == Formulation::B ? beta * u : beta * u / eps);
  const double h = 0.052 / 16;
  double maxrel = 0;
  for (int c = 0; c < halo.n_owned(); ++c) {
    const auto ijk = g.ijk(halo.global_of_local(c));
    EXPECT_NEAR(gas.face_velocity()[std::size_t(c)].z, u, 1e-9 * u);
    EXPECT_NEAR(gas.face_velocity()[std::size_t(c)].x, 0.0, 1e-9 * u);
    EXPECT_NEAR(gas.cell_velocity()[std::size_t(c)].z, u, 1e-9 * u);
    // p at the cell centre: p = -dpdz * (H - z) (p = 0 on the outlet face)
    const double z = (ijk[2] + 0.5) * h;
    EXPECT_NEAR(gas.pressure()[std::size_t(c)], -dpdz * (0.052 - z), 1e-6 * std::abs(dpdz) * 0.052);
    if (ijk[2] > 0 && ijk[2] < 15) {
      maxrel = std::max(maxrel, std::abs(gas.pressure_gradient()[std::size_t(c)].z - dpdz) / std::abs(dpdz));
    }
  }
  EXPECT_LT(maxrel, 1e-6);
  EXPECT_NEAR(gas.pressure_drop(), -dpdz * 15 * h, 1e-6 * std::abs(dpdz) * 15 * h);
}

TEST(GasPorous, UniformMediumModelB) { uniform_porous_medium(Formulation::B); }
TEST(GasPorous, UniformMediumModelA) { uniform_porous_medium(Formulation::A); }

// From u = 0.5: a ramp to 1.5 over 20 ms; after 5 of the 1 ms steps the state goes into a new
// solver (its own ramp time 5 ms), which must finish the 20 ms ramp of the old one.
static void u_ramp_restart(GasSolver& gas, const parallel::CellHalo& halo, const GasParams& prm, MPI_Comm comm) {
  for (int s = 1; s <= 5; ++s)
    EXPECT_NEAR(gas.step(1e-3, 1.5, 20e-3).inlet_velocity, 0.5 + 1.0 * s / 20.0, 1e-12) << "step " << s;
  GasSolver again(prm, halo, comm);
  again.set_state(gas.state());
  for (int s = 6; s <= 25; ++s) {
    // a ramp time applies only when the target changes: the 0 here must not cut it short
    const double u = again.step(1e-3, 1.5, 0.0).inlet_velocity;
    EXPECT_NEAR(u, std::min(1.5, 0.5 + 1.0 * s / 20.0), 1e-12) << "step " << s;
  }
}

TEST(GasPorous, InletRamp) {
  MPI_Comm comm = MPI_COMM_WORLD;
  const auto g = make_grid({0, 0, 0}, {0.013, 0.0081, 0.052}, {4, 1, 16});
  const Partition part = slab_partition(g, comm);
  parallel::CellHalo halo(part, 1, comm);
  GasParams prm = through_flow_params(g, Formulation::B);
  prm.inlet_ramp_time = 5e-3;
  GasSolver gas(prm, halo, comm);
  double t = 0;
  for (int s = 0; s < 10; ++s) {
    const auto st = gas.step(1e-3, 1.2);
    t += 1e-3;
    EXPECT_NEAR(st.inlet_velocity, 1.2 * std::min(1.0, t / 5e-3), 1e-12);
  }
  // a new target ramps from the current value
  const auto st = gas.step(1e-3, 0.2);
  EXPECT_NEAR(st.inlet_velocity, 1.2 + (0.2 - 1.2) * 0.2, 1e-12);
  // a ramp time given with a new target (a phase's inlet_ramp): 0 jumps at once ...
  EXPECT_NEAR(gas.step(1e-3, 0.5, 0.0).inlet_velocity, 0.5, 1e-12);
  // ... and 20 ms takes 20 steps, also across a restart from state() in the middle of it
  u_ramp_restart(gas, halo, prm, comm);
}

// A band of low voidage moves up through the column; discrete continuity
//   V (eps^{n+1} - eps^n)/dt + sum_f eps_f A_f u_f = 0
// is recomputed here from the outputs in every owned cell.
TEST(GasPorous, MovingPistonContinuity) {
  MPI_Comm comm = MPI_COMM_WORLD;
  const int nx = kColumnNx, nz = kColumnNz;
  const double W = kColumnW, H = kColumnH, T = kColumnT;
  const auto g = column_grid();
  const Partition part = irregular_partition(g, comm);
  parallel::CellHalo halo(part, 1, comm);
  const GasParams prm = column_params(g, Formulation::A);
  GasSolver gas(prm, halo, comm);
  const double hx = W / nx, hz = H / nz, dt = 2e-4, vp = 0.5, U = 0.3;
  auto eps_at = [&](double z, double xi, double t) {
    const double zc = 0.02 + vp * t, half = 0.008;
    const double s = 0.5 * (std::tanh((z - zc + half) / 0.002) - std::tanh((z - zc - half) / 0.002));
    return 1.0 - (0.6 + 0.05 * std::sin(7 * xi)) * s;
  };
  std::vector<double> eps_prev(std::size_t(halo.n_local()), 1.0);
  double max_ratio = 0;
  double t = 0;
  for (int s = 0; s < 120; ++s) {
    t += dt;
    for (int c = 0; c < halo.n_owned(); ++c) {
      const auto ijk = g.ijk(halo.global_of_local(c));
      gas.voidage()[std::size_t(c)] = eps_at((ijk[2] + 0.5) * hz, ijk[0] * hx / W, t);
      gas.beta()[std::size_t(c)] = 2000.0 * (1.0 - gas.voidage()[std::size_t(c)]);
    }
    if (s == 0)
      for (int c = 0; c < halo.n_owned(); ++c) eps_prev[std::size_t(c)] = gas.voidage()[std::size_t(c)];
    const auto st = gas.step(dt, U);
    ASSERT_TRUE(st.converged);
    // the solver's voidage array has its ghosts filled now; u has ghosts too
    const auto& e = gas.voidage();
    const auto& u = gas.face_velocity();
    double max_res = 0;
    for (int c = 0; c < halo.n_owned(); ++c) {
      const auto ijk = g.ijk(halo.global_of_local(c));
      double r = hx * T * hz * (e[std::size_t(c)] - eps_prev[std::size_t(c)]) / dt;
      auto loc = [&](int i, int k) { return halo.local_of_global(g.index(i, 0, k)); };
      // x faces (walls at 0 and W)
      if (ijk[0] + 1 < nx) {
        const int q = loc(ijk[0] + 1, ijk[2]);
        r += 0.5 * (e[std::size_t(c)] + e[std::size_t(q)]) * T * hz * u[std::size_t(c)].x;
      }
      if (ijk[0] > 0) {
        const int q = loc(ijk[0] - 1, ijk[2]);
        r -= 0.5 * (e[std::size_t(c)] + e[std::size_t(q)]) * T * hz * u[std::size_t(q)].x;
      }
      // z faces (inlet at 0, outlet at H)
      if (ijk[2] + 1 < nz) {
        const int q = loc(ijk[0], ijk[2] + 1);
        r += 0.5 * (e[std::size_t(c)] + e[std::size_t(q)]) * hx * T * u[std::size_t(c)].z;
      } else {
        ASSERT_GT(u[std::size_t(c)].z, 0.0);  // no backflow here: eps_f = eps_P
        r += e[std::size_t(c)] * hx * T * u[std::size_t(c)].z;
      }
      if (ijk[2] > 0) {
        const int q = loc(ijk[0], ijk[2] - 1);
        r -= 0.5 * (e[std::size_t(c)] + e[std::size_t(q)]) * hx * T * u[std::size_t(q)].z;
      } else {
        r -= st.inlet_velocity * hx * T;
      }
      max_res = std::max(max_res, std::abs(r));
      EXPECT_NEAR(gas.mass_residual()[std::size_t(c)], r, 1e-12 * hx * T * U + 1e-3 * std::abs(r));
    }
    double glob = 0;
    MPI_Allreduce(&max_res, &glob, 1, MPI_DOUBLE, MPI_MAX, comm);
    EXPECT_NEAR(glob, st.max_mass_residual, 1e-3 * glob + 1e-14 * hx * T * U);
    // every cell residual is bounded by the KSP's true residual norm <= its tolerance
    EXPECT_LE(glob, st.tolerance * (1 + 1e-6) + 1e-14 * hx * T * U) << "step " << s;
    EXPECT_LE(st.tolerance, prm.rtol * 1e3 * hx * T * U * nx * nz);
    max_ratio = std::max(max_ratio, glob / (hx * T * U));
    for (int c = 0; c < halo.n_owned(); ++c) eps_prev[std::size_t(c)] = e[std::size_t(c)];
  }
  EXPECT_LT(max_ratio, 1e-8);
  // the piston really moved mass: the d(eps)/dt source is far above the residual
  EXPECT_GT(0.6 * vp / 0.004 * hz, 1e3 * max_ratio);
}

// The lagged preconditioner follows the matrix. A band of low voidage rises through the
// column, so the pressure matrix changes at every step; the preconditioner is rebuilt at most
// every pc_lag updates or when the iterations grow, and every solve must stay close to the
// iterations of a freshly built one. (On one rank the values go straight into the AIJ array
// and only the matrix's object state tells PETSc they changed: a preconditioner that never
// saw the change would keep the factor of the first matrix and iterate ever longer.)
TEST(GasPorous, PreconditionerFollowsTheMatrix) {
  MPI_Comm comm = MPI_COMM_WORLD;
  const auto g = column_grid();
  const Partition part = irregular_partition(g, comm);
  parallel::CellHalo halo(part, 1, comm);
  GasSolver gas(column_params(g, Formulation::B), halo, comm);
  const double hz = kColumnH / kColumnNz, dt = 5e-4, vp = 0.5, U = 0.3;
  int first = -1, worst = 0;
  for (int s = 0; s < 150; ++s) {
    const double zc = 0.015 + vp * (s + 1) * dt;
    for (int c = 0; c < halo.n_owned(); ++c) {
      const auto ijk = g.ijk(halo.global_of_local(c));
      const double z = (ijk[2] + 0.5) * hz;
      const double band = 0.5 * (std::tanh((z - zc + 0.008) / 0.002) - std::tanh((z - zc - 0.008) / 0.002));
      gas.voidage()[std::size_t(c)] = 1.0 - 0.6 * band;
      gas.beta()[std::size_t(c)] = 2.0e5 * band * band + 10.0;
    }
    const auto st = gas.step(dt, U);
    ASSERT_TRUE(st.converged);
    if (s == 1) first = st.ksp_iterations;
    if (s > 1) worst = std::max(worst, st.ksp_iterations);
  }
  RecordProperty("first_iterations", first);
  RecordProperty("worst_iterations", worst);
  std::printf("KSP iterations: %d at the second step, at most %d later\n", first, worst);
  EXPECT_LE(worst, (3 * std::max(first, 1)) / 2 + 3);
}

}  // namespace
}  // namespace ccdm::gas::test
