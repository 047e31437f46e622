// Gas solver in parallel: the same answers on any rank count and partition shape (against a
// serial solve of the same problem on each rank), checkpoint state round trip, PETSc options
// honoured and misspelled options reported.
#include <petscksp.h>
#include <petscmat.h>
#include <petscvec.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "../../src/gas/fused_cg.hpp"
#include "../../src/gas/pressure_solver.hpp"
#include "ccdm/core/error.hpp"
#include "test_gas_common.hpp"

namespace ccdm::gas::test {
namespace {

const auto* const petsc_env = ::testing::AddGlobalTestEnvironment(new PetscEnvironment);

const CellGrid kBed = make_grid({0, 0, 0}, {0.065, 0.0081, 0.13}, {20, 1, 40});
const CellGrid kBed3d = make_grid({0, 0, 0}, {0.026, 0.013, 0.13}, {8, 4, 40});

// A bed-like problem: a packed region with a moving bump, drag, particle velocity, a source.
void fill_inputs(GasSolver& g, const parallel::CellHalo& halo, int step, bool with_source = true) {
  const CellGrid& grid = halo.grid();
  for (int c = 0; c < halo.n_owned(); ++c) {
    const auto ijk = grid.ijk(halo.global_of_local(c));
    const Vec3 ctr = grid.centre(ijk[0], ijk[1], ijk[2]);
    const double z = ctr.z, x = ctr.x + 0.3 * ctr.y;
    double eps = z < 0.04 ? 0.42 + 0.1 * std::sin(60 * x + 30 * z + 0.05 * step) : 1.0;
    eps = std::min(eps, 1.0);
    g.voidage()[std::size_t(c)] = eps;
    g.beta()[std::size_t(c)] = eps < 1 ? 3000.0 * (1 - eps) / (eps * eps) : 0.0;
    g.particle_velocity()[std::size_t(c)] = {0.01 * std::sin(100 * z), 0.01 * std::cos(90 * z),
                                             0.05 * std::cos(80 * x)};
    if (with_source) g.source()[std::size_t(c)] = {0.5 * std::sin(50 * z), 0, 0};
  }
}

GasParams bed_params(Formulation f, const CellGrid& grid = kBed) {
  GasParams prm;
  prm.grid = grid;
  prm.formulation = f;
  prm.rtol = 1e-12;
  prm.inlet_ramp_time = 2e-3;
  return prm;
}

void compare_with_serial(Formulation f, bool irregular, const CellGrid& grid = kBed,
                         GasWalls walls = GasWalls::no_slip) {
  MPI_Comm world = MPI_COMM_WORLD;
  const Partition pw = irregular ? irregular_partition(grid, world) : slab_partition(grid, world);
  const Partition ps = slab_partition(grid, MPI_COMM_SELF);
  parallel::CellHalo hw(pw, 1, world), hs(ps, 1, MPI_COMM_SELF);
  GasParams prm = bed_params(f, grid);
  prm.walls = walls;
  GasSolver gw(prm, hw, world), gs(prm, hs, MPI_COMM_SELF);
  for (int s = 0; s < 25; ++s) {
    fill_inputs(gw, hw, s);
    fill_inputs(gs, hs, s);
    const auto a = gw.step(2e-4, 1.3), b = gs.step(2e-4, 1.3);
    ASSERT_TRUE(a.converged && b.converged);
    EXPECT_NEAR(gw.pressure_drop(), gs.pressure_drop(), 1e-8 * std::abs(gs.pressure_drop()) + 1e-10);
  }
  double pscale = 0, uscale = 0;
  for (int c = 0; c < hs.n_owned(); ++c) {
    pscale = std::max(pscale, std::abs(gs.pressure()[std::size_t(c)]));
    uscale = std::max(uscale, norm(gs.face_velocity()[std::size_t(c)]));
  }
  ASSERT_GT(pscale, 100.0);                 // a real bed pressure drop
  for (int c = 0; c < hw.n_local(); ++c) {  // owned and ghost values
    const int l = hs.local_of_global(hw.global_of_local(c));
    EXPECT_NEAR(gw.pressure()[std::size_t(c)], gs.pressure()[std::size_t(l)], 1e-8 * pscale);
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(gw.face_velocity()[std::size_t(c)][a], gs.face_velocity()[std::size_t(l)][a], 1e-8 * uscale);
      EXPECT_NEAR(gw.cell_velocity()[std::size_t(c)][a], gs.cell_velocity()[std::size_t(l)][a], 1e-8 * uscale);
      EXPECT_NEAR(gw.pressure_gradient()[std::size_t(c)][a], gs.pressure_gradient()[std::size_t(l)][a],
                  1e-7 * pscale / 0.13);
    }
  }
}

TEST(GasParallel, SameAnswerAsSerialModelBSlabs) { compare_with_serial(Formulation::B, false); }

// A small grid of a narrow band keeps the one-rank direct preconditioner on any rank count
// (the band Cholesky of the whole matrix on every rank, in the natural cell order): CG takes
// the iterations of the serial solve, step by step (GAMG, the default for large grids, takes
// 2-4 times as many here), for slab and irregular partitions, quasi-2D and 3D.
void iterations_as_serial(const CellGrid& grid, bool irregular) {
  MPI_Comm world = MPI_COMM_WORLD;
  const Partition pw = irregular ? irregular_partition(grid, world) : slab_partition(grid, world);
  const Partition ps = slab_partition(grid, MPI_COMM_SELF);
  parallel::CellHalo hw(pw, 1, world), hs(ps, 1, MPI_COMM_SELF);
  GasParams prm = bed_params(Formulation::B, grid);
  prm.rtol = 1e-8;
  prm.pc_lag = 10;  // a lagged factor: more than one iteration after the first steps
  GasSolver gw(prm, hw, world), gs(prm, hs, MPI_COMM_SELF);
  int total_w = 0, total_s = 0;
  for (int s = 0; s < 30; ++s) {
    fill_inputs(gw, hw, s);
    fill_inputs(gs, hs, s);
    const auto a = gw.step(2e-4, 1.3), b = gs.step(2e-4, 1.3);
    ASSERT_TRUE(a.converged && b.converged);
    EXPECT_LE(a.ksp_iterations, b.ksp_iterations + 1) << "step " << s;
    total_w += a.ksp_iterations;
    total_s += b.ksp_iterations;
  }
  EXPECT_LE(total_w, total_s + 3);
}
// The gas step's AVX-512F kernels (the predictor's interior faces in rows of 8, the per-cell
// loops over runs of interior cells 8 cells at a time, the pressure rows of 8 interior cells
// with packed entries) give the scalar loops' doubles: the same
// problem stepped with and without them, every field bit for bit, model A and B,
// quasi-2D (two active axes) and 3D (three), on every rank count and partition shape.
void vector_predictor_as_scalar(Formulation f, const CellGrid& grid, bool irregular) {
  MPI_Comm world = MPI_COMM_WORLD;
  const Partition pw = irregular ? irregular_partition(grid, world) : slab_partition(grid, world);
  parallel::CellHalo h(pw, 1, world);
  GasParams prm = bed_params(f, grid);
  // a deterministic preconditioner on every rank count (GAMG's set-up is not reproducible
  // between two solver instances: the pressures would agree to the tolerance, not bit for bit)
  prm.petsc_options = "-pc_type jacobi";
  if (!detail::set_predict_lanes(true)) GTEST_SKIP() << "this CPU has no AVX-512F";
  GasSolver gv(prm, h, world);
  detail::set_predict_lanes(false);
  GasSolver gs(prm, h, world);
  for (int s = 0; s < 20; ++s) {
    fill_inputs(gv, h, s);
    fill_inputs(gs, h, s);
    detail::set_predict_lanes(true);
    const auto a = gv.step(2e-4, 1.3);
    detail::set_predict_lanes(false);
    const auto b = gs.step(2e-4, 1.3);
    ASSERT_TRUE(a.converged && b.converged);
    ASSERT_EQ(a.ksp_iterations, b.ksp_iterations) << "step " << s;
  }
  detail::set_predict_lanes(true);
  for (int c = 0; c < h.n_local(); ++c) {
    ASSERT_EQ(gv.pressure()[std::size_t(c)], gs.pressure()[std::size_t(c)]) << "cell " << c;
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(gv.face_velocity()[std::size_t(c)][k], gs.face_velocity()[std::size_t(c)][k]) << "cell " << c;
      ASSERT_EQ(gv.cell_velocity()[std::size_t(c)][k], gs.cell_velocity()[std::size_t(c)][k]) << "cell " << c;
      ASSERT_EQ(gv.pressure_gradient()[std::size_t(c)][k], gs.pressure_gradient()[std::size_t(c)][k]) << "cell " << c;
    }
  }
  for (int c = 0; c < h.n_owned(); ++c)
    ASSERT_EQ(gv.mass_residual()[std::size_t(c)], gs.mass_residual()[std::size_t(c)]) << "cell " << c;
}
TEST(GasParallel, VectorPredictorAsScalarModelB) { vector_predictor_as_scalar(Formulation::B, kBed, false); }
TEST(GasParallel, VectorPredictorAsScalarModelAIrregular) { vector_predictor_as_scalar(Formulation::A, kBed, true); }
TEST(GasParallel, VectorPredictorAsScalar3d) {  // rows of 20 cells: groups of 8 faces in 3D
  vector_predictor_as_scalar(Formulation::A, make_grid({0, 0, 0}, {0.065, 0.013, 0.13}, {20, 4, 40}), false);
}

