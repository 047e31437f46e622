// Batched log / exp through libmvec (see vector_math.hpp).
#include "vector_math.hpp"

#include "ccdm/core/cpu.hpp"

#include <cmath>
#include <cstdlib>
#include <string>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define CCDM_HAVE_LIBMVEC 1
extern "C" __m256d _ZGVdN4v_log(__m256d);  // glibc libmvec, AVX2 variants
extern "C" __m256d _ZGVdN4v_exp(__m256d);
extern "C" __m512d _ZGVeN8v_log(__m512d);  // AVX-512 variants (glibc 2.22)
extern "C" __m512d _ZGVeN8v_exp(__m512d);
#endif

namespace ccdm::coupling::detail {
namespace {

#ifdef CCDM_HAVE_LIBMVEC
__attribute__((target("avx2"))) void log_avx2(const double* x, double* y, std::size_t n) {
  std::size_t i = 0;
  for (; i + 4 <= n; i += 4) _mm256_storeu_pd(y + i, _ZGVdN4v_log(_mm256_loadu_pd(x + i)));
  for (; i < n; ++i) y[i] = std::log(x[i]);
}
__attribute__((target("avx2"))) void exp_avx2(const double* x, double* y, std::size_t n) {
  std::size_t i = 0;
  for (; i + 4 <= n; i += 4) _mm256_storeu_pd(y + i, _ZGVdN4v_exp(_mm256_loadu_pd(x + i)));
  for (; i < n; ++i) y[i] = std::exp(x[i]);
}
__attribute__((target("avx512f"))) void log_avx512(const double* x, double* y, std::size_t n) {
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) _mm512_storeu_pd(y + i, _ZGVeN8v_log(_mm512_loadu_pd(x + i)));
  if (i < n) log_avx2(x + i, y + i, n - i);
}
__attribute__((target("avx512f"))) void exp_avx512(const double* x, double* y, std::size_t n) {
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) _mm512_storeu_pd(y + i, _ZGVeN8v_exp(_mm512_loadu_pd(x + i)));
  if (i < n) exp_avx2(x + i, y + i, n - i);
}
#endif

int lanes_of_cpu() {
#ifdef CCDM_HAVE_LIBMVEC
  if (const char* v = std::getenv("CCDM_COUPLING_LANES")) {
    const std::string s(v);
    if (s == "0" || s == "scalar") return 1;
    if (s == "avx2") return cpu_has_avx2() ? 4 : 1;
  }
  if (cpu_has_avx512f()) return 8;
  return cpu_has_avx2() ? 4 : 1;
#else
  return 1;
#endif
}

}  // namespace

int batch_lanes() {
  static const int lanes = lanes_of_cpu();
  return lanes;
}

bool batch_math_is_vector() { return batch_lanes() > 1; }

void batch_log(const double* x, double* y, std::size_t n) {
#ifdef CCDM_HAVE_LIBMVEC
  const int lanes = batch_lanes();
  if (lanes == 8) return log_avx512(x, y, n);
  if (lanes == 4) return log_avx2(x, y, n);
#endif
  for (std::size_t i = 0; i < n; ++i) y[i] = std::log(x[i]);
}

void batch_exp(const double* x, double* y, std::size_t n) {
#ifdef CCDM_HAVE_LIBMVEC
  const int lanes = batch_lanes();
  if (lanes == 8) return exp_avx512(x, y, n);
  if (lanes == 4) return exp_avx2(x, y, n);
#endif
  for (std::size_t i = 0; i < n; ++i) y[i] = std::exp(x[i]);
}

}  // namespace ccdm::coupling::detail
