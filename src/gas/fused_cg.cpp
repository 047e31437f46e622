// ccdm's conjugate gradient KSP type: see fused_cg.hpp.
//
// The iteration is PETSc's KSPCG with the unpreconditioned norm (Hestenes-Stiefel, left
// preconditioned):
//   r0 = b - A x0 (b when the guess is zero), test ||r0||
//   i = 0:  z = B r, w = A z, beta = z'r, dpi = z'w (one pass), p = z (no copy)
//   i > 0:  z = B r, beta = z'r, p = z + (beta / beta_old) p, w = A p, dpi = p'w
//   a = beta / dpi; x += a p, r = r_prev - a w, ||r|| (one pass); test
// and PETSc's breakdown tests and reasons: beta = 0 (converged), beta of the other sign than the
// last (indefinite PC), dpi = 0 or of the other sign than the last (indefinite matrix), Inf or
// NaN (KSPCheckDot / KSPCheckNorm). Where PETSc's CG makes one reduction per dot or norm, the
// fused passes reduce their sums in one MPI_Allreduce (none on one rank); the single dots and the
// first norm are the pressure solver's lane reductions (global_dot, lanes.hpp). The local sums
// are in vector lanes: the results differ from KSPCG's at round-off, and the iteration counts are
// the same but where a residual lands at the tolerance.
#include "fused_cg.hpp"

#include <petsc/private/kspimpl.h>

#include <cstddef>

#include "ccdm/core/cpu.hpp"
#include "lanes.hpp"

namespace ccdm::gas::detail {

namespace {

using V8 = V8r;
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
// o[0] = z'r, o[1] = z'w
inline __attribute__((always_inline)) void dot2_body(const double* z, const double* r, const double* w, std::size_t n,
                                                     double* o) {
  V8 a0{}, a1{}, b0{}, b1{};
  std::size_t i = 0;
  for (; i + 16 <= n; i += 16) {
    const V8 z0 = ld(z + i), z1 = ld(z + i + 8);
    a0 += z0 * ld(r + i);
    a1 += z1 * ld(r + i + 8);
    b0 += z0 * ld(w + i);
    b1 += z1 * ld(w + i + 8);
  }
  for (; i + 8 <= n; i += 8) {
    const V8 z0 = ld(z + i);
    a0 += z0 * ld(r + i);
    b0 += z0 * ld(w + i);
  }
  double sa = hsum(a0 + a1), sb = hsum(b0 + b1);
  for (; i < n; ++i) {
    sa += z[i] * r[i];
    sb += z[i] * w[i];
  }
  o[0] = sa;
  o[1] = sb;
}

// x += a p, r = r0 - a w (r may be r0); returns sum r_i^2
inline __attribute__((always_inline)) double update_body(double* x, const double* p, const double* r0, double* r,
                                                         const double* w, double a, std::size_t n) {
  V8 s0{}, s1{};
  std::size_t i = 0;
  for (; i + 16 <= n; i += 16) {
    st(x + i, ld(x + i) + a * ld(p + i));
    st(x + i + 8, ld(x + i + 8) + a * ld(p + i + 8));
    const V8 q0 = ld(r0 + i) - a * ld(w + i), q1 = ld(r0 + i + 8) - a * ld(w + i + 8);
    st(r + i, q0);
    st(r + i + 8, q1);
    s0 += q0 * q0;
    s1 += q1 * q1;
  }
  for (; i + 8 <= n; i += 8) {
    st(x + i, ld(x + i) + a * ld(p + i));
    const V8 q0 = ld(r0 + i) - a * ld(w + i);
    st(r + i, q0);
    s0 += q0 * q0;
  }
  double s = hsum(s0 + s1);
  for (; i < n; ++i) {
    x[i] += a * p[i];
    r[i] = r0[i] - a * w[i];
    s += r[i] * r[i];
  }
  return s;
}

// r = b - r (the residual of a nonzero guess from r = A x); returns sum r_i^2
inline __attribute__((always_inline)) double residual_body(const double* b, double* r, std::size_t n) {
  V8 s0{};
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    const V8 q = ld(b + i) - ld(r + i);
    st(r + i, q);
    s0 += q * q;
  }
  double s = hsum(s0);
  for (; i < n; ++i) {
    r[i] = b[i] - r[i];
    s += r[i] * r[i];
  }
  return s;
}

// p = z + c p
inline __attribute__((always_inline)) void aypx_body(double* p, const double* z, double c, std::size_t n) {
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) st(p + i, ld(z + i) + c * ld(p + i));
  for (; i < n; ++i) p[i] = z[i] + c * p[i];
}
#pragma GCC diagnostic pop

