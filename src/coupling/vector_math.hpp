// Batched log and exp for the per-particle drag sweep: glibc's libmvec (the vector math library
// behind `#pragma omp simd` with -ffast-math) called directly, 4 lanes (AVX2) when the CPU has
// them, glibc's scalar functions otherwise. libmvec's log and exp are accurate to 4 ulp
// (relative ~1e-15; glibc manual, "Errors in Math Functions"), so a batched drag coefficient
// agrees with the scalar law to round-off (the unit test checks 1e-14). Internal to the
// coupling layer.
#pragma once
#include <cstddef>

namespace ccdm::coupling::detail {

// y[i] = log(x[i]) and y[i] = exp(x[i]) for i < n (x and y may be the same array).
void batch_log(const double* x, double* y, std::size_t n);
void batch_exp(const double* x, double* y, std::size_t n);
// Whether the batched functions use libmvec (false: scalar glibc calls, bit-identical).
bool batch_math_is_vector();

}  // namespace ccdm::coupling::detail