// Wall faces as lanes (detail::set_side_runs: the one-sided per-cell kernels and the predictor's
// rows read a real cell where a wall's +0 stands) give the boundary code's doubles: the same
// problem stepped by a solver made with them and one made without, every field bit for bit,
// from rest and after a restart from the other's state (set_state zeroes the wall faces), model A
// and B, no-slip and free-slip walls, quasi-2D and 3D, slab and irregular partitions, and a flow
// drawn in through the outlet (the inlet and outlet edges of the faces next to them).
void side_runs_as_boundary_code(Formulation f, const CellGrid& grid, bool irregular, GasWalls walls,
                                double inlet = 1.3) {
  MPI_Comm world = MPI_COMM_WORLD;
  const Partition pw = irregular ? irregular_partition(grid, world) : slab_partition(grid, world);
  parallel::CellHalo h(pw, 1, world);
  GasParams prm = bed_params(f, grid);
  prm.walls = walls;
  prm.petsc_options = "-pc_type jacobi";  // (a set-up reproducible between two solvers)
  detail::set_side_runs(true);
  GasSolver gv(prm, h, world);
  detail::set_side_runs(false);
  GasSolver gs(prm, h, world);
  const auto compare = [&](const GasSolver& x, const GasSolver& y, const char* when) {
    for (int c = 0; c < h.n_local(); ++c) {
      ASSERT_EQ(x.pressure()[std::size_t(c)], y.pressure()[std::size_t(c)]) << when << " cell " << c;
      for (int k = 0; k < 3; ++k) {
        ASSERT_EQ(x.face_velocity()[std::size_t(c)][k], y.face_velocity()[std::size_t(c)][k]) << when << " cell " << c;
        ASSERT_EQ(x.cell_velocity()[std::size_t(c)][k], y.cell_velocity()[std::size_t(c)][k]) << when << " cell " << c;
      }
    }
    for (int c = 0; c < h.n_owned(); ++c)
      ASSERT_EQ(x.mass_residual()[std::size_t(c)], y.mass_residual()[std::size_t(c)]) << when << " cell " << c;
  };
  for (int s = 0; s < 15; ++s) {
    fill_inputs(gv, h, s);
    fill_inputs(gs, h, s);
    const auto a = gv.step(2e-4, inlet), b = gs.step(2e-4, inlet);
    ASSERT_TRUE(a.converged && b.converged);
    ASSERT_EQ(a.ksp_iterations, b.ksp_iterations) << "step " << s;
  }
  compare(gv, gs, "from rest");
  // a restart of each from the other's state, then more steps
  detail::set_side_runs(true);
  GasSolver rv(prm, h, world);
  detail::set_side_runs(false);
  GasSolver rs(prm, h, world);
  detail::set_side_runs(true);
  rv.set_state(gs.state());
  rs.set_state(gv.state());
  for (int s = 15; s < 25; ++s) {
    fill_inputs(rv, h, s);
    fill_inputs(rs, h, s);
    const auto a = rv.step(2e-4, inlet), b = rs.step(2e-4, inlet);
    ASSERT_TRUE(a.converged && b.converged);
  }
  compare(rv, rs, "after the restart");
}
TEST(GasParallel, SideRunsAsBoundaryCodeModelB) {
  side_runs_as_boundary_code(Formulation::B, kBed, false, GasWalls::no_slip);
}
TEST(GasParallel, SideRunsAsBoundaryCodeModelAFreeSlipIrregular) {
  side_runs_as_boundary_code(Formulation::A, kBed, true, GasWalls::free_slip);
}
TEST(GasParallel, SideRunsAsBoundaryCodeOutletInflow) {  // gas drawn in through the outlet
  side_runs_as_boundary_code(Formulation::B, kBed, true, GasWalls::no_slip, -0.6);
}
TEST(GasParallel, SideRunsAsBoundaryCode3d) {
  side_runs_as_boundary_code(Formulation::A, make_grid({0, 0, 0}, {0.065, 0.013, 0.13}, {20, 4, 40}), false,
                             GasWalls::no_slip);
}

