// use_row_mult's product (row_mult.hpp): the scalar row loop and the eight-row AVX-512F kernel.
#include "row_mult.hpp"

#include "ccdm/core/cpu.hpp"

#if defined(__x86_64__) && defined(__GNUC__)
// GCC 12's intrinsics pass _mm512_undefined_pd() as the unused source of unmasked operations,
// which -Wmaybe-uninitialized reports at every use.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>
#endif

namespace ccdm::gas::detail {

namespace {
// one row: sum from 0 in the order of its entries (PETSc's SeqAIJ loop: sum += a_k x_col(k))
inline void one_row(const int* ptr, const int* col, const double* a, const double* x, double* y, int i) {
  const int k0 = ptr[i], n = ptr[i + 1] - k0;
  const double* ak = a + k0;
  const int* jk = col + k0;
  double sum = 0.0;
  if (n == 5) {  // the quasi-2D pressure stencil, unrolled
    sum += ak[0] * x[jk[0]];
    sum += ak[1] * x[jk[1]];
    sum += ak[2] * x[jk[2]];
    sum += ak[3] * x[jk[3]];
    sum += ak[4] * x[jk[4]];
  } else {
    for (int k = 0; k < n; ++k) sum += ak[k] * x[jk[k]];
  }
  y[i] = sum;
}

#if defined(__x86_64__) && defined(__GNUC__)
// The groups eight rows at a time: lane l of entry j is a[k0 + 5 l + j], taken out of the five
// vectors of the group's 40 values by two-source permutes (positions 0-15, 16-31) and a
// one-source one (32-39); then the scalar loop's products and sums, lane by lane.
__attribute__((target("avx512f"))) void groups_avx512(const RowPattern& p, const double* a, const double* x,
                                                      double* y) {
  __m512i i01[5], i23[5], i4[5];
  __mmask8 m23[5], m4[5];
  for (int j = 0; j < 5; ++j) {
    alignas(64) long long q01[8], q23[8], q4[8];
    unsigned b23 = 0, b4 = 0;
    for (int l = 0; l < 8; ++l) {
      const int pos = 5 * l + j;
      q01[l] = pos < 16 ? pos : 0;
      q23[l] = pos >= 16 && pos < 32 ? pos - 16 : 0;
      q4[l] = pos >= 32 ? pos - 32 : 0;
      if (pos >= 16 && pos < 32) b23 |= 1u << l;
      if (pos >= 32) b4 |= 1u << l;
    }
    i01[j] = _mm512_load_si512(q01);
    i23[j] = _mm512_load_si512(q23);
    i4[j] = _mm512_load_si512(q4);
    m23[j] = __mmask8(b23);
    m4[j] = __mmask8(b4);
  }
  for (const RowGroup8& g : p.groups) {
    const double* ak = a + g.k0;
    const __m512d L0 = _mm512_loadu_pd(ak), L1 = _mm512_loadu_pd(ak + 8), L2 = _mm512_loadu_pd(ak + 16);
    const __m512d L3 = _mm512_loadu_pd(ak + 24), L4 = _mm512_loadu_pd(ak + 32);
    const double* xr = x + g.row;
    __m512d s = _mm512_setzero_pd();
    for (int j = 0; j < 5; ++j) {
      __m512d v = _mm512_permutex2var_pd(L0, i01[j], L1);
      v = _mm512_mask_mov_pd(v, m23[j], _mm512_permutex2var_pd(L2, i23[j], L3));
      v = _mm512_mask_permutexvar_pd(v, m4[j], i4[j], L4);
      s = _mm512_add_pd(s, _mm512_mul_pd(v, _mm512_loadu_pd(xr + g.off[j])));
    }
    _mm512_storeu_pd(y + g.row, s);
  }
}
// (the doubles of the scalar loop below, lane by lane)
__attribute__((target("avx512f"))) void axpy_avx512(double alpha, const double* x, double* y, std::size_t n) {
  const __m512d a = _mm512_set1_pd(alpha);
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8)
    _mm512_storeu_pd(y + i, _mm512_add_pd(_mm512_loadu_pd(y + i), _mm512_mul_pd(a, _mm512_loadu_pd(x + i))));
  for (; i < n; ++i) y[i] = y[i] + alpha * x[i];
}
#endif
}  // namespace

void axpy_lanes(double alpha, const double* x, double* y, std::size_t n) {
#if defined(__x86_64__) && defined(__GNUC__)
  if (cpu_has_avx512f()) {
    axpy_avx512(alpha, x, y, n);
    return;
  }
#endif
  for (std::size_t i = 0; i < n; ++i) y[i] = y[i] + alpha * x[i];
}

void find_row_groups(RowPattern& p) {
  p.groups.clear();
  p.rest.clear();
  const int m = int(p.ptr.size()) - 1;
  // whether row i has five entries at the offsets of row i0's (o)
  const auto shape = [&](int i, int* o) {
    if (p.ptr[i + 1] - p.ptr[i] != 5) return false;
    for (int j = 0; j < 5; ++j) o[j] = p.col[p.ptr[i] + j] - i;
    return true;
  };
  std::vector<char> covered(std::size_t(m > 0 ? m : 0), 0);
  for (int i0 = 0; i0 < m;) {
    int o0[5];
    if (!shape(i0, o0)) {
      ++i0;
      continue;
    }
    int e = i0 + 1;  // the run of rows of i0's shape
    for (int o[5]; e < m && shape(e, o);) {
      bool same = true;
      for (int j = 0; j < 5; ++j) same = same && o[j] == o0[j];
      if (!same) break;
      ++e;
    }
    if (e - i0 >= 8) {
      const auto group_at = [&](int r) {
        RowGroup8 g{r, p.ptr[r], {o0[0], o0[1], o0[2], o0[3], o0[4]}};
        p.groups.push_back(g);
        for (int l = 0; l < 8; ++l) covered[std::size_t(r + l)] = 1;
      };
      for (int r = i0; r + 8 <= e; r += 8) group_at(r);
      if ((e - i0) % 8 != 0) group_at(e - 8);
    }
    i0 = e;
  }
  for (int i = 0; i < m; ++i)
    if (!covered[std::size_t(i)]) p.rest.push_back(i);
}

void row_mult_apply(const RowPattern& p, const double* a, const double* x, double* y, bool vector) {
  const int* ptr = p.ptr.data();
  const int* col = p.col.data();
#if defined(__x86_64__) && defined(__GNUC__)
  if (vector && cpu_has_avx512f() && !p.groups.empty()) {
    groups_avx512(p, a, x, y);
    for (const int i : p.rest) one_row(ptr, col, a, x, y, i);
    return;
  }
#endif
  (void)vector;
  const int m = int(p.ptr.size()) - 1;
  for (int i = 0; i < m; ++i) one_row(ptr, col, a, x, y, i);
}

}  // namespace ccdm::gas::detail