#if defined(__x86_64__) && defined(__GNUC__)
#define CCDM_FCG_AVX512 1
__attribute__((target("avx512f"))) void dot2_avx512(const double* z, const double* r, const double* w, std::size_t n,
                                                    double* o) {
  dot2_body(z, r, w, n, o);
}
__attribute__((target("avx512f"))) double update_avx512(double* x, const double* p, const double* r0, double* r,
                                                        const double* w, double a, std::size_t n) {
  return update_body(x, p, r0, r, w, a, n);
}
__attribute__((target("avx512f"))) double residual_avx512(const double* b, double* r, std::size_t n) {
  return residual_body(b, r, n);
}
__attribute__((target("avx512f"))) void aypx_avx512(double* p, const double* z, double c, std::size_t n) {
  aypx_body(p, z, c, n);
}
#endif

void dot2(const double* z, const double* r, const double* w, std::size_t n, double* o) {
#ifdef CCDM_FCG_AVX512
  if (cpu_has_avx512f()) return dot2_avx512(z, r, w, n, o);
#endif
  dot2_body(z, r, w, n, o);
}
double update(double* x, const double* p, const double* r0, double* r, const double* w, double a, std::size_t n) {
#ifdef CCDM_FCG_AVX512
  if (cpu_has_avx512f()) return update_avx512(x, p, r0, r, w, a, n);
#endif
  return update_body(x, p, r0, r, w, a, n);
}
double residual(const double* b, double* r, std::size_t n) {
#ifdef CCDM_FCG_AVX512
  if (cpu_has_avx512f()) return residual_avx512(b, r, n);
#endif
  return residual_body(b, r, n);
}
void aypx(double* p, const double* z, double c, std::size_t n) {
#ifdef CCDM_FCG_AVX512
  if (cpu_has_avx512f()) return aypx_avx512(p, z, c, n);
#endif
  aypx_body(p, z, c, n);
}

// The local sums over the ranks (one reduction for all of them; none on one rank).
PetscErrorCode reduce(KSP ksp, double* s, int k) {
  PetscFunctionBegin;
  const MPI_Comm comm = PetscObjectComm(reinterpret_cast<PetscObject>(ksp));
  PetscMPIInt size = 1;
  PetscCallMPI(MPI_Comm_size(comm, &size));
  if (size > 1) PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, s, k, MPI_DOUBLE, MPI_SUM, comm));
  PetscFunctionReturn(0);
}

// The arrays of a pass's vectors (read, or read and written), restored however the pass ends.
struct ReadArray {
  Vec v;
  const PetscScalar* a = nullptr;
  explicit ReadArray(Vec x) : v(x) {}
  PetscErrorCode get() { return VecGetArrayRead(v, &a); }
  ~ReadArray() {
    if (a) VecRestoreArrayRead(v, &a);
  }
};
struct WriteArray {
  Vec v;
  PetscScalar* a = nullptr;
  explicit WriteArray(Vec x) : v(x) {}
  PetscErrorCode get() { return VecGetArray(v, &a); }
  ~WriteArray() {
    if (a) VecRestoreArray(v, &a);
  }
};

