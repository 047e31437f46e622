// Batched log / exp through libmvec (see vector_math.hpp).
#include "vector_math.hpp"

#include "ccdm/core/cpu.hpp"

#include <cmath>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define CCDM_HAVE_LIBMVEC 1
extern "C" __m256d _ZGVdN4v_log(__m256d);  // glibc libmvec, AVX2 variants
extern "C" __m256d _ZGVdN4v_exp(__m256d);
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
#endif

}  // namespace

bool batch_math_is_vector() {
#ifdef CCDM_HAVE_LIBMVEC
  return cpu_has_avx2();
#else
  return false;
#endif
}

void batch_log(const double* x, double* y, std::size_t n) {
#ifdef CCDM_HAVE_LIBMVEC
  if (cpu_has_avx2()) return log_avx2(x, y, n);
#endif
  for (std::size_t i = 0; i < n; ++i) y[i] = std::log(x[i]);
}

void batch_exp(const double* x, double* y, std::size_t n) {
#ifdef CCDM_HAVE_LIBMVEC
  if (cpu_has_avx2()) return exp_avx2(x, y, n);
#endif
  for (std::size_t i = 0; i < n; ++i) y[i] = std::exp(x[i]);
}

}  // namespace ccdm::coupling::detail
