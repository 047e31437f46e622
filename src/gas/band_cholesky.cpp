// BandCholesky: see band_cholesky.hpp.
#include "band_cholesky.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <type_traits>

#include "ccdm/core/cpu.hpp"
#include "ccdm/core/error.hpp"

// The kernels are compiled twice on x86-64, for the baseline (SSE2) and for AVX2, and the CPU
// picks (as the coupling layer's kernels do): 4-wide multiply-adds with AVX2. No FMA: the two
// versions do the same multiplications and additions in the same order, so they give the same
// answer to the bit.
#if defined(__x86_64__) && defined(__GNUC__)
#define CCDM_BAND_AVX2 1
// GCC 12's intrinsics pass _mm512_undefined_pd() as the unused source of unmasked operations,
// which -Wmaybe-uninitialized reports at every use.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>
#endif

namespace ccdm::gas::detail {
namespace {
// n doubles in v with room to start them at a 64-byte boundary
std::vector<double>& assign_doubles(std::vector<double>& v, std::size_t n) {
  v.assign(n + 8, 0.0);
  return v;
}
// n floats in v with room to start them at a 32-byte boundary
std::vector<float>& assign_floats(std::vector<float>& v, std::size_t n) {
  v.assign(n + 8, 0.0f);
  return v;
}
// The buffer at p from its first Align-byte boundary, as Vec; const in, const out.
template <class Vec, std::uintptr_t Align, class D>
auto aligned_view(D* p) {
  constexpr std::uintptr_t m = Align - 1;
  const auto a = (reinterpret_cast<std::uintptr_t>(p) + m) & ~m;
  if constexpr (std::is_const_v<D>)
    return reinterpret_cast<const Vec*>(a);
  else
    return reinterpret_cast<Vec*>(a);
}

bool avx2_enabled = true, avx512_enabled = true;
bool band_avx2() { return avx2_enabled && cpu_has_avx2(); }
bool band_avx512() { return avx2_enabled && avx512_enabled && cpu_has_avx512f(); }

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

// (-Wpsabi: the vector helpers are inlined, no V8 crosses a call; GCC reports at the end of the file)
#pragma GCC diagnostic ignored "-Wpsabi"
// The solves run on groups of eight rows (one 8-double vector per group: an AVX-512 register;
// two AVX2 or four SSE2 registers elsewhere, the same operations lane by lane).
using V8 = double __attribute__((vector_size(64)));
using F8 = float __attribute__((vector_size(32)));
using I8 = long long __attribute__((vector_size(64)));

struct SolveData {
  int n, ng;      // rows; groups of 8 rows
  int nq;         // column groups of the band behind a row group's own: ceil(w / 8), at least 1
  int cq;         // the oldest block's (q = nq >= 2) stored columns, its last ones: w - 8 (nq - 1)
  int ncol;       // stored columns per group and direction: cq + 8 (nq - 2) (0 if nq < 2)
  V8* y;          // nq zero groups, ng groups, nq zero groups
  const F8* blk;  // per group: ncol forward columns, then ncol backward rows (see factor)
  const F8* tri;  // per group 16 columns: T_g^-1, then T_g^-T
  const F8* nb;   // per group 16 columns: M_g = T_g^-1 L_g,g-1, then N_g = T_g^-T L_g+1,g^T
};

// Eight floats of the factor as eight doubles (exact). GCC 12 lowers __builtin_convertvector
// from 8 floats to 8 doubles as two 4-wide conversions, an extract and an insert even where
// AVX-512 is enabled; the AVX-512 kernel takes the one instruction.
template <bool Avx512>
inline __attribute__((always_inline)) V8 cvt(const F8& f) {
#ifdef CCDM_BAND_AVX2
  if constexpr (Avx512) {
    V8 r;
    asm("vcvtps2pd %1, %0" : "=v"(r) : "m"(f));
    return r;
  }
#endif
  return __builtin_convertvector(f, V8);
}
// lane u of v in every lane
template <int u>
inline __attribute__((always_inline)) V8 lane(V8 v) {
  return __builtin_shuffle(v, I8{u, u, u, u, u, u, u, u});
}
// sum_u m[u] v[u] (m[u]: column u of an 8 x 8 block), as a balanced tree
template <bool A>
inline __attribute__((always_inline)) V8 product8(const F8* m, V8 v) {
  return ((cvt<A>(m[0]) * lane<0>(v) + cvt<A>(m[1]) * lane<1>(v)) +
          (cvt<A>(m[2]) * lane<2>(v) + cvt<A>(m[3]) * lane<3>(v))) +
         ((cvt<A>(m[4]) * lane<4>(v) + cvt<A>(m[5]) * lane<5>(v)) +
          (cvt<A>(m[6]) * lane<6>(v) + cvt<A>(m[7]) * lane<7>(v)));
}
// sum_k f[k] z[k] over the stored columns of a row group's older blocks (q = nq .. 2; z[k] the
// unknown the column multiplies): the oldest block's cq columns, then the full blocks, two
// partial sums
template <bool A>
inline __attribute__((always_inline)) V8 older8(const F8* f, const double* zq, int cq, int nfull, const V8* zfull,
                                                int step) {
  V8 a = {}, a0 = {}, a1 = {};
  for (int k = 0; k < cq; ++k) a += cvt<A>(f[k]) * zq[k];
  f += cq;
  for (int q = 0; q < nfull; ++q, f += 8) {
    const double* z = reinterpret_cast<const double*>(zfull + q * step);
    a0 += cvt<A>(f[0]) * z[0];
    a1 += cvt<A>(f[1]) * z[1];
    a0 += cvt<A>(f[2]) * z[2];
    a1 += cvt<A>(f[3]) * z[3];
    a0 += cvt<A>(f[4]) * z[4];
    a1 += cvt<A>(f[5]) * z[5];
    a0 += cvt<A>(f[6]) * z[6];
    a1 += cvt<A>(f[7]) * z[7];
  }
  return a + (a0 + a1);
}

template <bool A>
inline __attribute__((always_inline)) void solve_groups(const SolveData& sd, const double* b, double* x) {
  const int n = sd.n, ng = sd.ng, nq = sd.nq, cq = sd.cq, C = sd.ncol;
  const int nfull = nq >= 2 ? nq - 2 : 0;
  V8* __restrict y = sd.y + nq;
  // L y = b by row groups: y_g = T_g^-1 (b_g - sum_{q >= 2} L_g,g-q y_g-q) - M_g y_g-1. The older
  // groups' part and the product with T_g^-1 do not wait for the previous group, whose part is
  // one 8 x 8 product (the critical path between groups; y_g-1 carried in a register).
  V8 yp = y[-1];
  for (int g = 0; g < ng; ++g) {
    const F8* f = sd.blk + std::size_t(g) * 2 * std::size_t(C);
    // the oldest block's columns 8 - cq .. 7 multiply y_g-nq's last cq unknowns; the full
    // blocks q = nq - 1 .. 2 follow, oldest first
    const V8 s =
        nq >= 2 ? older8<A>(f, reinterpret_cast<const double*>(y + g - nq) + (8 - cq), cq, nfull, y + g - nq + 1, 1)
                : V8{};
    const int i = 8 * g;
    V8 bz = {};
    if (i + 8 <= n)
      std::memcpy(&bz, b + i, sizeof bz);
    else
      for (int t = 0; t < n - i; ++t) bz[t] = b[i + t];
    const V8 cz = product8<A>(sd.tri + std::size_t(g) * 16, bz - s);
    yp = cz - product8<A>(sd.nb + std::size_t(g) * 16, yp);
    y[g] = yp;
  }
  // L^T x = y from the last group up: x_g = T_g^-T (y_g - sum_{q >= 2} L_g+q,g^T x_g+q) - N_g x_g+1,
  // the blocks L_g+q,g^T stored with group g by rows of L (columns of L^T).
  V8 xn = y[ng];
  for (int g = ng - 1; g >= 0; --g) {
    const F8* f = sd.blk + std::size_t(g) * 2 * std::size_t(C) + std::size_t(C);
    // the oldest block (q = nq): rows 0 .. cq - 1 of L_g+nq,g meet x_g+nq's first cq unknowns;
    // then q = nq - 1 .. 2
    const V8 s =
        nq >= 2 ? older8<A>(f, reinterpret_cast<const double*>(y + g + nq), cq, nfull, y + g + nq - 1, -1) : V8{};
    const V8 cw = product8<A>(sd.tri + std::size_t(g) * 16 + 8, y[g] - s);
    xn = cw - product8<A>(sd.nb + std::size_t(g) * 16 + 8, xn);
    y[g] = xn;
  }
  for (int g = 0; g < ng; ++g) {
    const int i = 8 * g;
    if (i + 8 <= n)
      std::memcpy(x + i, &y[g], sizeof(V8));
    else
      for (int t = 0; t < n - i; ++t) x[i + t] = y[g][t];
  }
}
void solve_generic(const SolveData& sd, const double* b, double* x) { solve_groups<false>(sd, b, x); }
#ifdef CCDM_BAND_AVX2
__attribute__((target("avx2"))) void solve_avx2(const SolveData& sd, const double* b, double* x) {
  solve_groups<false>(sd, b, x);
}
__attribute__((target("avx512f"))) void solve_avx512(const SolveData& sd, const double* b, double* x) {
  solve_groups<true>(sd, b, x);
}
#endif

// A row group's own blocks for the solves (see factor), from T = L_gg, P = L_g,g-1 and Pn =
// L_g+1,g (row-major 8 x 8, in double): the columns of T^-1 and of T^-T into tg[0..16), those
// of M = T^-1 P and N = T^-T Pn^T into mg[0..16). T^-1 by rows (lane u of row t: (T^-1)(t, u)):
// row t = (e_t - sum_{k < t} T(t, k) row k) / T(t, t), the forward substitution of every unit
// vector at once; lane u takes the terms k = u .. t - 1 of its own substitution in their order,
// the terms k < u before them are T(t, k) 0 taken off a value that is still its start (+0, or 1
// for t = u): no change. M's and N's columns are sums over k in ascending order.
inline __attribute__((always_inline)) void group_blocks(const double* T, const double* P, const double* Pn, F8* tg,
                                                        F8* mg) {
  V8 row[8], col[8];
  for (int t = 0; t < 8; ++t) {
    V8 z = {};
    z[t] = 1.0;
    for (int k = 0; k < t; ++k) z -= T[8 * t + k] * row[k];
    row[t] = z / T[9 * t];
  }
  for (int k = 0; k < 8; ++k)
    for (int t = 0; t < 8; ++t) col[k][t] = row[t][k];  // column k of T^-1
  for (int u = 0; u < 8; ++u) {
    tg[u] = __builtin_convertvector(col[u], F8);
    tg[8 + u] = __builtin_convertvector(row[u], F8);  // column u of T^-T
  }
  for (int u = 0; u < 8; ++u) {
    V8 mv = {}, nv = {};
    for (int k = 0; k < 8; ++k) {
      mv += col[k] * P[8 * k + u];   // (T^-1 P)(t, u) += (T^-1)(t, k) P(k, u)
      nv += row[k] * Pn[8 * u + k];  // (T^-T Pn^T)(t, u) += (T^-1)(k, t) Pn(u, k)
    }
    mg[u] = __builtin_convertvector(mv, F8);
    mg[8 + u] = __builtin_convertvector(nv, F8);
  }
}
void group_blocks_generic(const double* T, const double* P, const double* Pn, F8* tg, F8* mg) {
  group_blocks(T, P, Pn, tg, mg);
}
#ifdef CCDM_BAND_AVX2
__attribute__((target("avx2"))) void group_blocks_avx2(const double* T, const double* P, const double* Pn, F8* tg,
                                                       F8* mg) {
  group_blocks(T, P, Pn, tg, mg);
}
__attribute__((target("avx512f"))) void group_blocks_avx512(const double* T, const double* P, const double* Pn, F8* tg,
                                                            F8* mg) {
  group_blocks(T, P, Pn, tg, mg);
}
#endif
}  // namespace

bool BandCholesky::enable_avx2(bool enabled) {
  avx2_enabled = enabled;
  return band_avx2();
}

bool BandCholesky::enable_avx512(bool enabled) {
  avx512_enabled = enabled;
  return band_avx512();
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
  // The solves' layout: groups of eight rows g (rows past n, the last group's padding, are the
  // identity). Per group, in float: the forward columns of its older blocks L_g,g-q (q = nq .. 2;
  // of the oldest only the last cq columns, the others are outside the band), each a vector over
  // the group's rows; then the backward rows of L_g+q,g (the same q; of the oldest only the first
  // cq rows), each a vector over the group's columns; the inverse T^-1 of the group's own 8 x 8
  // triangle and its transpose by columns; M_g = T_g^-1 L_g,g-1 and N_g = T_g^-T L_g+1,g^T by
  // columns (the products in double).
  const int ng = (n + 7) / 8, nq = std::max(1, (w + 7) / 8);
  const int cq = nq >= 2 ? w - 8 * (nq - 1) : 0, ncol = nq >= 2 ? cq + 8 * (nq - 2) : 0;
  // L(i, j) of the factor (0 outside the band and past the last row)
  const auto lij = [&](int i, int j) {
    return i < n && j >= 0 && i - j <= w && i >= j ? c[std::size_t(j) * ld + std::size_t(i - j)] : 0.0;
  };
  F8* blk8 = aligned_view<F8, 32>(assign_floats(blk_, std::size_t(ng) * 2 * std::size_t(ncol) * 8).data());
  F8* tri8 = aligned_view<F8, 32>(assign_floats(tri_, std::size_t(ng) * 16 * 8).data());
  F8* nb8 = aligned_view<F8, 32>(assign_floats(nb_, std::size_t(ng) * 16 * 8).data());
  for (int g = 0; g < ng; ++g) {
    F8* f = blk8 + std::size_t(g) * 2 * std::size_t(ncol);
    F8* r = f + ncol;
    int k = 0;
    for (int q = nq; q >= 2; --q)
      for (int u = q == nq ? 8 - cq : 0; u < 8; ++u, ++k)
        for (int t = 0; t < 8; ++t) f[k][t] = float(lij(8 * g + t, 8 * (g - q) + u));  // column u of L_g,g-q
    k = 0;
    for (int q = nq; q >= 2; --q)
      for (int t = 0; t < (q == nq ? cq : 8); ++t, ++k)
        for (int u = 0; u < 8; ++u) r[k][u] = float(lij(8 * (g + q) + t, 8 * g + u));  // row t of L_g+q,g
  }
  // Per group, in double: T_g^-1 by forward substitution of each unit vector, and the products
  // with P_g = L_g,g-1 and P_g+1 (P(t, u) = L(8g + t, 8(g - 1) + u); zero for the first group and
  // past the last)
  for (int g = 0; g < ng; ++g) {
    double T[64], P[64], Pn[64];
    for (int t = 0; t < 8; ++t)
      for (int u = 0; u < 8; ++u) {
        T[8 * t + u] = 8 * g + t < n ? lij(8 * g + t, 8 * g + u) : (t == u ? 1.0 : 0.0);
        P[8 * t + u] = lij(8 * g + t, 8 * (g - 1) + u);
        Pn[8 * t + u] = lij(8 * (g + 1) + t, 8 * g + u);
      }
    F8* tg = tri8 + std::size_t(g) * 16;
    F8* mg = nb8 + std::size_t(g) * 16;
#ifdef CCDM_BAND_AVX2
    if (band_avx512())
      group_blocks_avx512(T, P, Pn, tg, mg);
    else if (band_avx2())
      group_blocks_avx2(T, P, Pn, tg, mg);
    else
#endif
      group_blocks_generic(T, P, Pn, tg, mg);
  }
  n_ = n;
  w_ = w;
  ng_ = ng;
  q_ = nq;
  cq_ = cq;
  ncol_ = ncol;
  assign_doubles(y_, 8 * (std::size_t(ng) + 2 * std::size_t(nq)));
  return true;
}

void BandCholesky::solve(const double* b, double* x) const {
  const SolveData sd{n_,
                     ng_,
                     q_,
                     cq_,
                     ncol_,
                     aligned_view<V8, 64>(y_.data()),
                     aligned_view<F8, 32>(blk_.data()),
                     aligned_view<F8, 32>(tri_.data()),
                     aligned_view<F8, 32>(nb_.data())};
#ifdef CCDM_BAND_AVX2
  if (band_avx512()) return solve_avx512(sd, b, x);
  if (band_avx2()) return solve_avx2(sd, b, x);
#endif
  solve_generic(sd, b, x);
}

}  // namespace ccdm::gas::detail
