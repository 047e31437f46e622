// PressureSolver: the PETSc adapter of the gas layer (the only gas code that sees PETSc).
// One MPIAIJ matrix over the partitioned cells (row = the halo's packed, rank-contiguous index
// of the partition cell), assembled with a fixed nonzero pattern (values only change), and one
// KSP. The pressure system: no options prefix, default CG + GAMG (a Cholesky factor on one rank
// with a small non-singular grid: BandCholesky through a PCSHELL when the band is narrow, else
// PETSc's); every option from the options database honoured. The same
// class solves the optional implicit momentum systems (prefix gas_momentum_, BiCGStab + ILU).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "ccdm/parallel/cell_halo.hpp"

struct _p_Vec;  // PETSc's Vec is a _p_Vec*
struct _p_Mat;  // PETSc's Mat is a _p_Mat*

namespace ccdm::gas::detail {

// v's dot products and 2-norm (VecDot, VecTDot, VecNorm NORM_2) with the local sums in vector
// lanes instead of the BLAS's ddot_, the same global sum over v's communicator; the other norms
// as before. For vectors of PETSc's standard MPI or sequential type (others are left alone);
// PressureSolver applies it to its KSP's vectors. Results differ from PETSc's at round-off.
void use_lane_reductions(_p_Vec* v);

// A's product y = A x (MatMult) by ccdm's row loop over a copy of A's nonzero pattern (taken
// now: A's pattern must not change afterwards), the rows of five entries unrolled: each row
// summed in PETSc's order, the same doubles as PETSc's SeqAIJ product, without its per-row
// loop set-up. For MATSEQAIJ only; returns whether A now uses it. PressureSolver applies it to
// its one-rank matrix.
bool use_row_mult(_p_Mat* A);

// Rows of the owned cells: row r has entries ptr[r] .. ptr[r+1] of (col, val); col is a packed
// index (CellHalo::packed_of_global). The pattern must not change between calls.
struct PressureRows {
  std::vector<int> ptr{0};
  std::vector<std::int64_t> col;
  std::vector<double> val;
};

struct PressureSolveResult {
  int iterations = 0;
  int reason = 0;
  double residual_norm = 0;
  double rhs_norm = 0;
  double tolerance = 0;                // max(rtol ||b||, atol) of this solve
  std::int64_t worst_packed_row = -1;  // row of the largest |residual| (only if diverged)
  double worst_residual = 0;
};

struct LinearSolverConfig {
  bool symmetric = true;         // SPD (pressure): CG + GAMG; otherwise BiCGStab + (block) ILU
  bool singular = false;         // constant null space (no Dirichlet boundary)
  const char* prefix = nullptr;  // PETSc options prefix (nullptr: none)
  double rtol = 1e-8, atol = 1e-50;
  int pc_lag = 1;
  // The direct (band factor) preconditioners, with pc_lag > 1: set up again after at most
  // max(pc_lag, factor_lag) matrix updates, and (factor_cost > 0: a set-up's cost in solver
  // iterations) when the extra iterations of the last solves cost more per solve than the
  // factor has on average since its set-up (see matrix_changed; docs/performance-gas-coupling.md
  // "Session 24").
  int factor_lag = 0, factor_cost = 0;
  bool check_options = true;  // report unused options after the first solve
};

class PressureSolver {
 public:
  PressureSolver(const parallel::CellHalo& halo, const LinearSolverConfig& cfg, const std::string& petsc_options);
  ~PressureSolver();
  PressureSolver(const PressureSolver&) = delete;
  PressureSolver& operator=(const PressureSolver&) = delete;

  // New matrix values (the first call fixes the pattern). Collective.
  void set_matrix(const PressureRows& rows);
  // The matrix's own array of values when it holds the entries of the rows in their order (one
  // rank, after the first set_matrix; nullptr otherwise): a caller may write the next values
  // there (in the order of rows.val) and call values_written() instead of set_matrix (no copy).
  double* values_in_place();
  void values_written();
  // Instead (one rank, values_in_place): the caller keeps the matrix as its own operator. The
  // solver's products y = A x are then op.product's (the doubles of the AIJ product of the values
  // the caller would write), and the values are written (op.fill, into values_in_place()) only
  // when a preconditioner set-up reads them. Returns whether the solver takes it: only with the
  // band factor preconditioner, a CG method and no option that reads the matrix's values (else
  // the caller writes the values as before). After it, each new matrix is operator_changed()
  // instead of values_written(); end_operator() writes the values and ends it.
  struct MatrixOperator {
    void* ctx = nullptr;
    void (*product)(void* ctx, const double* x, double* y) = nullptr;
    void (*fill)(void* ctx, double* values) = nullptr;
  };
  bool use_operator(const MatrixOperator& op);
  void operator_changed();
  void end_operator();
  // Solve A x = b over the owned cells; x holds the initial guess (warm start) on entry.
  // Converged when ||b - A x|| <= max(rtol ||b||, atol); atol < 0 keeps the configured one.
  // rhs_norm: ||b|| if the caller knows it (saves a reduction), else < 0. The reported residual
  // is the KSP's own (true for CG); the true residual is computed only on failure.
  // zero_guess: start from x = 0 (x is not read) with b the residual of a system the caller
  // shifted, A dx = b0 - A x0; rhs_norm must then be ||b0|| (>= 0), and the test is
  // ||b - A dx|| <= max(rtol ||b0||, atol), that of A x = b0 with x = x0 + dx.
  PressureSolveResult solve(const double* b, double* x, double atol = -1, double rhs_norm = -1,
                            bool zero_guess = false);

 private:
  bool matrix_changed();  // the preconditioner's lag, the KSP's operators; whether it is set up again
  struct Impl;
  Impl* impl_;
};

}  // namespace ccdm::gas::detail
