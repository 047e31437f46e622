// BandCholesky: see band_cholesky.hpp.
#include "band_cholesky.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <type_traits>

#include "ccdm/core/cpu.hpp"
#include "ccdm/core/error.hpp"

// The kernels are compiled twice on x86-64, for the baseline (SSE2) and for AVX2, and the CPU
// picks (as the coupling layer's kernels do): 4-wide multiply-adds with AVX2. No FMA: the two
// versions do the same multiplications and additions in the same order, so they give the same
// answer to the bit.
#if defined(__x86_64__) && defined(__GNUC__)
#define CCDM_BAND_AVX2 1
#endif

namespace ccdm::gas::detail {
namespace {
using V4 = double __attribute__((vector_size(32)));
using F4 = float __attribute__((vector_size(16)));

// n groups of 4 doubles in v, from its first 32-byte boundary
std::vector<double>& assign_groups(std::vector<double>& v, std::size_t n) {
  v.assign(4 * n + 4, 0.0);
  return v;
}
// nb 4 x 4 blocks of floats in v, from its first 16-byte boundary
std::vector<float>& assign_blocks(std::vector<float>& v, std::size_t nb) {
  v.assign(16 * nb + 4, 0.0f);
  return v;
}
// The vectors of type Vec in the buffer at p, from its first sizeof(Vec)-byte boundary (the
// buffers hold one vector of slack); const in, const out.
template <class Vec, class D>
auto aligned_view(D* p) {
  constexpr std::uintptr_t m = sizeof(Vec) - 1;
  const auto a = (reinterpret_cast<std::uintptr_t>(p) + m) & ~m;
  if constexpr (std::is_const_v<D>)
    return reinterpret_cast<const Vec*>(a);
  else
    return reinterpret_cast<Vec*>(a);
}
template <class D>
auto blocks(D* p) {
  return aligned_view<F4>(p);
}
template <class D>
auto groups(D* p) {
  return aligned_view<V4>(p);
}

bool avx2_enabled = true;
bool band_avx2() { return avx2_enabled && cpu_has_avx2(); }

// Right-looking band Cholesky of the columns c (see factor); false if a pivot is not positive.
inline __attribute__((always_inline)) bool factor_columns(int n, int w, double* c, double* dinv) {
  const std::size_t ld = std::size_t(w) + 1;
  for (int j = 0; j < n; ++j) {
    double* __restrict cj = c + std::size_t(j) * ld;
    const double d = cj[0];
    if (!(d > 0) || !std::isfinite(d)) return false;
    const double l = std::sqrt(d), inv = 1.0 / l;
    cj[0] = l;
    dinv[j] = inv;
    for (int k = 1; k <= w; ++k) cj[k] *= inv;
    for (int k = 1; k <= w; ++k) {
      const double lk = cj[k];
      double* __restrict ck = c + std::size_t(j + k) * ld;
      const double* __restrict src = cj + k;
      for (int t = 0; t <= w - k; ++t) ck[t] -= lk * src[t];
    }
  }
  return true;
}
bool factor_columns_generic(int n, int w, double* c, double* dinv) { return factor_columns(n, w, c, dinv); }
#ifdef CCDM_BAND_AVX2
__attribute__((target("avx2"))) bool factor_columns_avx2(int n, int w, double* c, double* dinv) {
  return factor_columns(n, w, c, dinv);
}
#endif

struct SolveData {
  int n, ng, nq;
  V4* y;          // nq zero groups, ng groups, nq zero groups
  const F4* blk;  // (ng + nq) x nq blocks of 4 columns (see factor)
  const double* dg;
};

inline __attribute__((always_inline)) void solve_groups(const SolveData& sd, const double* b, double* x) {
  const int n = sd.n, ng = sd.ng, nq = sd.nq;
  V4* __restrict y = sd.y + nq;
  const F4* __restrict blk = sd.blk;
  const double* __restrict dg = sd.dg;
  // L y = b, four rows at a time: the older column groups' part as 4-wide multiply-adds (four
  // partial sums, the newest group last: only it waits for the previous rows), then the 4 x 4
  // triangle. The critical path is the triangle, not a chain of stores and reloads.
  for (int g = 0; g < ng; ++g) {
    V4 a0{}, a1{}, a2{}, a3{};
    const F4* f = blk + std::size_t(g) * std::size_t(nq) * 4;
    for (int q = nq; q >= 1; --q) {
      const F4* c = f + std::size_t(q - 1) * 4;
      const V4 yq = y[g - q];
      a0 += __builtin_convertvector(c[0], V4) * yq[0];
      a1 += __builtin_convertvector(c[1], V4) * yq[1];
      a2 += __builtin_convertvector(c[2], V4) * yq[2];
      a3 += __builtin_convertvector(c[3], V4) * yq[3];
    }
    const V4 s = (a0 + a1) + (a2 + a3);
    const double* d = dg + std::size_t(g) * 12;
    const int i = 4 * g;
    const double z0 = (i < n ? b[i] : 0.0) - s[0], z1 = (i + 1 < n ? b[i + 1] : 0.0) - s[1];
    const double z2 = (i + 2 < n ? b[i + 2] : 0.0) - s[2], z3 = (i + 3 < n ? b[i + 3] : 0.0) - s[3];
    const double y0 = z0 * d[8];
    const double y1 = (z1 - d[0] * y0) * d[9];
    const double y2 = (z2 - d[1] * y0 - d[2] * y1) * d[10];
    const double y3 = (z3 - d[3] * y0 - d[4] * y1 - d[5] * y2) * d[11];
    y[g] = V4{y0, y1, y2, y3};
  }
  // L^T x = y, from the last group up: column u of group g meets the rows of group g + q in
  // block q of row group g + q (the same blocks, read by column): one 4-wide partial sum per
  // column, summed across at the end; then the 4 x 4 triangle transposed.
  for (int g = ng - 1; g >= 0; --g) {
    V4 a0{}, a1{}, a2{}, a3{};
    for (int q = nq; q >= 1; --q) {
      const F4* c = blk + (std::size_t(g + q) * std::size_t(nq) + std::size_t(q - 1)) * 4;
      const V4 xq = y[g + q];
      a0 += __builtin_convertvector(c[0], V4) * xq;
      a1 += __builtin_convertvector(c[1], V4) * xq;
      a2 += __builtin_convertvector(c[2], V4) * xq;
      a3 += __builtin_convertvector(c[3], V4) * xq;
    }
    const V4 z = y[g];
    const double* d = dg + std::size_t(g) * 12;
    const double x3 = (z[3] - ((a3[0] + a3[1]) + (a3[2] + a3[3]))) * d[11];
    const double x2 = (z[2] - ((a2[0] + a2[1]) + (a2[2] + a2[3])) - d[5] * x3) * d[10];
    const double x1 = (z[1] - ((a1[0] + a1[1]) + (a1[2] + a1[3])) - d[2] * x2 - d[4] * x3) * d[9];
    const double x0 = (z[0] - ((a0[0] + a0[1]) + (a0[2] + a0[3])) - d[0] * x1 - d[1] * x2 - d[3] * x3) * d[8];
    y[g] = V4{x0, x1, x2, x3};
  }
  for (int g = 0; g < ng; ++g)
    for (int t = 0; t < 4 && 4 * g + t < n; ++t) x[4 * g + t] = y[g][t];
}
void solve_generic(const SolveData& sd, const double* b, double* x) { solve_groups(sd, b, x); }
#ifdef CCDM_BAND_AVX2
__attribute__((target("avx2"))) void solve_avx2(const SolveData& sd, const double* b, double* x) {
  solve_groups(sd, b, x);
}
#endif
}  // namespace

bool BandCholesky::enable_avx2(bool enabled) {
  avx2_enabled = enabled;
  return band_avx2();
}

int BandCholesky::bandwidth(int n, const int* row_ptr, const int* col) {
  int w = 0;
  for (int i = 0; i < n; ++i)
    for (int p = row_ptr[i]; p < row_ptr[i + 1]; ++p) w = std::max(w, std::abs(col[p] - i));
  return w;
}

bool BandCholesky::factor(int n, int w, const int* row_ptr, const int* col, const double* val) {
  CCDM_CHECK(n >= 0 && w >= 0, "band Cholesky: bad size");
  // Column j of L at c[j*ld]: L(j + k, j) at offset k (the diagonal at k = 0), k <= w; w columns
  // of padding at the end take the updates that fall past the last row.
  const std::size_t ld = std::size_t(w) + 1;
  std::vector<double> c((std::size_t(n) + std::size_t(w)) * ld, 0.0);
  for (int i = 0; i < n; ++i)
    for (int p = row_ptr[i]; p < row_ptr[i + 1]; ++p) {
      const int j = col[p];
      if (j > i) continue;
      CCDM_CHECK(i - j <= w, "band Cholesky: an entry lies outside the band");
      c[std::size_t(j) * ld + std::size_t(i - j)] += val[p];
    }
  std::vector<double> dinv(static_cast<std::size_t>(n));
  // Right-looking, column by column: L(j,j) = sqrt(A(j,j)), the column below it scaled, then
  // its outer product taken off the columns to its right (unit-stride updates, no reductions).
#ifdef CCDM_BAND_AVX2
  const bool ok = band_avx2() ? factor_columns_avx2(n, w, c.data(), dinv.data())
                              : factor_columns_generic(n, w, c.data(), dinv.data());
#else
  const bool ok = factor_columns_generic(n, w, c.data(), dinv.data());
#endif
  if (!ok) return false;
  // The solves' layout: groups of four rows. Row group g's entries in the column groups
  // g-1 .. g-Q (Q = ceil(w/4)) as 4 x 4 blocks of floats, one 4-vector per column (lane = row;
  // the forward solve reads them by column, the backward one takes the same vectors' dot
  // products), Q zero groups of blocks past the last; in double, the strict lower triangle and
  // the inverse diagonal of the group's own 4 x 4 block. Rows past n (the last group's padding)
  // are the identity.
  const int ng = (n + 3) / 4, q_max = (w + 3) / 4;
  F4* blk4 = blocks(assign_blocks(blk_, (std::size_t(ng) + std::size_t(q_max)) * std::size_t(q_max)).data());
  diag_.assign(std::size_t(ng) * 12, 0.0);
  static constexpr int kDiagSlot[4][4] = {{-1, -1, -1, -1}, {0, -1, -1, -1}, {1, 2, -1, -1}, {3, 4, 5, -1}};
  for (int j = 0; j < n; ++j) {
    const double* cj = c.data() + std::size_t(j) * ld;
    const int gc = j / 4, u = j % 4;
    for (int k = 1; k <= w && j + k < n; ++k) {
      const int i = j + k, g = i / 4, t = i % 4, q = g - gc;
      if (q == 0) {
        diag_[std::size_t(g) * 12 + std::size_t(kDiagSlot[t][u])] = cj[k];
      } else {
        const std::size_t blk = (std::size_t(g) * std::size_t(q_max) + std::size_t(q - 1)) * 4;
        blk4[blk + std::size_t(u)][t] = float(cj[k]);  // L(row 4g+t, col 4(g-q)+u)
      }
    }
  }
  for (int i = 0; i < 4 * ng; ++i)
    diag_[std::size_t(i / 4) * 12 + 8 + std::size_t(i % 4)] = i < n ? dinv[std::size_t(i)] : 1.0;
  n_ = n;
  w_ = w;
  ng_ = ng;
  q_ = q_max;
  assign_groups(y_, std::size_t(ng) + 2 * std::size_t(q_max));
  return true;
}

void BandCholesky::solve(const double* b, double* x) const {
  const SolveData sd{n_, ng_, q_, groups(y_.data()), blocks(blk_.data()), diag_.data()};
#ifdef CCDM_BAND_AVX2
  if (band_avx2()) return solve_avx2(sd, b, x);
#endif
  solve_generic(sd, b, x);
}

}  // namespace ccdm::gas::detail
