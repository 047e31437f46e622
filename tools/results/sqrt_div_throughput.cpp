// Throughput of independent square roots and divisions, scalar against 4- and 8-wide (a
// measurement for docs/performance-dem.md "Session 16", not part of the build):
//   g++ -O2 -mavx2 -mavx512f tools/results/sqrt_div_throughput.cpp -o /tmp/sq && /tmp/sq
#include <immintrin.h>
#include <chrono>
#include <cmath>
#include <cstdio>
// throughput of independent square roots and divisions: scalar, 4-wide (ymm), 8-wide (zmm)
template <class F>
double timeit(F f) {
  auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
int main() {
  const long N = 200000000;
  volatile double sink;
  double t1 = timeit([&] {
    double a0 = 1.1, a1 = 1.2, a2 = 1.3, a3 = 1.4, a4 = 1.5, a5 = 1.6, a6 = 1.7, a7 = 1.8;
    for (long i = 0; i < N / 8; ++i) {
      a0 = std::sqrt(a0 + 1);
      a1 = std::sqrt(a1 + 1);
      a2 = std::sqrt(a2 + 1);
      a3 = std::sqrt(a3 + 1);
      a4 = std::sqrt(a4 + 1);
      a5 = std::sqrt(a5 + 1);
      a6 = std::sqrt(a6 + 1);
      a7 = std::sqrt(a7 + 1);
    }
    sink = a0 + a1 + a2 + a3 + a4 + a5 + a6 + a7;
  });
  double t4 = timeit([&] {
    __m256d a[8];
    for (int k = 0; k < 8; ++k) a[k] = _mm256_set1_pd(1.1 + k);
    const __m256d one = _mm256_set1_pd(1);
    for (long i = 0; i < N / 32; ++i)
      for (int k = 0; k < 8; ++k) a[k] = _mm256_sqrt_pd(_mm256_add_pd(a[k], one));
    __m256d s = a[0];
    for (int k = 1; k < 8; ++k) s = _mm256_add_pd(s, a[k]);
    sink = s[0];
  });
  double t8 = timeit([&] {
    __m512d a[8];
    for (int k = 0; k < 8; ++k) a[k] = _mm512_set1_pd(1.1 + k);
    const __m512d one = _mm512_set1_pd(1);
    for (long i = 0; i < N / 64; ++i)
      for (int k = 0; k < 8; ++k) a[k] = _mm512_sqrt_pd(_mm512_add_pd(a[k], one));
    __m512d s = a[0];
    for (int k = 1; k < 8; ++k) s = _mm512_add_pd(s, a[k]);
    sink = s[0];
  });
  double d1 = timeit([&] {
    double a0 = 1.1, a1 = 1.2, a2 = 1.3, a3 = 1.4, a4 = 1.5, a5 = 1.6, a6 = 1.7, a7 = 1.8;
    for (long i = 0; i < N / 8; ++i) {
      a0 = 1.0 / (a0 + 1);
      a1 = 1.0 / (a1 + 1);
      a2 = 1.0 / (a2 + 1);
      a3 = 1.0 / (a3 + 1);
      a4 = 1.0 / (a4 + 1);
      a5 = 1.0 / (a5 + 1);
      a6 = 1.0 / (a6 + 1);
      a7 = 1.0 / (a7 + 1);
    }
    sink = a0 + a1 + a2 + a3 + a4 + a5 + a6 + a7;
  });
  double d4 = timeit([&] {
    __m256d a[8];
    for (int k = 0; k < 8; ++k) a[k] = _mm256_set1_pd(1.1 + k);
    const __m256d one = _mm256_set1_pd(1);
    for (long i = 0; i < N / 32; ++i)
      for (int k = 0; k < 8; ++k) a[k] = _mm256_div_pd(one, _mm256_add_pd(a[k], one));
    __m256d s = a[0];
    for (int k = 1; k < 8; ++k) s = _mm256_add_pd(s, a[k]);
    sink = s[0];
  });
  std::printf("ns per sqrt: scalar %.3f  ymm(4) %.3f  zmm(8) %.3f;  ns per div: scalar %.3f  ymm(4) %.3f\n",
              t1 / N * 1e9, t4 / N * 1e9, t8 / N * 1e9, d1 / N * 1e9, d4 / N * 1e9);
  std::printf("4-wide sqrt throughput / scalar: %.2fx, 8-wide: %.2fx; 4-wide div / scalar: %.2fx\n", t1 / t4, t1 / t8,
              d1 / d4);
}