// The pressure matrix kept as its stencil (detail::set_matrix_operator: the solver's products
// from the face coefficients and the diagonal, the matrix values written only for a
// preconditioner set-up) gives the doubles of the matrix written every step: the same problem
// stepped by a solver made with it and one made without, every field bit for bit, with the
// factor set up again every five matrix updates (the values written at each) and the linear
// solvers made anew half-way (the operator ended, its values handed on, and taken up again),
// with and without the vector lanes, model A and B, quasi-2D, 3D and periodic along x. One-rank
// solvers on every rank (the stencil is the operator on one rank only).
void operator_as_matrix(Formulation f, const CellGrid& grid, bool lanes, bool periodic_x = false) {
  const Partition ps = slab_partition(grid, MPI_COMM_SELF);
  parallel::CellHalo h(ps, 1, MPI_COMM_SELF, {periodic_x, false, false});
  GasParams prm = bed_params(f, grid);
  prm.periodic = {periodic_x, false, false};
  prm.rtol = 1e-8;
  prm.pc_lag = prm.factor_pc_lag = 5;
  const bool had_lanes = detail::set_predict_lanes(true);
  if (lanes && !had_lanes) GTEST_SKIP() << "this CPU has no AVX-512F";
  detail::set_predict_lanes(lanes);
  detail::set_matrix_operator(true);
  GasSolver go(prm, h, MPI_COMM_SELF);
  detail::set_matrix_operator(false);
  GasSolver gm(prm, h, MPI_COMM_SELF);
  detail::set_matrix_operator(true);
  int its = 0;
  for (int s = 0; s < 40; ++s) {
    if (s == 20) {
      go.reset_linear_solvers();
      gm.reset_linear_solvers();
    }
    fill_inputs(go, h, s);
    fill_inputs(gm, h, s);
    const auto a = go.step(2e-4, 1.3), b = gm.step(2e-4, 1.3);
    ASSERT_TRUE(a.converged && b.converged);
    ASSERT_EQ(a.ksp_iterations, b.ksp_iterations) << "step " << s;
    its += a.ksp_iterations;
    if (s >= 1 && s != 20) {
      ASSERT_TRUE(detail::matrix_operator_used(go)) << "step " << s;
    }
    ASSERT_FALSE(detail::matrix_operator_used(gm));
  }
  detail::set_predict_lanes(had_lanes);
  EXPECT_GT(its, 40);  // lagged factors: CG iterates
  for (int c = 0; c < h.n_local(); ++c) {
    ASSERT_EQ(go.pressure()[std::size_t(c)], gm.pressure()[std::size_t(c)]) << "cell " << c;
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(go.face_velocity()[std::size_t(c)][k], gm.face_velocity()[std::size_t(c)][k]) << "cell " << c;
      ASSERT_EQ(go.cell_velocity()[std::size_t(c)][k], gm.cell_velocity()[std::size_t(c)][k]) << "cell " << c;
    }
  }
  for (int c = 0; c < h.n_owned(); ++c)
    ASSERT_EQ(go.mass_residual()[std::size_t(c)], gm.mass_residual()[std::size_t(c)]) << "cell " << c;
}
TEST(GasParallel, OperatorAsMatrixModelB) {
  operator_as_matrix(Formulation::B, kBed, true);
  operator_as_matrix(Formulation::B, kBed, false);
}
TEST(GasParallel, OperatorAsMatrixModelA3d) { operator_as_matrix(Formulation::A, kBed3d, true); }
TEST(GasParallel, OperatorAsMatrixPeriodicX) { operator_as_matrix(Formulation::B, kBed, true, true); }