PetscErrorCode KSPSetUp_FusedCG(KSP ksp) {
  PetscFunctionBegin;
  PetscCall(KSPSetWorkVecs(ksp, 4));  // r, z, a second z (p after the first iteration), w
  PetscFunctionReturn(0);
}

// the residual norm of iteration `it`: history, monitors, the convergence test
PetscErrorCode report(KSP ksp, PetscInt it, PetscReal dp) {
  PetscFunctionBegin;
  ksp->rnorm = dp;
  KSPLogResidualHistory(ksp, dp);
  PetscCall(KSPMonitor(ksp, it, dp));
  PetscCall((*ksp->converged)(ksp, it, dp, &ksp->reason, ksp->cnvP));
  PetscFunctionReturn(0);
}

PetscErrorCode KSPSolve_FusedCG(KSP ksp) {
  PetscFunctionBegin;
  PetscBool diagonalscale = PETSC_FALSE;
  PetscCall(PCGetDiagonalScale(ksp->pc, &diagonalscale));
  PetscCheck(!diagonalscale, PetscObjectComm(reinterpret_cast<PetscObject>(ksp)), PETSC_ERR_SUP,
             "Krylov method %s does not support diagonal scaling", reinterpret_cast<PetscObject>(ksp)->type_name);
  PetscCheck(!ksp->transpose_solve, PetscObjectComm(reinterpret_cast<PetscObject>(ksp)), PETSC_ERR_SUP,
             "Krylov method %s does not support transpose solves", reinterpret_cast<PetscObject>(ksp)->type_name);
  const bool norm = ksp->normtype != KSP_NORM_NONE;
  Vec X = ksp->vec_sol, B = ksp->vec_rhs, R = ksp->work[0], Z = ksp->work[1], Z2 = ksp->work[2], W = ksp->work[3];
  Mat Amat = nullptr;
  PetscCall(PCGetOperators(ksp->pc, &Amat, nullptr));
  PetscInt n = 0;
  PetscCall(VecGetLocalSize(B, &n));
  const std::size_t nn = std::size_t(n);

  // r0: b itself from a zero guess (read, never copied), else b - A x in R
  Vec R0 = B;
  double s[2] = {0, 0};
  ksp->its = 0;
  if (!ksp->guess_zero) {
    PetscCall(KSP_MatMult(ksp, Amat, X, R));
    {
      ReadArray b(B);
      WriteArray r(R);
      PetscCall(b.get());
      PetscCall(r.get());
      s[0] = residual(b.a, r.a, nn);
    }
    R0 = R;
    if (norm) PetscCall(reduce(ksp, s, 1));
  } else if (norm) {
    PetscCall(global_dot(B, B, &s[0]));
  }
  PetscReal dp = 0;
  if (norm) {
    dp = PetscSqrtReal(PetscReal(s[0]));
    KSPCheckNorm(ksp, dp);
  }
  PetscCall(report(ksp, 0, dp));
  if (ksp->reason) PetscFunctionReturn(0);

  Vec P = Z;  // the search direction: z itself in the first iteration
  PetscScalar beta = 0, betaold = 1, dpi = 0, dpiold = 0;
  PetscInt i = 0;
  do {
    ksp->its = i + 1;
    Vec Zi = i == 0 ? Z : Z2;  // after the first iteration P holds z0's vector
    PetscCall(KSP_PCApply(ksp, R0, Zi));
    if (i == 0) {
      PetscCall(KSP_MatMult(ksp, Amat, Zi, W));
      {
        ReadArray z(Zi), r(R0), w(W);
        PetscCall(z.get());
        PetscCall(r.get());
        PetscCall(w.get());
        dot2(z.a, r.a, w.a, nn, s);
      }
      PetscCall(reduce(ksp, s, 2));
      beta = s[0];
      dpi = s[1];
      KSPCheckDot(ksp, beta);
    } else {
      PetscCall(global_dot(Zi, R0, &s[0]));
      beta = s[0];
      KSPCheckDot(ksp, beta);
    }
    if (beta == 0.0) {
      ksp->reason = KSP_CONVERGED_ATOL;
      PetscCall(PetscInfo(ksp, "converged due to beta = 0\n"));
      break;
    }
    if (i > 0 && PetscRealPart(beta * betaold) < 0.0) {
      ksp->reason = KSP_DIVERGED_INDEFINITE_PC;
      PetscCall(PetscInfo(ksp, "diverging due to indefinite preconditioner\n"));
      break;
    }
    if (i > 0) {
      {
        WriteArray p(P);
        ReadArray z(Zi);
        PetscCall(p.get());
        PetscCall(z.get());
        aypx(p.a, z.a, double(beta / betaold), nn);  // p = z + b p
      }
      PetscCall(KSP_MatMult(ksp, Amat, P, W));
      PetscCall(global_dot(P, W, &s[0]));
      dpi = s[0];
    }
    betaold = beta;
    KSPCheckDot(ksp, dpi);
    if (dpi == 0.0 || (i > 0 && PetscRealPart(dpi * dpiold) <= 0.0)) {
      ksp->reason = KSP_DIVERGED_INDEFINITE_MAT;
      PetscCall(PetscInfo(ksp, "diverging due to indefinite or negative definite matrix\n"));
      break;
    }
    dpiold = dpi;
    const double a = double(beta / dpi);
    {
      WriteArray x(X), r(R);
      ReadArray p(P), w(W);
      PetscCall(x.get());
      PetscCall(p.get());
      PetscCall(w.get());
      if (R0 == R) {
        PetscCall(r.get());
        s[0] = update(x.a, p.a, r.a, r.a, w.a, a, nn);
      } else {  // r = b - a w into R
        ReadArray r0(R0);
        PetscCall(r0.get());
        PetscCall(r.get());
        s[0] = update(x.a, p.a, r0.a, r.a, w.a, a, nn);
      }
    }
    R0 = R;
    dp = 0;
    if (norm) {
      PetscCall(reduce(ksp, s, 1));
      dp = PetscSqrtReal(PetscReal(s[0]));
      KSPCheckNorm(ksp, dp);
    }
    PetscCall(report(ksp, i + 1, dp));
    if (ksp->reason) break;
    ++i;
  } while (i < ksp->max_it);
  if (i >= ksp->max_it && !ksp->reason) ksp->reason = KSP_DIVERGED_ITS;
  PetscFunctionReturn(0);
}

