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
inline __attribute__((always_inline)) bool factor_columns(int n, int w, double* c) {
  const std::size_t ld = std::size_t(w) + 1;
  for (int j = 0; j < n; ++j) {
    double* __restrict cj = c + std::size_t(j) * ld;
    const double d = cj[0];
    if (!(d > 0) || !std::isfinite(d)) return false;
    const double l = std::sqrt(d), inv = 1.0 / l;
    cj[0] = l;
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
bool factor_columns_generic(int n, int w, double* c) { return factor_columns(n, w, c); }
#ifdef CCDM_BAND_AVX2
__attribute__((target("avx2"))) bool factor_columns_avx2(int n, int w, double* c) { return factor_columns(n, w, c); }
#endif

struct SolveData {
  int n, ng, nq;  // nq: column groups of the band (blocks q = 2..nq stored)
  V4* y;          // max(nq, 1) zero groups, ng groups, max(nq, 1) zero groups
  const F4* blk;  // (ng + nq) x (nq - 1) blocks of 4 columns (see factor)
  const F4* tri;  // per group 8 columns: L_gg^-1, then L_gg^-T (see factor)
  const F4* nb;   // per group 8 columns: L_gg^-1 L_g,g-1, then L_gg^-T L_g+1,g^T (see factor)
};

// Four floats of the factor as four doubles. GCC 12 lowers __builtin_convertvector from 4
// floats to 4 doubles as two 2-wide conversions and an insert even where AVX is enabled; the
// AVX kernels take the one instruction (the conversion is exact either way).
// (-Wpsabi: these helpers are inlined, no V4 crosses a call; GCC reports at the end of the file)
#pragma GCC diagnostic ignored "-Wpsabi"
template <bool Avx>
inline __attribute__((always_inline)) V4 cvt(const F4& f) {
#ifdef CCDM_BAND_AVX2
  if constexpr (Avx) {
    V4 r;
    asm("vcvtps2pd %1, %0" : "=x"(r) : "m"(f));
    return r;
  }
#endif
  return __builtin_convertvector(f, V4);
}

template <bool Avx>
inline __attribute__((always_inline)) void solve_groups(const SolveData& sd, const double* b, double* x) {
  using I4 = long long __attribute__((vector_size(32)));
  const int n = sd.n, ng = sd.ng, nq = sd.nq;
  V4* __restrict y = sd.y + std::max(nq, 1);
  const std::size_t nb1 = nq > 1 ? std::size_t(nq - 1) : 0;  // stored blocks per row group
  const F4* __restrict blk = sd.blk;
  const F4* __restrict tri = sd.tri;
  const F4* __restrict nb = sd.nb;
  // L y = b, four rows at a time: y_g = L_gg^-1 (b_g - sum_{q >= 2} L_g,g-q y_g-q) - M_g y_g-1
  // with M_g = L_gg^-1 L_g,g-1 (from the factor): the older column groups' part and the
  // group's own triangle (as a product with its inverse: four independent columns) do not wait
  // for the previous group, whose part is one 4 x 4 product (the critical path between groups).
  V4 yp = y[-1];  // the previous group's unknowns (zero before the first), kept in a register
  for (int g = 0; g < ng; ++g) {
    V4 a0{}, a1{}, a2{}, a3{};
    const F4* f = blk + std::size_t(g) * nb1 * 4;
    for (int q = nq; q >= 2; --q) {
      const F4* c = f + std::size_t(q - 2) * 4;
      const V4 yq = y[g - q];
      a0 += cvt<Avx>(c[0]) * yq[0];
      a1 += cvt<Avx>(c[1]) * yq[1];
      a2 += cvt<Avx>(c[2]) * yq[2];
      a3 += cvt<Avx>(c[3]) * yq[3];
    }
    const V4 s = (a0 + a1) + (a2 + a3);
    const int i = 4 * g;
    const V4 bz = i + 3 < n ? V4{b[i], b[i + 1], b[i + 2], b[i + 3]}
                            : V4{i < n ? b[i] : 0.0, i + 1 < n ? b[i + 1] : 0.0, i + 2 < n ? b[i + 2] : 0.0, 0.0};
    const V4 z = bz - s;
    const F4* m = tri + std::size_t(g) * 8;
    const V4 cz = (cvt<Avx>(m[0]) * z[0] + cvt<Avx>(m[1]) * z[1]) + (cvt<Avx>(m[2]) * z[2] + cvt<Avx>(m[3]) * z[3]);
    const F4* mg = nb + std::size_t(g) * 8;
    yp = cz - ((cvt<Avx>(mg[0]) * yp[0] + cvt<Avx>(mg[1]) * yp[1]) + (cvt<Avx>(mg[2]) * yp[2] + cvt<Avx>(mg[3]) * yp[3]));
    y[g] = yp;
  }
  // L^T x = y, from the last group up: x_g = L_gg^-T (y_g - sum_{q >= 2} L_g+q,g^T x_g+q) - N_g x_g+1
  // with N_g = L_gg^-T L_g+1,g^T. Column u of group g meets the rows of group g + q in block q
  // of row group g + q (the same blocks, read by column): one 4-wide partial sum per column,
  // summed across at the end.
  V4 xn = y[ng];  // the next group's unknowns (zero after the last), kept in a register
  for (int g = ng - 1; g >= 0; --g) {
    V4 a0{}, a1{}, a2{}, a3{};
    for (int q = nq; q >= 2; --q) {
      const F4* c = blk + (std::size_t(g + q) * nb1 + std::size_t(q - 2)) * 4;
      const V4 xq = y[g + q];
      a0 += cvt<Avx>(c[0]) * xq;
      a1 += cvt<Avx>(c[1]) * xq;
      a2 += cvt<Avx>(c[2]) * xq;
      a3 += cvt<Avx>(c[3]) * xq;
    }
    // {sum a0, sum a1, sum a2, sum a3}, each as (a[0] + a[1]) + (a[2] + a[3])
    // (p, r: lanes {a[0] + a[1], b[0] + b[1], a[2] + a[3], b[2] + b[3]} of (a0, a1), (a2, a3))
    const V4 p = __builtin_shuffle(a0, a1, I4{0, 4, 2, 6}) + __builtin_shuffle(a0, a1, I4{1, 5, 3, 7});
    const V4 r = __builtin_shuffle(a2, a3, I4{0, 4, 2, 6}) + __builtin_shuffle(a2, a3, I4{1, 5, 3, 7});
    const V4 h = __builtin_shuffle(p, r, I4{0, 1, 4, 5}) + __builtin_shuffle(p, r, I4{2, 3, 6, 7});
    const V4 w = y[g] - h;
    const F4* m = tri + std::size_t(g) * 8 + 4;
    const V4 cw = (cvt<Avx>(m[0]) * w[0] + cvt<Avx>(m[1]) * w[1]) + (cvt<Avx>(m[2]) * w[2] + cvt<Avx>(m[3]) * w[3]);
    const F4* ng4 = nb + std::size_t(g) * 8 + 4;
    xn = cw - ((cvt<Avx>(ng4[0]) * xn[0] + cvt<Avx>(ng4[1]) * xn[1]) +
               (cvt<Avx>(ng4[2]) * xn[2] + cvt<Avx>(ng4[3]) * xn[3]));
    y[g] = xn;
  }
  for (int g = 0; g < ng; ++g)
    for (int t = 0; t < 4 && 4 * g + t < n; ++t) x[4 * g + t] = y[g][t];
}
void solve_generic(const SolveData& sd, const double* b, double* x) { solve_groups<false>(sd, b, x); }
#ifdef CCDM_BAND_AVX2
__attribute__((target("avx2"))) void solve_avx2(const SolveData& sd, const double* b, double* x) {
  solve_groups<true>(sd, b, x);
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
  std::vector<double>& c = work_;
  c.assign((std::size_t(n) + std::size_t(w)) * ld, 0.0);
  for (int i = 0; i < n; ++i)
    for (int p = row_ptr[i]; p < row_ptr[i + 1]; ++p) {
      const int j = col[p];
      if (j > i) continue;
      CCDM_CHECK(i - j <= w, "band Cholesky: an entry lies outside the band");
      c[std::size_t(j) * ld + std::size_t(i - j)] += val[p];
    }
  // Right-looking, column by column: L(j,j) = sqrt(A(j,j)), the column below it scaled, then
  // its outer product taken off the columns to its right (unit-stride updates, no reductions).
  bool ok;
#ifdef CCDM_BAND_AVX2
  ok = band_avx2() ? factor_columns_avx2(n, w, c.data()) : factor_columns_generic(n, w, c.data());
#else
  ok = factor_columns_generic(n, w, c.data());
#endif
  if (!ok) return false;
  // The solves' layout: groups of four rows. Row group g's entries in the column groups
  // g-2 .. g-Q (Q = ceil(w/4)) as 4 x 4 blocks of floats, one 4-vector per column (lane = row;
  // the forward solve reads them by column, the backward one takes the same vectors' dot
  // products), Q zero groups of blocks past the last; the group's own 4 x 4 block and its block
  // in column group g-1 below (as T^-1, T^-T, M_g and N_g-1). Rows past n (the last group's
  // padding) are the identity.
  const int ng = (n + 3) / 4, q_max = (w + 3) / 4;
  const std::size_t nb1 = q_max > 1 ? std::size_t(q_max - 1) : 0;  // blocks q = 2..q_max of a row group
  F4* blk4 = blocks(assign_blocks(blk_, (std::size_t(ng) + std::size_t(q_max)) * nb1).data());
  // The group's own 4 x 4 lower triangle T (in double), inverted, and stored in float as the
  // columns of T^-1 and then those of T^-T: per group 8 vectors of 4 floats.
  std::vector<double> tg(std::size_t(ng) * 16, 0.0);  // T(t, u) at [16 g + 4 t + u]
  for (int j = 0; j < n; ++j) {
    const double* cj = c.data() + std::size_t(j) * ld;
    const int gc = j / 4, u = j % 4;
    tg[std::size_t(gc) * 16 + std::size_t(u) * 5] = cj[0];
    for (int k = 1; k <= w && j + k < n; ++k) {
      const int i = j + k, g = i / 4, t = i % 4, q = g - gc;
      if (q == 0) {
        tg[std::size_t(g) * 16 + std::size_t(t) * 4 + std::size_t(u)] = cj[k];
      } else {
        if (q == 1) continue;  // the previous group's block: in M_g and N_g-1 (below)
        const std::size_t blk = (std::size_t(g) * nb1 + std::size_t(q - 2)) * 4;
        blk4[blk + std::size_t(u)][t] = float(cj[k]);  // L(row 4g+t, col 4(g-q)+u)
      }
    }
  }
  for (int i = n; i < 4 * ng; ++i) tg[std::size_t(i / 4) * 16 + std::size_t(i % 4) * 5] = 1.0;  // padding rows
  F4* tri4 = blocks(assign_blocks(tri_, 2 * std::size_t(ng)).data());
  F4* nb4 = blocks(assign_blocks(nb_, 2 * std::size_t(ng)).data());
  // L(i, j) of the factor (0 outside the band and past the last row)
  const auto lij = [&](int i, int j) {
    return i < n && j >= 0 && i - j <= w && i >= j ? c[std::size_t(j) * ld + std::size_t(i - j)] : 0.0;
  };
  std::vector<double> invs(std::size_t(ng) * 16);  // inv[t][u] of every group at [16 g + 4 t + u]
  for (int g = 0; g < ng; ++g) {
    const double* T = tg.data() + std::size_t(g) * 16;
    double* inv = invs.data() + std::size_t(g) * 16;  // (T^-1)(t, u), by forward substitution of each e_u
    for (int u = 0; u < 4; ++u)
      for (int t = u; t < 4; ++t) {
        double z = t == u ? 1.0 : 0.0;
        for (int k = u; k < t; ++k) z -= T[4 * t + k] * inv[4 * k + u];
        inv[4 * t + u] = z / T[5 * t];
      }
    for (int u = 0; u < 4; ++u)
      for (int t = 0; t < 4; ++t) {
        tri4[std::size_t(g) * 8 + std::size_t(u)][t] = float(inv[4 * t + u]);      // column u of T^-1
        tri4[std::size_t(g) * 8 + 4 + std::size_t(u)][t] = float(inv[4 * u + t]);  // column u of T^-T
      }
  }
  // M_g = T_g^-1 L_g,g-1 and N_g = T_g^-T L_g+1,g^T (in double, stored in float by columns)
  for (int g = 0; g < ng; ++g) {
    const double* inv = invs.data() + std::size_t(g) * 16;
    for (int u = 0; u < 4; ++u)
      for (int t = 0; t < 4; ++t) {
        double mv = 0, nv = 0;
        for (int k = 0; k < 4; ++k) {
          mv += inv[4 * t + k] * lij(4 * g + k, 4 * (g - 1) + u);  // (T^-1)(t, k) L(4g + k, 4(g - 1) + u)
          nv += inv[4 * k + t] * lij(4 * (g + 1) + u, 4 * g + k);  // (T^-T)(t, k) L(4(g + 1) + u, 4g + k)
        }
        nb4[std::size_t(g) * 8 + std::size_t(u)][t] = float(mv);
        nb4[std::size_t(g) * 8 + 4 + std::size_t(u)][t] = float(nv);
      }
  }
  n_ = n;
  w_ = w;
  ng_ = ng;
  q_ = q_max;
  assign_groups(y_, std::size_t(ng) + 2 * std::size_t(std::max(q_max, 1)));
  return true;
}

void BandCholesky::solve(const double* b, double* x) const {
  const SolveData sd{n_, ng_, q_, groups(y_.data()), blocks(blk_.data()), blocks(tri_.data()), blocks(nb_.data())};
#ifdef CCDM_BAND_AVX2
  if (band_avx2()) return solve_avx2(sd, b, x);
#endif
  solve_generic(sd, b, x);
}

}  // namespace ccdm::gas::detail