// The KSP's reductions in vector lanes (detail::use_lane_reductions) against PETSc's own on
// the same distributed vectors: dot products and 2-norms to round-off (the local sums' order
// differs), the 1- and max-norms unchanged; local sizes of 0 (a rank without cells), below one
// vector, odd and the paper's grid.
TEST(GasParallel, LaneReductionsAsPetscs) {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  for (const PetscInt n_local : {PetscInt(1600), PetscInt(37), PetscInt(rank % 2 == 0 ? 0 : 5)}) {
    Vec x = nullptr, y = nullptr, xl = nullptr, yl = nullptr;
    ASSERT_EQ(VecCreateMPI(MPI_COMM_WORLD, n_local, PETSC_DETERMINE, &x), 0);
    ASSERT_EQ(VecDuplicate(x, &y), 0);
    PetscScalar *xa = nullptr, *ya = nullptr;
    VecGetArray(x, &xa);
    VecGetArray(y, &ya);
    for (PetscInt i = 0; i < n_local; ++i) {  // values of mixed signs and magnitudes
      xa[i] = std::sin(1.7 * double(i + 1) + rank) * std::exp(std::cos(0.3 * double(i)));
      ya[i] = std::cos(0.9 * double(i) - rank) - 0.25;
    }
    VecRestoreArray(x, &xa);
    VecRestoreArray(y, &ya);
    ASSERT_EQ(VecDuplicate(x, &xl), 0);
    ASSERT_EQ(VecDuplicate(y, &yl), 0);
    VecCopy(x, xl);
    VecCopy(y, yl);
    detail::use_lane_reductions(xl);
    detail::use_lane_reductions(yl);
    PetscScalar d0 = 0, d1 = 0, t0 = 0, t1 = 0;
    VecDot(x, y, &d0);
    VecDot(xl, yl, &d1);
    VecTDot(x, y, &t0);
    VecTDot(xl, yl, &t1);
    PetscReal sum_abs = 0;  // sum |x_i y_i|: the scale of the dot product's rounding
    {
      Vec w = nullptr;
      VecDuplicate(x, &w);
      VecPointwiseMult(w, x, y);
      VecNorm(w, NORM_1, &sum_abs);
      VecDestroy(&w);
    }
    EXPECT_NEAR(d1, d0, 1e-14 * sum_abs) << "local size " << n_local;
    EXPECT_NEAR(t1, t0, 1e-14 * sum_abs) << "local size " << n_local;
    for (const NormType t : {NORM_1, NORM_2, NORM_INFINITY}) {
      PetscReal a = 0, b = 0;
      VecNorm(x, t, &a);
      VecNorm(xl, t, &b);
      if (t == NORM_2)
        EXPECT_NEAR(b, a, 1e-14 * a) << "local size " << n_local;
      else
        EXPECT_EQ(b, a) << "norm type " << int(t) << ", local size " << n_local;
    }
    {  // NORM_1_AND_2 goes to PETSc's own norm: on a fresh copy (no cached norms to answer it)
      Vec z = nullptr;
      VecDuplicate(xl, &z);
      VecCopy(x, z);
      detail::use_lane_reductions(z);
      PetscReal n12[2] = {0, 0}, a1 = 0, a2 = 0;
      VecNorm(z, NORM_1_AND_2, n12);
      VecNorm(x, NORM_1, &a1);
      VecNorm(x, NORM_2, &a2);
      EXPECT_EQ(n12[0], a1) << "local size " << n_local;
      EXPECT_NEAR(n12[1], a2, 1e-14 * a2) << "local size " << n_local;  // PETSc's two 2-norm paths
      VecDestroy(&z);
    }
    // VecAXPY: the lanes' y + alpha x bit for bit PETSc's (the BLAS's daxpy with Debian's
    // reference BLAS: a product and a sum, no FMA); alpha = 0 leaves y alone, NaN in x included
    for (const PetscScalar alpha : {PetscScalar(-0.37), PetscScalar(1.0), PetscScalar(0.0)}) {
      VecAXPY(y, alpha, x);
      VecAXPY(yl, alpha, xl);
      const PetscScalar *a0 = nullptr, *a1 = nullptr;
      VecGetArrayRead(y, &a0);
      VecGetArrayRead(yl, &a1);
      int differ = 0;
      for (PetscInt i = 0; i < n_local; ++i) differ += std::memcmp(&a0[i], &a1[i], sizeof(double)) != 0;
      EXPECT_EQ(differ, 0) << "alpha " << alpha << ", local size " << n_local;
      VecRestoreArrayRead(y, &a0);
      VecRestoreArrayRead(yl, &a1);
      if (alpha == PetscScalar(1.0) && n_local > 3) {  // a NaN in x, which alpha = 0 must not spread
        PetscScalar* xa2 = nullptr;
        VecGetArray(xl, &xa2);
        xa2[3] = std::nan("");
        VecRestoreArray(xl, &xa2);
        VecGetArray(x, &xa2);
        xa2[3] = std::nan("");
        VecRestoreArray(x, &xa2);
      }
    }
    for (Vec* v : {&x, &y, &xl, &yl}) VecDestroy(v);
  }
}

