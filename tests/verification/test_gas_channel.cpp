// Channel-flow verification of the gas solver (PHYSICS.md 5.6): plane Poiseuille between two
// no-slip walls driven by an imposed pressure gradient, periodic along the flow (z); constant
// porosity for models A and B; the Brinkman problem with a constant beta.
#include <cmath>

#include "../mpi/test_gas_common.hpp"

namespace ccdm::gas::test {
namespace {

const auto* const petsc_env = ::testing::AddGlobalTestEnvironment(new PetscEnvironment);

constexpr double kW = 0.065, kG = 0.002, kMu = 1.8e-5, kRho = 1.205, kT = 0.0081;

// Steady z-velocity at the x cell centres (gathered on every rank), run until the velocity
// no longer changes (relative 1e-14 per step).
std::vector<double> channel_profile(int nx, Formulation f, double eps, double beta, int* steps_out = nullptr) {
  MPI_Comm comm = MPI_COMM_WORLD;
  const auto grid = make_grid({0, 0, 0}, {kW, kT, 2 * kW / nx}, {nx, 1, 2});
  const Partition part = irregular_partition(grid, comm);
  parallel::CellHalo halo(part, 1, comm, {false, false, true});
  GasParams prm;
  prm.density = kRho;
  prm.viscosity = kMu;
  prm.grid = grid;
  prm.formulation = f;
  prm.walls = GasWalls::no_slip;
  prm.periodic = {false, false, true};
  prm.driving_pressure_gradient = {0, 0, kG};
  prm.implicit_momentum = true;  // steady state in a few large steps
  prm.momentum_rtol = 1e-13;
  prm.rtol = 1e-12;
  GasSolver gas(prm, halo, comm);
  std::fill(gas.voidage().begin(), gas.voidage().end(), eps);
  std::fill(gas.beta().begin(), gas.beta().end(), beta);
  std::vector<double> prev(std::size_t(halo.n_owned()), 0.0);
  int steps = 0;
  for (; steps < 2000; ++steps) {
    const auto st = gas.step(1e5, 0.0);
    EXPECT_TRUE(st.converged);
    double loc[2] = {0, 0};
    for (int c = 0; c < halo.n_owned(); ++c) {
      const double u = gas.face_velocity()[std::size_t(c)].z;
      loc[0] = std::max(loc[0], std::abs(u - prev[std::size_t(c)]));
      loc[1] = std::max(loc[1], std::abs(u));
      prev[std::size_t(c)] = u;
    }
    double glob[2];
    MPI_Allreduce(loc, glob, 2, MPI_DOUBLE, MPI_MAX, comm);
    if (steps > 10 && glob[0] <= 1e-14 * glob[1]) break;
  }
  EXPECT_LT(steps, 2000) << "no steady state";
  if (steps_out) *steps_out = steps;
  std::vector<double> prof(std::size_t(nx), 0.0), all(std::size_t(nx), 0.0);
  for (int c = 0; c < halo.n_owned(); ++c) {
    const auto ijk = grid.ijk(halo.global_of_local(c));
    if (ijk[2] == 0) prof[std::size_t(ijk[0])] = gas.face_velocity()[std::size_t(c)].z;
    // the flow is uniform along z: both layers agree
    EXPECT_NEAR(gas.face_velocity()[std::size_t(c)].x, 0.0, 1e-12);
  }
  MPI_Allreduce(prof.data(), all.data(), nx, MPI_DOUBLE, MPI_SUM, comm);
  return all;
}

// Independent reference: the same cell-centred FV equations solved directly (Thomas algorithm):
//   eps mu (v[i+1] - 2 v[i] + v[i-1]) / h^2 - beta v[i] + s = 0, ghost v = -v at the walls.
std::vector<double> fv_reference(int nx, double eps_mu, double beta, double s) {
  const double h = kW / nx, k = eps_mu / (h * h);
  std::vector<double> a(std::size_t(nx), -k), b(std::size_t(nx), 2 * k + beta), c(std::size_t(nx), -k),
      d(std::size_t(nx), s);
  b[0] += k;
  b[std::size_t(nx) - 1] += k;
  for (int i = 1; i < nx; ++i) {
    const double w = a[std::size_t(i)] / b[std::size_t(i) - 1];
    b[std::size_t(i)] -= w * c[std::size_t(i) - 1];
    d[std::size_t(i)] -= w * d[std::size_t(i) - 1];
  }
  std::vector<double> v(static_cast<std::size_t>(nx));
  v[std::size_t(nx) - 1] = d[std::size_t(nx) - 1] / b[std::size_t(nx) - 1];
  for (int i = nx - 2; i >= 0; --i)
    v[std::size_t(i)] = (d[std::size_t(i)] - c[std::size_t(i)] * v[std::size_t(i) + 1]) / b[std::size_t(i)];
  return v;
}

double x_centre(int i, int nx) { return (i + 0.5) * kW / nx; }

TEST(GasChannel, PoiseuilleExactFvErrorAndSecondOrder) {
  const double vmax = kG * kW * kW / (8 * kMu);
  EXPECT_NEAR(vmax, 0.058681, 1e-6);  // PHYSICS.md 5.6
  double err_prev = 0;
  for (int nx : {10, 20, 40}) {
    const auto v = channel_profile(nx, Formulation::B, 1.0, 0.0);
    const double h = kW / nx, shift = kG * h * h / (8 * kMu);
    double err = 0;
    for (int i = 0; i < nx; ++i) {
      const double x = x_centre(i, nx), exact = kG * x * (kW - x) / (2 * kMu);
      // v_h = v_exact + G dx^2 / (8 mu) at every cell centre
      EXPECT_NEAR(v[std::size_t(i)], exact + shift, 1e-9 * vmax) << "nx " << nx << " cell " << i;
      err = std::max(err, std::abs(v[std::size_t(i)] - exact));
    }
    EXPECT_NEAR(err / vmax, 1.0 / (nx * nx), 1e-8);  // 1 % at N = 10, 0.25 % at N = 20
    if (err_prev > 0) {
      EXPECT_NEAR(std::log2(err_prev / err), 2.0, 1e-6);
    }
    err_prev = err;
  }
}

TEST(GasChannel, ConstantPorosityModelsAandB) {
  const int nx = 20;
  const double eps = 0.5, h = kW / nx;
  // model A: eps mu v'' + eps G = 0 -> v_max = G W^2 / (8 mu); model B: eps mu v'' + G = 0.
  const auto va = channel_profile(nx, Formulation::A, eps, 0.0);
  const auto vb = channel_profile(nx, Formulation::B, eps, 0.0);
  EXPECT_NEAR(kG * kW * kW / (8 * eps * kMu), 0.117361, 1e-6);  // PHYSICS.md 5.6
  for (int i = 0; i < nx; ++i) {
    const double x = x_centre(i, nx);
    const double ea = kG * x * (kW - x) / (2 * kMu) + kG * h * h / (8 * kMu);
    const double eb = kG * x * (kW - x) / (2 * eps * kMu) + kG * h * h / (8 * eps * kMu);
    EXPECT_NEAR(va[std::size_t(i)], ea, 1e-9 * ea) << i;
    EXPECT_NEAR(vb[std::size_t(i)], eb, 1e-9 * eb) << i;
  }
}

TEST(GasChannel, BrinkmanConstantBeta) {
  const int nx = 40;
  const double eps = 0.5, beta_a = 0.01;
  // Model A: eps mu v'' - beta v + eps G = 0; model B: eps mu v'' - (beta/eps) v + G = 0
  // (the solver takes beta already in the B form, beta_B = beta_A / eps).
  const auto va = channel_profile(nx, Formulation::A, eps, beta_a);
  const auto vb = channel_profile(nx, Formulation::B, eps, beta_a / eps);
  const auto ra = fv_reference(nx, eps * kMu, beta_a, eps * kG);
  const auto rb = fv_reference(nx, eps * kMu, beta_a / eps, kG);
  auto exact = [&](double x, double k2) {
    const double k = std::sqrt(k2);
    return kG * eps / beta_a * (1 - std::cosh(k * (x - kW / 2)) / std::cosh(k * kW / 2));
  };
  for (int i = 0; i < nx; ++i) {
    EXPECT_NEAR(va[std::size_t(i)], ra[std::size_t(i)], 1e-9 * ra[std::size_t(i)]) << i;
    EXPECT_NEAR(vb[std::size_t(i)], rb[std::size_t(i)], 1e-9 * rb[std::size_t(i)]) << i;
    const double x = x_centre(i, nx);
    const double xa = exact(x, beta_a / (eps * kMu)), xb = exact(x, beta_a / (eps * eps * kMu));
    EXPECT_NEAR(va[std::size_t(i)], xa, 2e-3 * 0.039265) << i;  // second-order FV error at N = 40
    EXPECT_NEAR(vb[std::size_t(i)], xb, 2e-3 * 0.058710) << i;
  }
  // PHYSICS.md 5.6: exact centre 0.039265 (A), 0.058710 (B); FV N = 40 centre 0.039258 (A).
  EXPECT_NEAR(exact(kW / 2, beta_a / (eps * kMu)), 0.039265, 1e-6);
  EXPECT_NEAR(exact(kW / 2, beta_a / (eps * eps * kMu)), 0.058710, 1e-6);
  EXPECT_NEAR(0.5 * (va[19] + va[20]), 0.039258, 1e-6);
}

}  // namespace
}  // namespace ccdm::gas::test