PetscErrorCode KSPCreate_FusedCG(KSP ksp) {
  PetscFunctionBegin;
  PetscCall(KSPSetSupportedNorm(ksp, KSP_NORM_UNPRECONDITIONED, PC_LEFT, 3));
  PetscCall(KSPSetSupportedNorm(ksp, KSP_NORM_NONE, PC_LEFT, 1));
  ksp->data = nullptr;
  ksp->ops->setup = KSPSetUp_FusedCG;
  ksp->ops->solve = KSPSolve_FusedCG;
  ksp->ops->destroy = KSPDestroyDefault;
  ksp->ops->buildsolution = KSPBuildSolutionDefault;
  ksp->ops->buildresidual = KSPBuildResidualDefault;
  ksp->ops->setfromoptions = nullptr;
  ksp->ops->view = nullptr;
  PetscFunctionReturn(0);
}

}  // namespace

void register_fused_cg() {
  // looked up each time: PetscFinalize empties PETSc's list of types, and a later
  // PetscInitialize in the same process starts a new one
  if (KSPInitializePackage() != 0) return;  // (KSPSetType then reports the unknown type)
  PetscErrorCode (*create)(KSP) = nullptr;
  if (PetscFunctionListFind(KSPList, kFusedCG, &create) == 0 && !create) KSPRegister(kFusedCG, KSPCreate_FusedCG);
}

}  // namespace ccdm::gas::detail