// The pressure matrix's product by ccdm's row loop (detail::use_row_mult) against PETSc's own
// SeqAIJ product on the same matrix and vector, bit for bit: a five-point stencil on a 20 x 37
// grid (rows of 3, 4 and 5 entries), then a few rows of other lengths (1, 2, 7) and an empty
// row; each rank its own sequential matrix. An MPIAIJ matrix is left alone.
TEST(GasParallel, RowMultAsPetscs) {
  const int nx = 20, nz = 37, n = nx * nz + 4;
  Mat A = nullptr;
  ASSERT_EQ(MatCreateSeqAIJ(PETSC_COMM_SELF, n, n, 7, nullptr, &A), 0);
  const auto val = [](int i, int j) { return std::sin(0.37 * i + 1.1 * j) * (1 + 1e-3 * j) - (i == j ? 5.0 : 0.0); };
  for (int k = 0; k < nz; ++k)
    for (int i = 0; i < nx; ++i) {
      const int c = k * nx + i;
      for (const int q : {c - nx, c - 1, c, c + 1, c + nx}) {
        if (q < 0 || q >= nx * nz || (q == c - 1 && i == 0) || (q == c + 1 && i == nx - 1)) continue;
        MatSetValue(A, c, q, val(c, q), INSERT_VALUES);
      }
    }
  const int r0 = nx * nz;  // row r0: one entry; r0 + 1: two; r0 + 2: seven; r0 + 3: none
  MatSetValue(A, r0, 3, val(r0, 3), INSERT_VALUES);
  MatSetValue(A, r0 + 1, 0, val(r0 + 1, 0), INSERT_VALUES);
  MatSetValue(A, r0 + 1, r0 + 1, val(r0 + 1, r0 + 1), INSERT_VALUES);
  for (const int q : {0, 5, 19, 40, 333, r0, r0 + 2}) MatSetValue(A, r0 + 2, q, val(r0 + 2, q), INSERT_VALUES);
  ASSERT_EQ(MatAssemblyBegin(A, MAT_FINAL_ASSEMBLY), 0);
  ASSERT_EQ(MatAssemblyEnd(A, MAT_FINAL_ASSEMBLY), 0);
  Vec x = nullptr, y0 = nullptr, y1 = nullptr;
  ASSERT_EQ(MatCreateVecs(A, &x, &y0), 0);
  VecDuplicate(y0, &y1);
  PetscScalar* xa = nullptr;
  VecGetArray(x, &xa);
  for (int i = 0; i < n; ++i) xa[i] = std::cos(0.71 * i) * std::exp(std::sin(0.13 * i)) * (i % 7 == 3 ? -1e8 : 1.0);
  VecRestoreArray(x, &xa);
  ASSERT_EQ(MatMult(A, x, y0), 0);  // PETSc's
  ASSERT_TRUE(detail::use_row_mult(A));
  VecSet(y1, 12345.0);  // every entry must be written
  ASSERT_EQ(MatMult(A, x, y1), 0);
  const PetscScalar *a0 = nullptr, *a1 = nullptr;
  VecGetArrayRead(y0, &a0);
  VecGetArrayRead(y1, &a1);
  int differ = 0;
  for (int i = 0; i < n; ++i) differ += a0[i] != a1[i] || std::signbit(a0[i]) != std::signbit(a1[i]);
  EXPECT_EQ(differ, 0) << "of " << n << " rows";
  EXPECT_EQ(a1[r0 + 3], 0.0);
  VecRestoreArrayRead(y0, &a0);
  VecRestoreArrayRead(y1, &a1);
  // new values, the same pattern: the product follows them
  MatScale(A, -0.5);
  ASSERT_EQ(MatMult(A, x, y1), 0);
  VecScale(y0, -0.5);
  PetscReal d = 0;
  VecAXPY(y1, -1.0, y0);
  VecNorm(y1, NORM_INFINITY, &d);
  EXPECT_EQ(d, 0.0);
  {  // a duplicate (whatever PETSc copies of A's operations) multiplies as A
    Mat C = nullptr;
    ASSERT_EQ(MatDuplicate(A, MAT_COPY_VALUES, &C), 0);
    Vec y2 = nullptr;
    VecDuplicate(y0, &y2);
    ASSERT_EQ(MatMult(C, x, y2), 0);
    VecAXPY(y2, -1.0, y0);
    VecNorm(y2, NORM_INFINITY, &d);
    EXPECT_EQ(d, 0.0);
    VecDestroy(&y2);
    MatDestroy(&C);
  }
  for (Vec* v : {&x, &y0, &y1}) VecDestroy(v);
  MatDestroy(&A);
  // a distributed matrix is not changed
  Mat B = nullptr;
  ASSERT_EQ(MatCreateAIJ(MPI_COMM_WORLD, 4, 4, PETSC_DETERMINE, PETSC_DETERMINE, 1, nullptr, 1, nullptr, &B), 0);
  PetscMPIInt size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  if (size > 1) {
    EXPECT_FALSE(detail::use_row_mult(B));
  }
  MatDestroy(&B);
}

// ccdm's fused CG (the pressure solver's default KSP type) against PETSc's KSPCG with the
// unpreconditioned norm on the same distributed SPD system (a variable-coefficient five-point
// Laplacian with a diagonal shift on a 23 x 31 grid, rows split by PETSc over the ranks): for
// preconditioners none, Jacobi and GAMG, from a zero and a nonzero guess, the same convergence
// reason and iteration count, residual histories equal to round-off, solutions to the
// tolerance; and the same outcome where CG stops early: b = 0 (converged before an iteration),
// the iteration limit, no norm (-ksp_norm_type none: max_it iterations), an indefinite matrix.
namespace fcg {
constexpr int kNx = 23, kNz = 31, kN = kNx * kNz;
Mat laplacian(bool indefinite) {
  Mat A = nullptr;
  MatCreateAIJ(MPI_COMM_WORLD, PETSC_DECIDE, PETSC_DECIDE, kN, kN, 5, nullptr, 4, nullptr, &A);
  PetscInt lo = 0, hi = 0;
  MatGetOwnershipRange(A, &lo, &hi);
  const auto k = [](int i, int j) { return 1.0 + 0.8 * std::sin(0.31 * i + 0.17 * j); };  // face coefficient
  for (PetscInt r = lo; r < hi; ++r) {
    const int i = int(r % kNx), j = int(r / kNx);
    double diag = 1e-3 * (1 + (r % 5));
    const auto add = [&](int ii, int jj, double c) {
      diag += c;
      if (ii < 0 || ii >= kNx || jj < 0 || jj >= kNz) return;  // Dirichlet: the diagonal only
      MatSetValue(A, r, PetscInt(jj * kNx + ii), -c, INSERT_VALUES);
    };
    add(i - 1, j, k(2 * i - 1, 2 * j));
    add(i + 1, j, k(2 * i + 1, 2 * j));
    add(i, j - 1, k(2 * i, 2 * j - 1));
    add(i, j + 1, k(2 * i, 2 * j + 1));
    if (indefinite && r % 3 == 1) diag = -diag;
    MatSetValue(A, r, r, diag, INSERT_VALUES);
  }
  MatAssemblyBegin(A, MAT_FINAL_ASSEMBLY);
  MatAssemblyEnd(A, MAT_FINAL_ASSEMBLY);
  return A;
}
void fill(Vec v, double a, double b) {
  PetscInt lo = 0, hi = 0;
  VecGetOwnershipRange(v, &lo, &hi);
  PetscScalar* x = nullptr;
  VecGetArray(v, &x);
  for (PetscInt r = lo; r < hi; ++r) x[r - lo] = std::sin(a * double(r) + b) + 0.3 * std::cos(0.05 * double(r));
  VecRestoreArray(v, &x);
}
struct Solve {
  KSPConvergedReason reason{};
  PetscInt its = 0;
  std::vector<PetscReal> hist;
  Vec x = nullptr;
};
// one solve of A x = b by `type` with the given options (from x0 if given, else from 0)
Solve solve(Mat A, Vec b, Vec x0, const char* type, const char* pc, double rtol, PetscInt max_it, bool no_norm) {
  Solve r;
  KSP ksp = nullptr;
  KSPCreate(MPI_COMM_WORLD, &ksp);
  KSPSetOperators(ksp, A, A);
  KSPSetType(ksp, type);
  PC p = nullptr;
  KSPGetPC(ksp, &p);
  PCSetType(p, pc);
  KSPSetNormType(ksp, no_norm ? KSP_NORM_NONE : KSP_NORM_UNPRECONDITIONED);
  KSPSetTolerances(ksp, rtol, 1e-50, 1e300, max_it);
  r.hist.assign(std::size_t(max_it) + 2, -1.0);
  KSPSetResidualHistory(ksp, r.hist.data(), PetscInt(r.hist.size()), PETSC_TRUE);
  VecDuplicate(b, &r.x);
  if (x0) {
    VecCopy(x0, r.x);
    KSPSetInitialGuessNonzero(ksp, PETSC_TRUE);
  }
  EXPECT_EQ(KSPSolve(ksp, b, r.x), 0) << type;
  KSPGetConvergedReason(ksp, &r.reason);
  KSPGetIterationNumber(ksp, &r.its);
  const PetscReal* h = nullptr;
  PetscInt nh = 0;
  KSPGetResidualHistory(ksp, &h, &nh);
  r.hist.resize(std::size_t(nh));
  KSPDestroy(&ksp);
  return r;
}
}  // namespace fcg

