// Eight doubles as one vector (an AVX-512 register where the CPU has it; narrower registers
// elsewhere, the same operations lane by lane) for the gas layer's Krylov reductions and passes
// (pressure_solver.cpp, fused_cg.cpp).
#pragma once
#include <petscvec.h>

#include <cstddef>
#include <cstring>

namespace ccdm::gas::detail {

using V8r = double __attribute__((vector_size(64)));
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
inline __attribute__((always_inline)) V8r ld(const double* p) {
  V8r v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline __attribute__((always_inline)) void st(double* p, V8r v) { std::memcpy(p, &v, sizeof v); }
// the sum of the eight lanes, as a balanced tree
inline __attribute__((always_inline)) double hsum(V8r a) {
  return ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7]));
}
#pragma GCC diagnostic pop

// sum x_i y_i over this rank's n entries with 32 partial sums (the AVX-512F kernel where the
// CPU has it; pressure_solver.cpp)
double local_dot(const double* x, const double* y, std::size_t n);
// x'y over the ranks of x's communicator: local_dot, then one MPI_Allreduce (PETSc's order of
// the reduction over the ranks; pressure_solver.cpp)
PetscErrorCode global_dot(Vec x, Vec y, double* out);

}  // namespace ccdm::gas::detail
