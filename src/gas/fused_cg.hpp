// ccdm's conjugate gradient KSP type ("ccdmcg", the gas pressure solver's default): PETSc's
// preconditioned CG (left preconditioning, the unpreconditioned residual norm, PETSc's
// convergence tests, monitors and divergence reasons), with the vector operations fused into
// fewer passes over the vectors and fewer reductions. In the paper's bed the pressure solve is
// one CG iteration per step (a band factor), and PETSc's KSPCG spent about as long in its nine
// vector calls (copies, norms, dots, AXPYs and their bookkeeping) as in its matrix product; the
// fused iteration makes one pass for the two dots and one for the update and the new norm, and
// needs no copy of b or of the first search direction (docs/performance-gas-coupling.md
// "Session 24"). `-ksp_type cg` gives PETSc's own.
#pragma once

namespace ccdm::gas::detail {

inline constexpr const char* kFusedCG = "ccdmcg";

// Registers the type with PETSc (after PetscInitialize; again after a new PetscInitialize).
void register_fused_cg();

}  // namespace ccdm::gas::detail