TEST(GasParallel, FusedCgAsPetscCg) {
  using namespace fcg;
  detail::register_fused_cg();
  Mat A = laplacian(false);
  Vec b = nullptr, x0 = nullptr, zero = nullptr;
  MatCreateVecs(A, &b, &x0);
  VecDuplicate(b, &zero);
  VecSet(zero, 0.0);
  fill(b, 0.37, 0.2);
  fill(x0, 0.11, 1.3);
  const auto compare = [&](const char* pc, Vec rhs, Vec guess, double rtol, PetscInt max_it, bool no_norm,
                           const std::string& what) -> fcg::Solve {
    fcg::Solve p = solve(A, rhs, guess, KSPCG, pc, rtol, max_it, no_norm);
    fcg::Solve f = solve(A, rhs, guess, detail::kFusedCG, pc, rtol, max_it, no_norm);
    EXPECT_EQ(f.reason, p.reason) << what;
    EXPECT_EQ(f.its, p.its) << what;
    EXPECT_EQ(f.hist.size(), p.hist.size()) << what;
    for (std::size_t i = 0; i < std::min(p.hist.size(), f.hist.size()); ++i)
      EXPECT_NEAR(f.hist[i], p.hist[i], 1e-8 * p.hist[0] + 1e-300) << what << ", iteration " << i;
    PetscReal xn = 0, dn = 0;
    VecNorm(p.x, NORM_2, &xn);
    VecAXPY(f.x, -1.0, p.x);
    VecNorm(f.x, NORM_2, &dn);
    EXPECT_LE(dn, 1e-7 * xn + 1e-300) << what;
    VecDestroy(&p.x);
    VecDestroy(&f.x);
    return p;
  };
  for (const char* pc : {PCNONE, PCJACOBI, PCGAMG})
    for (const bool guess : {false, true}) {
      const std::string what = std::string("pc ") + pc + (guess ? ", nonzero guess" : ", zero guess");
      const fcg::Solve p = compare(pc, b, guess ? x0 : nullptr, 1e-9, 500, false, what);
      EXPECT_GT(p.reason, 0) << what;
      EXPECT_GT(p.its, 1) << what;
    }
  {  // b = 0 from 0: converged at iteration 0, x = 0
    const fcg::Solve p = compare(PCJACOBI, zero, nullptr, 1e-9, 500, false, "b = 0");
    EXPECT_EQ(p.its, 0);
  }
  {  // the iteration limit
    const fcg::Solve p = compare(PCNONE, b, x0, 1e-12, 3, false, "max_it 3");
    EXPECT_EQ(p.reason, KSP_DIVERGED_ITS);
    EXPECT_EQ(p.its, 3);
  }
  {  // no norm: max_it iterations
    const fcg::Solve p = compare(PCJACOBI, b, nullptr, 1e-9, 4, true, "norm none");
    EXPECT_EQ(p.its, 4);
  }
  MatDestroy(&A);
  {  // an indefinite matrix: the same breakdown
    Mat M = laplacian(true);
    fcg::Solve p = solve(M, b, nullptr, KSPCG, PCNONE, 1e-9, 500, false);
    fcg::Solve f = solve(M, b, nullptr, detail::kFusedCG, PCNONE, 1e-9, 500, false);
    EXPECT_LT(p.reason, 0);
    EXPECT_EQ(f.reason, p.reason);
    EXPECT_EQ(f.its, p.its);
    VecDestroy(&p.x);
    VecDestroy(&f.x);
    MatDestroy(&M);
  }
  for (Vec* v : {&b, &x0, &zero}) VecDestroy(v);
}

// The gas solver's fused CG (with its own row product and band factor on one rank, the
// redundant band factor on several) against PETSc's CG with the same product and factor: the
// same iterations step by step while the factor is set up again every few steps and lagged in
// between, the same pressures to the tolerance.
TEST(GasParallel, FusedCgAsPetscCgInTheGasSolver) {
  MPI_Comm world = MPI_COMM_WORLD;
  const Partition p = slab_partition(kBed, world);
  parallel::CellHalo h(p, 1, world);
  GasParams prm = bed_params(Formulation::B);
  prm.rtol = 1e-9;
  prm.pc_lag = 4;  // a factor renewed every 4 matrix updates (the cap), lagged in between
  prm.factor_pc_lag = 4;
  GasSolver own(prm, h, world);
  prm.petsc_options = "-ksp_type cg";
  GasSolver petsc(prm, h, world);
  int total = 0;
  const int steps = 30;
  for (int s = 0; s < steps; ++s) {
    fill_inputs(own, h, s);
    fill_inputs(petsc, h, s);
    const auto a = own.step(2e-4, 1.3), b = petsc.step(2e-4, 1.3);
    ASSERT_TRUE(a.converged && b.converged);
    EXPECT_EQ(a.ksp_iterations, b.ksp_iterations) << "step " << s;
    total += a.ksp_iterations;
  }
  EXPECT_GT(total, steps);  // the lagged factor leaves more than one iteration on some steps
  double pscale = 0, diff = 0;
  for (int c = 0; c < h.n_owned(); ++c) {
    pscale = std::max(pscale, std::abs(petsc.pressure()[std::size_t(c)]));
    diff = std::max(diff, std::abs(own.pressure()[std::size_t(c)] - petsc.pressure()[std::size_t(c)]));
  }
  MPI_Allreduce(MPI_IN_PLACE, &pscale, 1, MPI_DOUBLE, MPI_MAX, world);
  ASSERT_GT(pscale, 100.0);  // a real bed pressure drop
  EXPECT_LE(diff, 1e-7 * pscale);
}

