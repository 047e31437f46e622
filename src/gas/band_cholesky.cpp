// BandCholesky: see band_cholesky.hpp.
#include "band_cholesky.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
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

// Right-looking band Cholesky of the columns c (see factor; column stride ld); false if a pivot
// is not positive.
inline __attribute__((always_inline)) bool factor_columns(int n, int w, std::size_t ld, double* c) {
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
bool factor_columns_generic(int n, int w, std::size_t ld, double* c) { return factor_columns(n, w, ld, c); }
#ifdef CCDM_BAND_AVX2
__attribute__((target("avx2"))) bool factor_columns_avx2(int n, int w, std::size_t ld, double* c) {
  return factor_columns(n, w, ld, c);
}
// The same by 8-double chunks of the columns (c 64-byte aligned, ld = 8 M), lane by lane the same
// multiplication and subtraction: every chunk is loaded and stored whole at its own place, masked
// arithmetic keeping the lanes past the update, so each load takes a store's data whole (a load
// across two stores, or a masked store, waits for them to reach the cache: the next step reads
// what this one wrote). The scaled column stays in registers, its entries from offset k = 8 kb + r
// two of its chunks aligned by r; k and the chunks unrolled (M a constant), so the shifts are
// immediates and the masks of the last chunks (by r: (w - r) mod 8 + 1 lanes) fixed per factor.
__attribute__((target("avx512f"), always_inline)) inline __m512d align_chunks(__m512d lo, __m512d hi, int r) {
  switch (r) {  // r is a constant where this is inlined
    case 1:
      return _mm512_castsi512_pd(_mm512_alignr_epi64(_mm512_castpd_si512(hi), _mm512_castpd_si512(lo), 1));
    case 2:
      return _mm512_castsi512_pd(_mm512_alignr_epi64(_mm512_castpd_si512(hi), _mm512_castpd_si512(lo), 2));
    case 3:
      return _mm512_castsi512_pd(_mm512_alignr_epi64(_mm512_castpd_si512(hi), _mm512_castpd_si512(lo), 3));
    case 4:
      return _mm512_castsi512_pd(_mm512_alignr_epi64(_mm512_castpd_si512(hi), _mm512_castpd_si512(lo), 4));
    case 5:
      return _mm512_castsi512_pd(_mm512_alignr_epi64(_mm512_castpd_si512(hi), _mm512_castpd_si512(lo), 5));
    case 6:
      return _mm512_castsi512_pd(_mm512_alignr_epi64(_mm512_castpd_si512(hi), _mm512_castpd_si512(lo), 6));
    case 7:
      return _mm512_castsi512_pd(_mm512_alignr_epi64(_mm512_castpd_si512(hi), _mm512_castpd_si512(lo), 7));
    default:
      return lo;
  }
}
template <int M>
__attribute__((target("avx512f"))) bool factor_columns_avx512(int n, int w, double* c) {
  constexpr std::size_t ld = 8 * M;
  __mmask8 last[8];  // the last chunk's lanes, by r = k mod 8
  for (int r = 0; r < 8; ++r) last[r] = __mmask8((1u << (((w - r) & 7) + 1)) - 1);
  for (int j = 0; j < n; ++j) {
    double* __restrict cj = c + std::size_t(j) * ld;
    const double d = cj[0];
    if (!(d > 0) || !std::isfinite(d)) return false;
    const double l = std::sqrt(d), inv = 1.0 / l;
    const __m512d vinv = _mm512_set1_pd(inv);
    __m512d s[M + 1];
    for (int i = 0; i < M; ++i) {  // the lanes past w are zero and stay so
      s[i] = _mm512_mul_pd(_mm512_load_pd(cj + 8 * i), vinv);
      if (i == 0) s[0] = _mm512_mask_mov_pd(s[0], 1, _mm512_set1_pd(l));
      _mm512_store_pd(cj + 8 * i, s[i]);
    }
    s[M] = _mm512_setzero_pd();
#pragma GCC unroll 8
    for (int kb = 0; kb < M; ++kb)
#pragma GCC unroll 8
      for (int r = 0; r < 8; ++r) {
        const int k = 8 * kb + r;
        if (k == 0) continue;
        if (k > w) break;
        const __m512d lk = _mm512_set1_pd(cj[k]);
        double* ck = cj + std::size_t(k) * ld;
        const int nf = (w - k) >> 3;  // chunks i < nf whole, chunk nf the last
#pragma GCC unroll 8
        for (int i = 0; i < M - kb; ++i) {
          if (i > nf) break;
          const __m512d a = _mm512_load_pd(ck + 8 * i);
          const __m512d p = _mm512_mul_pd(lk, align_chunks(s[kb + i], s[kb + i + 1], r));
          _mm512_store_pd(ck + 8 * i, _mm512_mask_sub_pd(a, i < nf ? __mmask8(0xff) : last[r], a, p));
        }
      }
  }
  return true;
}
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

// The 8 x 8 transpose of r (r[t][u] -> o[u][t]): three rounds of two-vector shuffles.
inline __attribute__((always_inline)) void transpose8(const V8* r, V8* o) {
  V8 a[8], b[8];
  for (int i = 0; i < 8; i += 2) {
    a[i] = __builtin_shuffle(r[i], r[i + 1], I8{0, 8, 2, 10, 4, 12, 6, 14});
    a[i + 1] = __builtin_shuffle(r[i], r[i + 1], I8{1, 9, 3, 11, 5, 13, 7, 15});
  }
  for (int i = 0; i < 8; i += 4)
    for (int h = 0; h < 2; ++h) {
      b[i + h] = __builtin_shuffle(a[i + h], a[i + h + 2], I8{0, 1, 8, 9, 4, 5, 12, 13});
      b[i + h + 2] = __builtin_shuffle(a[i + h], a[i + h + 2], I8{2, 3, 10, 11, 6, 7, 14, 15});
    }
  for (int h = 0; h < 4; ++h) {
    o[h] = __builtin_shuffle(b[h], b[h + 4], I8{0, 1, 2, 3, 8, 9, 10, 11});
    o[h + 4] = __builtin_shuffle(b[h], b[h + 4], I8{4, 5, 6, 7, 12, 13, 14, 15});
  }
}

// Eight entries of a band column (p[t] at lanes lo <= t < hi; zero elsewhere). Reads all eight:
// the work array has room past its last column. The lane masks are loads from a table of ones
// and zeros (a vector comparison would be lowered lane by lane).
alignas(64) constexpr long long kOnes[24] = {0,  0,  0,  0,  0, 0, 0, 0, -1, -1, -1, -1,
                                             -1, -1, -1, -1, 0, 0, 0, 0, 0,  0,  0,  0};
inline __attribute__((always_inline)) V8 run8(const double* p, int lo, int hi) {
  lo = std::clamp(lo, 0, 8);
  hi = std::clamp(hi, 0, 8);
  V8 v;
  I8 from_lo, below_hi;
  std::memcpy(&v, p, sizeof v);
  std::memcpy(&from_lo, kOnes + 8 - lo, sizeof from_lo);     // lane t: -1 if t >= lo
  std::memcpy(&below_hi, kOnes + 16 - hi, sizeof below_hi);  // lane t: -1 if t < hi
  return V8(I8(v) & from_lo & below_hi);
}

// The 8 x 8 block of L at rows i0 + t, columns j0 + u, as its columns (o[u][t] = L(i0 + t, j0 + u),
// zero outside the band, past row n and for j0 < 0): column j0 + u's entries from offset i0 - j0 - u,
// one contiguous run.
inline __attribute__((always_inline)) void block8(const double* c, std::size_t ld, int n, int w, int i0, int j0,
                                                  V8* o) {
  const int off = i0 - j0;
  if (j0 < 0 || i0 >= n) {
    for (int u = 0; u < 8; ++u) o[u] = V8{};
    return;
  }
  for (int u = 0; u < 8; ++u)  // 0 <= off - u + t <= w, i0 + t < n
    o[u] = run8(c + (std::ptrdiff_t(j0 + u) * std::ptrdiff_t(ld) + (off - u)), std::max(0, u - off),
                std::min(w - off + u + 1, n - i0));
}

// A row group's own blocks for the solves (see factor), from the columns of T = L_gg, P = L_g,g-1
// and Pn = L_g+1,g (in double): the columns of T^-1 and of T^-T into tg[0..16), those of M = T^-1 P
// and N = T^-T Pn^T into mg[0..16). T^-1 by rows (lane u of row t: (T^-1)(t, u)): row t = (e_t -
// sum_{k < t} T(t, k) row k) / T(t, t), the forward substitution of every unit vector at once; lane
// u takes the terms k = u .. t - 1 of its own substitution in their order, the terms k < u before
// them are T(t, k) 0 taken off a value that is still its start (+0, or 1 for t = u): no change. M's
// and N's columns are sums over k in ascending order.
inline __attribute__((always_inline)) void group_blocks(const V8* T, const V8* P, const V8* Pn, F8* tg, F8* mg) {
  V8 row[8], col[8];
  for (int t = 0; t < 8; ++t) {
    V8 z = {};
    z[t] = 1.0;
    for (int k = 0; k < t; ++k) z -= T[k][t] * row[k];
    row[t] = z / T[t][t];
  }
  transpose8(row, col);  // column k of T^-1
  for (int u = 0; u < 8; ++u) {
    tg[u] = __builtin_convertvector(col[u], F8);
    tg[8 + u] = __builtin_convertvector(row[u], F8);  // column u of T^-T
  }
  for (int u = 0; u < 8; ++u) {
    V8 mv = {}, nv = {};
    for (int k = 0; k < 8; ++k) {
      mv += col[k] * P[u][k];   // (T^-1 P)(t, u) += (T^-1)(t, k) P(k, u)
      nv += row[k] * Pn[k][u];  // (T^-T Pn^T)(t, u) += (T^-1)(k, t) Pn(u, k)
    }
    mg[u] = __builtin_convertvector(mv, F8);
    mg[8 + u] = __builtin_convertvector(nv, F8);
  }
}

// block8 for a block inside the band's rows and columns (0 <= j0, i0 + 8 <= n): the lanes of the
// run from offset e by their mask in em[e + 7] (lanes t with 0 <= e + t <= w).
inline __attribute__((always_inline)) void block8_inner(const double* c, std::size_t ld, const I8* em, int i0, int j0,
                                                        V8* o) {
  const int off = i0 - j0;
  for (int u = 0; u < 8; ++u) {
    V8 v;
    std::memcpy(&v, c + (std::ptrdiff_t(j0 + u) * std::ptrdiff_t(ld) + (off - u)), sizeof v);
    o[u] = V8(I8(v) & em[off - u + 7]);
  }
}

// Everything the solves store for row group g (see factor), from the factor's columns c; Inner:
// the group's blocks all inside the band's rows and columns (g >= nq, 8 (g + nq + 1) <= n), their
// masks from em (see block8_inner).
template <bool Inner>
inline __attribute__((always_inline)) void emit_group(const double* c, std::size_t ld, int n, int w, int nq, int cq,
                                                      int ncol, const I8* em, int g, F8* blk, F8* tri, F8* nb) {
  const auto block = [&](int i0, int j0, V8* o) {
    if constexpr (Inner)
      block8_inner(c, ld, em, i0, j0, o);
    else
      block8(c, ld, n, w, i0, j0, o);
  };
  F8* f = blk + std::size_t(g) * 2 * std::size_t(ncol);
  F8* r = f + ncol;
  V8 b[8], bt[8];
  for (int q = nq; q >= 2; --q) {
    block(8 * g, 8 * (g - q), b);  // L_g,g-q by columns
    for (int u = q == nq ? 8 - cq : 0; u < 8; ++u) *f++ = __builtin_convertvector(b[u], F8);
  }
  for (int q = nq; q >= 2; --q) {
    block(8 * (g + q), 8 * g, b);  // L_g+q,g by columns, by rows after the transpose
    transpose8(b, bt);
    for (int t = 0; t < (q == nq ? cq : 8); ++t) *r++ = __builtin_convertvector(bt[t], F8);
  }
  V8 T[8], P[8], Pn[8];
  block(8 * g, 8 * g, T);
  if constexpr (!Inner)
    for (int t = n - 8 * g; t < 8; ++t)  // the last group's rows past n: the identity
      for (int u = 0; u < 8; ++u) T[u][t] = t == u ? 1.0 : 0.0;
  block(8 * g, 8 * (g - 1), P);
  block(8 * (g + 1), 8 * g, Pn);
  group_blocks(T, P, Pn, tri + std::size_t(g) * 16, nb + std::size_t(g) * 16);
}
inline __attribute__((always_inline)) void emit_groups(const double* c, std::size_t ld, int n, int w, int nq, int cq,
                                                       int ncol, F8* blk, F8* tri, F8* nb) {
  const int ng = (n + 7) / 8;
  // the inner groups' masks by a run's first offset, -7 .. 8 nq (for w < 64)
  I8 em[72];
  const bool inner = w < 64;
  if (inner)
    for (int e = -7; e <= 8 * nq; ++e)
      for (int t = 0; t < 8; ++t) em[e + 7][t] = e + t >= 0 && e + t <= w ? -1 : 0;
  const int g0 = inner ? std::min(nq, ng) : ng, g1 = inner ? std::max(g0, n / 8 - nq) : ng;
  for (int g = 0; g < g0; ++g) emit_group<false>(c, ld, n, w, nq, cq, ncol, em, g, blk, tri, nb);
  for (int g = g0; g < g1; ++g) emit_group<true>(c, ld, n, w, nq, cq, ncol, em, g, blk, tri, nb);
  for (int g = g1; g < ng; ++g) emit_group<false>(c, ld, n, w, nq, cq, ncol, em, g, blk, tri, nb);
}
void emit_groups_generic(const double* c, std::size_t ld, int n, int w, int nq, int cq, int ncol, F8* blk, F8* tri,
                         F8* nb) {
  emit_groups(c, ld, n, w, nq, cq, ncol, blk, tri, nb);
}
#ifdef CCDM_BAND_AVX2
__attribute__((target("avx2"))) void emit_groups_avx2(const double* c, std::size_t ld, int n, int w, int nq, int cq,
                                                      int ncol, F8* blk, F8* tri, F8* nb) {
  emit_groups(c, ld, n, w, nq, cq, ncol, blk, tri, nb);
}
__attribute__((target("avx512f"))) void emit_groups_avx512(const double* c, std::size_t ld, int n, int w, int nq,
                                                           int cq, int ncol, F8* blk, F8* tri, F8* nb) {
  emit_groups(c, ld, n, w, nq, cq, ncol, blk, tri, nb);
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
  const int ng = (n + 7) / 8, nq = std::max(1, (w + 7) / 8);
  const int cq = nq >= 2 ? w - 8 * (nq - 1) : 0, ncol = nq >= 2 ? cq + 8 * (nq - 2) : 0;
  // Column j of L at c[j*ld]: L(j + k, j) at offset k (the diagonal at k = 0), k <= w, then zeros
  // to a multiple of 8 (the AVX-512 kernel's whole chunks); the columns from 64 bytes. Columns of
  // padding at the end take the updates that fall past the last row and the last groups' reads
  // (eight entries from offset up to 8 nq of columns up to 8 ng).
  const std::size_t ld = (std::size_t(w) + 8) & ~std::size_t(7);
  const std::size_t ncols = std::size_t(std::max(n + w, 8 * ng) + nq + 2);
  double* c = aligned_view<double, 64>(assign_doubles(work_, ncols * ld).data());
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
  if (band_avx512() && w < 48) {
    // the kernel for ld / 8 chunks per column (1 .. 6: w < 48)
    static constexpr bool (*kChunks[])(int, int, double*) = {factor_columns_avx512<1>, factor_columns_avx512<2>,
                                                             factor_columns_avx512<3>, factor_columns_avx512<4>,
                                                             factor_columns_avx512<5>, factor_columns_avx512<6>};
    ok = kChunks[std::min<std::size_t>(ld / 8, 6) - 1](n, w, c);
  } else
    ok = band_avx2() ? factor_columns_avx2(n, w, ld, c) : factor_columns_generic(n, w, ld, c);
#else
  ok = factor_columns_generic(n, w, ld, c);
#endif
  if (!ok) return false;
  // The solves' layout: groups of eight rows g (rows past n, the last group's padding, are the
  // identity). Per group, in float: the forward columns of its older blocks L_g,g-q (q = nq .. 2;
  // of the oldest only the last cq columns, the others are outside the band), each a vector over
  // the group's rows; then the backward rows of L_g+q,g (the same q; of the oldest only the first
  // cq rows), each a vector over the group's columns; the inverse T^-1 of the group's own 8 x 8
  // triangle and its transpose by columns; M_g = T_g^-1 L_g,g-1 and N_g = T_g^-T L_g+1,g^T by
  // columns (the products in double). Every vector is written (zeros included).
  const std::size_t nblk = std::size_t(ng) * 2 * std::size_t(ncol) * 8 + 8, ntri = std::size_t(ng) * 16 * 8 + 8;
  if (blk_.size() != nblk) blk_.assign(nblk, 0.0f);
  if (tri_.size() != ntri) tri_.assign(ntri, 0.0f);
  if (nb_.size() != ntri) nb_.assign(ntri, 0.0f);
  F8* blk8 = aligned_view<F8, 32>(blk_.data());
  F8* tri8 = aligned_view<F8, 32>(tri_.data());
  F8* nb8 = aligned_view<F8, 32>(nb_.data());
#ifdef CCDM_BAND_AVX2
  if (band_avx512())
    emit_groups_avx512(c, ld, n, w, nq, cq, ncol, blk8, tri8, nb8);
  else if (band_avx2())
    emit_groups_avx2(c, ld, n, w, nq, cq, ncol, blk8, tri8, nb8);
  else
#endif
    emit_groups_generic(c, ld, n, w, nq, cq, ncol, blk8, tri8, nb8);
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
