// BandCholesky: Cholesky factor L L^T of a symmetric positive definite band matrix, in the
// matrix's own ordering, as a preconditioner. The pressure system of a quasi-2D grid on one
// rank is such a matrix: a five-point stencil whose half bandwidth w is the grid's row length
// (20 on the paper's 20 x 1 x 80 grid). Factored in double as dense columns of the band; for
// the solves the off-diagonal part is kept in float, in 4 x 4 blocks of row groups of four,
// and each group's own 4 x 4 triangle as its inverse (and the inverse's transpose), also in
// float. In a coupled step the solve runs with its factor evicted from cache by the particle
// work, so its cost is the bytes it reads: n (w + 1) floats (128 KB on the paper's grid)
// against ~12.6 n doubles and their indices for PETSc's nested-dissection factor there
// (240 KB). The 4-row groups make the forward and back substitutions 4-wide multiply-adds off
// the critical path, which is then one 4 x 4 product per group: the previous group's block
// premultiplied by the inverse of the group's own triangle (M_g = L_gg^-1 L_g,g-1, and
// N_g = L_gg^-T L_g+1,g^T for the back substitution), applied after that inverse (a product,
// four independent columns) has taken the older groups' part. A float factor makes
// F^-1 A = I + O(1e-7 cond): CG, warm started, still converges in the iterations it took with
// the exact factor (one per step in the fluidized bed). Used as the gas pressure
// preconditioner (PressureSolver, PCSHELL) when the band is narrow; see
// docs/performance-gas-coupling.md.
#pragma once
#include <cstdint>
#include <vector>

namespace ccdm::gas::detail {

class BandCholesky {
 public:
  // Half bandwidth of a CSR pattern: max |i - j| over its entries.
  static int bandwidth(int n, const int* row_ptr, const int* col);

  // Factor the n x n matrix given in CSR (rows sorted or not; only entries with j <= i are read,
  // so both triangles or the lower one may be given) within half bandwidth w (entries outside
  // it are an error). Returns false if a pivot is not positive (the matrix is not positive
  // definite); the object then keeps its previous factor, if any.
  bool factor(int n, int w, const int* row_ptr, const int* col, const double* val);

  // x = (L L^T)^-1 b with the float-stored factor (b - A x is ~1e-7 cond(A) ||b||); x may
  // alias b.
  void solve(const double* b, double* x) const;

  // The AVX2 kernels where the CPU has AVX2 (the default), or the baseline ones; returns whether
  // AVX2 is used now. Both give the same answer to the bit (no FMA); for tests.
  static bool enable_avx2(bool enabled);

  std::int64_t stored_entries() const { return std::int64_t(n_) * (w_ + 1); }  // the band of L

 private:
  int n_ = 0, w_ = 0, ng_ = 0, q_ = 0;  // ng_ groups of 4 rows; q_ = ceil(w_/4) column groups
  // Per row group g (and q_ zero groups past the last), q_ - 1 4 x 4 blocks: block q = 2..q_
  // holds L(4g + t, 4(g-q) + u), 4 floats per column u, from the first 16-byte boundary (the
  // block q = 1 lives on in M_g and N_g-1).
  std::vector<float> blk_;
  // per row group, 8 x 4 floats from the first 16-byte boundary: the columns of the inverse of
  // the group's own 4 x 4 triangle of L, then those of its transpose
  std::vector<float> tri_;
  // per row group, 8 x 4 floats from the first 16-byte boundary: the columns of
  // L_gg^-1 L_g,g-1 (zero for the first group), then those of L_gg^-T L_g+1,g^T (zero for the
  // last): the previous group's part of the forward solve and the next group's of the backward
  // one, applied after the group's own triangle
  std::vector<float> nb_;
  // the solves' work vector, groups of 4 doubles from the first 32-byte boundary: q_ zero
  // groups, the ng_ groups of unknowns, q_ zero groups
  mutable std::vector<double> y_;
  std::vector<double> work_;  // the factor's dense band columns (kept: no allocation per factor)
};

}  // namespace ccdm::gas::detail