// A solver made without a source (GasParams::source = false, as the driver makes it) steps
// bit for bit as one whose source is left at zero, and refuses to hand out a source.
TEST(GasParallel, NoSourceAsZeroSource) {
  MPI_Comm world = MPI_COMM_WORLD;
  const Partition p = irregular_partition(kBed, world);
  parallel::CellHalo h(p, 1, world);
  GasParams prm = bed_params(Formulation::B);
  GasSolver with(prm, h, world);
  prm.source = false;
  GasSolver without(prm, h, world);
  EXPECT_THROW(without.source(), Error);
  for (int s = 0; s < 12; ++s) {
    fill_inputs(with, h, s, false);
    fill_inputs(without, h, s, false);
    const auto a = with.step(2e-4, 1.3), b = without.step(2e-4, 1.3);
    ASSERT_TRUE(a.converged && b.converged);
    ASSERT_EQ(a.ksp_iterations, b.ksp_iterations) << "step " << s;
  }
  int differ = 0;
  for (int c = 0; c < h.n_local(); ++c) {
    differ += with.pressure()[std::size_t(c)] != without.pressure()[std::size_t(c)];
    for (int k = 0; k < 3; ++k) {
      differ += with.face_velocity()[std::size_t(c)][k] != without.face_velocity()[std::size_t(c)][k];
      differ += with.cell_velocity()[std::size_t(c)][k] != without.cell_velocity()[std::size_t(c)][k];
    }
  }
  EXPECT_EQ(differ, 0);
}

// The step's diagnostics come from the checks that correct() accumulates as it writes u and the
// mass residual (vector kernels, their scalar tails and the edge cells): they must be the
// largest |mass residual| over the owned cells of every rank, and that over the reference flux
// max(|U| A_z, the largest |u_a| A_a of an owned face), exactly, with the vector lanes and
// without.
TEST(GasParallel, StepDiagnosticsAsTheFields) {
  MPI_Comm world = MPI_COMM_WORLD;
  const Partition p = irregular_partition(kBed, world);
  parallel::CellHalo h(p, 1, world);
  const Vec3 hs = kBed.spacing();
  const double area[3] = {hs.y * hs.z, hs.x * hs.z, hs.x * hs.y};  // (the solver's face areas)
  for (const bool lanes : {true, false}) {
    if (lanes && !detail::set_predict_lanes(true)) continue;  // (no AVX-512F: the scalar kernels only)
    detail::set_predict_lanes(lanes);
    GasSolver g(bed_params(Formulation::A), h, world);
    for (int s = 0; s < 24; ++s) {
      fill_inputs(g, h, s);
      if (s >= 12)  // then a dense top layer: the fastest gas at the outlet (boundary cells)
        for (int c = 0; c < h.n_owned(); ++c)
          if (kBed.ijk(h.global_of_local(c))[2] == kBed.n[2] - 1) g.voidage()[std::size_t(c)] = 0.45;
      const auto st = g.step(2e-4, 1.3);
      ASSERT_TRUE(st.converged);
      double loc[2] = {0, 0}, glob[2];
      for (int c = 0; c < h.n_owned(); ++c) {
        loc[0] = std::max(loc[0], std::abs(g.mass_residual()[std::size_t(c)]));
        for (int a = 0; a < 3; ++a) loc[1] = std::max(loc[1], std::abs(g.face_velocity()[std::size_t(c)][a]) * area[a]);
      }
      MPI_Allreduce(loc, glob, 2, MPI_DOUBLE, MPI_MAX, world);
      ASSERT_GT(glob[0], 0.0);
      EXPECT_EQ(st.max_mass_residual, glob[0]) << "step " << s << (lanes ? " (lanes)" : "");
      EXPECT_EQ(st.relative_mass_residual, glob[0] / std::max(std::abs(st.inlet_velocity) * area[2], glob[1]))
          << "step " << s << (lanes ? " (lanes)" : "");
    }
  }
  detail::set_predict_lanes(true);
}

TEST(GasParallel, SmallGridIterationsAsSerialSlabs) { iterations_as_serial(kBed, false); }
TEST(GasParallel, SmallGridIterationsAsSerialIrregular) { iterations_as_serial(kBed, true); }
TEST(GasParallel, SmallGridIterationsAsSerial3d) { iterations_as_serial(kBed3d, true); }
TEST(GasParallel, SameAnswerAsSerialModelAIrregular) { compare_with_serial(Formulation::A, true); }
TEST(GasParallel, SameAnswerAsSerial3dFreeSlip) {
  compare_with_serial(Formulation::B, true, kBed3d, GasWalls::free_slip);
}

TEST(GasParallel, ParamsFromCase) {
  Case c;
  c.domain.lo = {0, 0, 0};
  c.domain.hi = {0.065, 0.0081, 0.26};
  c.domain.boundaries = {BoundaryKind::periodic, BoundaryKind::wall, BoundaryKind::wall};
  Gas g;
  g.density = 1.2;
  g.viscosity = 2e-5;
  g.cells = {10, 1, 40};
  g.formulation = Formulation::A_surface;
  g.walls = GasWalls::free_slip;
  g.solver.rtol = 1e-7;
  g.solver.petsc_options = "-pc_type hypre";
  c.gas = g;
  const GasParams p = GasParams::from_case(c);
  EXPECT_EQ(p.density, 1.2);
  EXPECT_EQ(p.viscosity, 2e-5);
  EXPECT_EQ(p.grid.n, (std::array<int, 3>{10, 1, 40}));
  EXPECT_EQ(p.grid.hi, c.domain.hi);
  EXPECT_EQ(p.formulation, Formulation::A_surface);
  EXPECT_EQ(p.walls, GasWalls::free_slip);
  EXPECT_EQ(p.periodic, (std::array<bool, 3>{true, false, false}));
  EXPECT_EQ(p.rtol, 1e-7);
  EXPECT_EQ(p.petsc_options, "-pc_type hypre");
}

