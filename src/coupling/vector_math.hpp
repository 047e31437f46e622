// Batched log and exp for the per-particle drag sweep: glibc's libmvec (the vector math library
// behind `#pragma omp simd` with -ffast-math) called directly, 4 lanes (AVX2) when the CPU has
// them (8 lanes with AVX-512F), glibc's scalar functions otherwise. libmvec's log and exp are accurate to 4 ulp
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
// The lanes of the batched functions and of the coupling's vector clones: 8 (AVX-512F, libmvec's
// 8-lane log / exp), 4 (AVX2) or 1 (scalar). The environment variable CCDM_COUPLING_LANES=avx2
// caps it at 4, =0 at 1 (tests, comparisons). libmvec's AVX-512 log differs from its AVX2 log in
// the last bit for ~0.06 % of arguments (exp: none seen), so the drag coefficients of the two
// paths agree to round-off, not bit for bit.
int batch_lanes();

}  // namespace ccdm::coupling::detail
