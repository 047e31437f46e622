// Kernels of the pressure solve that must not contract a product and a sum into an FMA (the
// file compiles with -ffp-contract=off). The sparse product y = A x of use_row_mult (pressure_solver.cpp): the rows of
// a SeqAIJ matrix one by one in PETSc's order of summation, and groups of eight consecutive rows of five entries whose
// columns sit at the same offsets from their row (the inner cells of a structured grid's pressure stencil) eight rows
// at a time in vector lanes: each row's sum the same doubles either way (the file compiles with -ffp-contract=off).
#pragma once
#include <cstddef>
#include <vector>

namespace ccdm::gas::detail {

// Rows row .. row + 7, their entries k0 .. k0 + 39 (five per row, in order), the columns of row
// row + l at row + l + off[j].
struct RowGroup8 {
  int row, k0;
  int off[5];
};

// The pattern of the product: CSR rows (ptr, col), the groups of eight (they may overlap: a
// row in two groups gets the same value twice) and the rows no group covers.
struct RowPattern {
  std::vector<int> ptr, col;
  std::vector<RowGroup8> groups;
  std::vector<int> rest;
};

// Fills groups and rest from ptr and col (every run of at least eight consecutive rows of the
// same shape cut into groups of eight, the last one shifted back to end with the run).
void find_row_groups(RowPattern& p);

// y = A x with a the values in the CSR order of p; vector: the groups in AVX-512F lanes where the
// CPU has them (otherwise, or false, every row by the scalar loop).
void row_mult_apply(const RowPattern& p, const double* a, const double* x, double* y, bool vector = true);

// y += alpha x element by element, a product then a sum (the reference BLAS's daxpy, the doubles
// of PETSc's VecAXPY with Debian's BLAS), eight at a time in AVX-512F lanes where the CPU has them.
void axpy_lanes(double alpha, const double* x, double* y, std::size_t n);

}  // namespace ccdm::gas::detail