// pc_lag = 1: history-free solver, so the restart agrees to rounding; otherwise to the tolerance.
void state_round_trip(int pc_lag) {
  MPI_Comm world = MPI_COMM_WORLD;
  const Partition p = irregular_partition(kBed, world);
  parallel::CellHalo h(p, 1, world);
  GasParams prm = bed_params(Formulation::B);
  prm.pc_lag = pc_lag;
  GasSolver a(prm, h, world);
  for (int s = 0; s < 5; ++s) {
    fill_inputs(a, h, s);
    a.step(2e-4, s < 3 ? 1.0 : 1.4);  // restart in the middle of a ramp
  }
  const GasState st = a.state();
  GasSolver b(prm, h, world);
  b.set_state(st);
  EXPECT_EQ(b.time(), a.time());
  for (int s = 5; s < 8; ++s) {
    fill_inputs(a, h, s);
    fill_inputs(b, h, s);
    const auto ra = a.step(2e-4, 1.4), rb = b.step(2e-4, 1.4);
    EXPECT_EQ(ra.inlet_velocity, rb.inlet_velocity);
  }
  double ps = 0, us = 0;
  for (int c = 0; c < h.n_owned(); ++c) {
    ps = std::max(ps, std::abs(a.pressure()[std::size_t(c)]));
    us = std::max(us, norm(a.face_velocity()[std::size_t(c)]));
  }
  for (int c = 0; c < h.n_local(); ++c) {
    // history-free: rounding level only (PETSc's parallel multigrid set-up sums in message
    // arrival order); lagged preconditioner: the solver tolerance
    const double tol = pc_lag == 1 ? 1e-12 : 1e-9;
    EXPECT_NEAR(a.pressure()[std::size_t(c)], b.pressure()[std::size_t(c)], tol * ps);
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(a.face_velocity()[std::size_t(c)][k], b.face_velocity()[std::size_t(c)][k], tol * us);
  }
}

TEST(GasParallel, StateRoundTripExact) { state_round_trip(1); }
TEST(GasParallel, StateRoundTripLaggedPc) { state_round_trip(20); }

TEST(GasParallel, MisspelledPetscOptionIsAnError) {
  MPI_Comm world = MPI_COMM_WORLD;
  const Partition p = slab_partition(kBed, world);
  parallel::CellHalo h(p, 1, world);
  GasParams prm = bed_params(Formulation::B);
  prm.petsc_options = "-ksp_rtoll 1e-3";
  {
    GasSolver g(prm, h, world);
    fill_inputs(g, h, 0);
    try {
      g.step(1e-4, 1.0);
      FAIL() << "an unused PETSc option must be reported";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("ksp_rtoll"), std::string::npos) << e.what();
    }
  }
  // it does not linger: the next solver runs clean
  GasSolver g2(bed_params(Formulation::B), h, world);
  fill_inputs(g2, h, 0);
  EXPECT_TRUE(g2.step(1e-4, 1.0).converged);
}

TEST(GasParallel, PetscOptionsAreHonoured) {
  MPI_Comm world = MPI_COMM_WORLD;
  const Partition p = slab_partition(kBed, world);
  parallel::CellHalo h(p, 1, world);
  GasParams prm = bed_params(Formulation::B);
  // an unpreconditioned CG limited to 2 iterations cannot reach 1e-12: the step must throw
  // a NumericalError naming a cell
  prm.petsc_options = "-pc_type none -ksp_max_it 2";
  {
    GasSolver g(prm, h, world);
    fill_inputs(g, h, 0);
    try {
      g.step(1e-4, 1.0);
      FAIL() << "the iteration limit from the options was not applied";
    } catch (const NumericalError& e) {
      EXPECT_NE(std::string(e.what()).find("in cell"), std::string::npos) << e.what();
    }
  }
  // hypre BoomerAMG, as the documentation promises
  prm.petsc_options = "-pc_type hypre";
  GasSolver g(prm, h, world);
  for (int s = 0; s < 3; ++s) {
    fill_inputs(g, h, s);
    const auto st = g.step(1e-4, 1.0);
    EXPECT_TRUE(st.converged);
    EXPECT_LT(st.relative_mass_residual, 1e-9);
  }
}

// Each kind of bad input (NaN voidage, voidage above 1, negative beta, infinite particle
// velocity, NaN source, infinite or NaN beta) is refused, naming its cell, on any rank count.
TEST(GasParallel, InvalidInputNamesTheCell) {
  MPI_Comm world = MPI_COMM_WORLD;
  const Partition p = irregular_partition(kBed, world);
  parallel::CellHalo h(p, 1, world);
  const std::int64_t bad = kBed.index(7, 0, 11);
  const int l = h.local_of_global(bad);
  const bool mine = l >= 0 && l < h.n_owned();
  for (int kind = 0; kind < 7; ++kind) {
    GasSolver g(bed_params(Formulation::B), h, world);
    fill_inputs(g, h, 0);
    if (mine) {
      const std::size_t c = std::size_t(l);
      if (kind == 0) g.voidage()[c] = std::nan("");
      if (kind == 1) g.voidage()[c] = 1.5;
      if (kind == 2) g.beta()[c] = -1.0;
      if (kind == 3) g.particle_velocity()[c].y = std::numeric_limits<double>::infinity();
      if (kind == 4) g.source()[c].z = std::nan("");
      if (kind == 5) g.beta()[c] = std::numeric_limits<double>::infinity();
      if (kind == 6) g.beta()[c] = std::nan("");
    }
    try {
      g.step(1e-4, 1.0);
      FAIL() << "bad input " << kind << " accepted";
    } catch (const NumericalError& e) {
      EXPECT_NE(std::string(e.what()).find("(7, 0, 11)"), std::string::npos) << kind << ": " << e.what();
    }
  }
}

}  // namespace
}  // namespace ccdm::gas::test
