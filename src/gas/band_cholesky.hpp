// BandCholesky: Cholesky factor L L^T of a symmetric positive definite band matrix, in the
// matrix's own ordering, as a preconditioner. The pressure system of a quasi-2D grid on one
// rank is such a matrix: a five-point stencil whose half bandwidth w is the grid's row length
// (20 on the paper's 20 x 1 x 80 grid). Factored in double as dense columns of the band; for
// the solves the factor is kept in float, by row groups of eight: each group's blocks in the
// older column groups (8-float columns for the forward substitution, 8-float rows for the
// backward one), the inverse of its own 8 x 8 triangle (and the inverse's transpose), and the
// previous group's block premultiplied by that inverse (M_g = L_gg^-1 L_g,g-1, and
// N_g = L_gg^-T L_g+1,g^T for the back substitution). The substitutions are then 8-wide
// multiply-adds (one AVX-512 register) off the critical path, which is one 8 x 8 product per
// group, applied after the inverse (a product, eight independent columns) has taken the older
// groups' part: 2.5x fewer dependent steps than with 4-row groups. Stored: 2.7 n (w + 1)
// floats on the paper's grid (350 KB; PETSc's nested-dissection factor there: ~12.6 n doubles
// and their indices, 240 KB). A float factor makes F^-1 A = I + O(1e-7 cond): CG, warm started,
// still converges in the iterations it took with the exact factor (one per step in the
// fluidized bed). Used as the gas pressure preconditioner (PressureSolver, PCSHELL) when the
// band is narrow; see docs/performance-gas-coupling.md.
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

  // The vector kernels where the CPU has them (the default: AVX-512F, else AVX2), or the baseline
  // ones; enable_avx2(false) selects the baseline, enable_avx512(false) at most AVX2. Each returns
  // whether that instruction set is used now. All give the same answer to the bit (the same
  // operations lane by lane, no FMA); for tests.
  static bool enable_avx2(bool enabled);
  static bool enable_avx512(bool enabled);

  std::int64_t stored_entries() const { return std::int64_t(n_) * (w_ + 1); }  // the band of L

 private:
  int n_ = 0, w_ = 0, ng_ = 0, q_ = 1;  // ng_ groups of 8 rows; q_ = max(1, ceil(w_/8)) column groups
  int cq_ = 0, ncol_ = 0;               // see SolveData in band_cholesky.cpp
  // per row group, 2 ncol_ vectors of 8 floats from the first 32-byte boundary: the columns of
  // its blocks L_g,g-q (q = q_ .. 2, of the oldest the last cq_), then the rows of L_g+q,g (of
  // the oldest the first cq_)
  std::vector<float> blk_;
  // per row group, 16 vectors of 8 floats: the columns of the inverse of the group's own 8 x 8
  // triangle of L, then those of its transpose
  std::vector<float> tri_;
  // per row group, 16 vectors of 8 floats: the columns of L_gg^-1 L_g,g-1 (zero for the first
  // group), then those of L_gg^-T L_g+1,g^T (zero for the last): the previous group's part of the
  // forward solve and the next group's of the backward one, applied after the group's own
  // triangle
  std::vector<float> nb_;
  // the solves' work vector, groups of 8 doubles from the first 64-byte boundary: q_ zero
  // groups, the ng_ groups of unknowns, q_ zero groups
  mutable std::vector<double> y_;
  std::vector<double> work_;  // the factor's dense band columns (kept: no allocation per factor)
};

}  // namespace ccdm::gas::detail
