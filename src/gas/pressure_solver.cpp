// PressureSolver: PETSc MPIAIJ matrix + KSP for the gas pressure equation.
#include "pressure_solver.hpp"

#include <petscksp.h>
// PETSc's implementation headers (shipped in Debian's petsc-dev): PetscObjectStateIncrease (a
// matrix whose values were written into its blocks directly must show a new state to its
// preconditioner), the KSP's work vectors and a vector's operations (use_lane_reductions), a
// matrix's operations (use_row_mult)
#include <petsc/private/kspimpl.h>
#include <petsc/private/matimpl.h>
#include <petsc/private/petscimpl.h>
#include <petsc/private/vecimpl.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "band_cholesky.hpp"
#include "ccdm/core/cpu.hpp"
#include "ccdm/core/error.hpp"
#include "fused_cg.hpp"
#include "lanes.hpp"
#include "row_mult.hpp"

namespace ccdm::gas::detail {

namespace {
void petsc_check(PetscErrorCode ierr, const char* what) {
  if (ierr != 0) {
    const char* text = nullptr;
    PetscErrorMessage(ierr, &text, nullptr);
    throw Error(ExitCode::other, std::string("PETSc call failed in the gas pressure solver: ") + what + ": " +
                                     (text ? text : "unknown error"));
  }
}
#define CCDM_PETSC(call) petsc_check((call), #call)
// cells: direct factor at or below this on one rank (quasi-2D grids: little fill-in), or below
// kSmallDirect3d for fully 3D grids
constexpr std::int64_t kSmallDirect = 20000, kSmallDirect3d = 3000;
// Direct factor as a band (BandCholesky) when the half bandwidth is at most this; wider bands
// use PETSc's sparse Cholesky (nested-dissection ordering), whose factor (a double and an index
// per entry, ~3 log2(w) entries per row on a 2D grid) is then the fewer bytes to read than the
// band's w + 1 floats per row (docs/performance-gas-coupling.md).
constexpr int kBandMax = 40;

// The default preconditioner of the single-rank direct case, a PCSHELL: the band Cholesky
// factor of the matrix, or (a band too wide, or the band factor failing) PETSc's own Cholesky
// in an inner PC, so the shell never does worse than the PC it replaces.
struct BandPC {
  BandCholesky band;
  bool use_band = false;
  PC inner = nullptr;
  std::vector<int> ptr, col;  // the matrix pattern (fixed), as int
  int w = 0;                  // its half bandwidth
  ~BandPC() {
    if (inner) PCDestroy(&inner);
  }
};

// The shells' fallback: PETSc's Cholesky of (A, P) in the inner PC (made on first use), named
// in the shell; its failure is the shell's.
PetscErrorCode inner_cholesky_setup(PC pc, PC& inner, Mat A, Mat P, const char* name) {
  if (!inner) {
    PetscCall(PCCreate(PETSC_COMM_SELF, &inner));
    PetscCall(PCSetType(inner, PCCHOLESKY));
  }
  PetscCall(PCShellSetName(pc, name));
  PetscCall(PCSetOperators(inner, A, P));
  PetscCall(PCSetUp(inner));
  PCFailedReason reason = PC_NOERROR;
  PetscCall(PCGetFailedReason(inner, &reason));
  if (reason != PC_NOERROR) PetscCall(PCSetFailedReason(pc, reason));
  return 0;
}

PetscErrorCode band_pc_setup(PC pc) {
  void* ctx = nullptr;
  PetscCall(PCShellGetContext(pc, &ctx));
  auto& s = *static_cast<BandPC*>(ctx);
  Mat A = nullptr, P = nullptr;
  PetscCall(PCGetOperators(pc, &A, &P));
  try {
    PetscInt nr = 0;
    const PetscInt *ia = nullptr, *ja = nullptr;
    PetscBool done = PETSC_FALSE;
    PetscCall(MatGetRowIJ(P, 0, PETSC_FALSE, PETSC_FALSE, &nr, &ia, &ja, &done));
    bool ok = false;
    if (done) {
      if (s.ptr.size() != std::size_t(nr) + 1) {
        s.ptr.assign(ia, ia + nr + 1);
        s.col.assign(ja, ja + ia[nr]);
        s.w = BandCholesky::bandwidth(int(nr), s.ptr.data(), s.col.data());
      }
      const int w = s.w;
      if (w <= kBandMax) {
        const PetscScalar* a = nullptr;
        PetscCall(MatSeqAIJGetArrayRead(P, &a));
        ok = s.band.factor(int(nr), w, s.ptr.data(), s.col.data(), a);
        PetscCall(MatSeqAIJRestoreArrayRead(P, &a));
      }
    }
    PetscCall(MatRestoreRowIJ(P, 0, PETSC_FALSE, PETSC_FALSE, &nr, &ia, &ja, &done));
    s.use_band = ok;
  } catch (const std::exception& e) {
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_LIB, "band Cholesky set-up: %s", e.what());
  }
  if (s.use_band) {
    PetscCall(PCShellSetName(pc, "ccdm band Cholesky (natural ordering)"));
    return 0;
  }
  return inner_cholesky_setup(pc, s.inner, A, P, "ccdm band Cholesky: band too wide or not positive, PETSc Cholesky");
}

PetscErrorCode band_pc_apply(PC pc, Vec x, Vec y) {
  void* ctx = nullptr;
  PetscCall(PCShellGetContext(pc, &ctx));
  auto& s = *static_cast<BandPC*>(ctx);
  if (!s.use_band) return PCApply(s.inner, x, y);
  const PetscScalar* px = nullptr;
  PetscScalar* py = nullptr;
  PetscCall(VecGetArrayRead(x, &px));
  PetscCall(VecGetArray(y, &py));
  s.band.solve(px, py);
  PetscCall(VecRestoreArray(y, &py));
  PetscCall(VecRestoreArrayRead(x, &px));
  return 0;
}

PetscErrorCode band_pc_destroy(PC pc) {
  void* ctx = nullptr;
  PetscCall(PCShellGetContext(pc, &ctx));
  delete static_cast<BandPC*>(ctx);
  return 0;
}

// The direct preconditioner of a small grid on several ranks, a PCSHELL: every rank holds the
// whole matrix (MatCreateSubMatrices of all rows, refreshed at each preconditioner set-up) and
// its band Cholesky factor in the grid's natural cell order (half bandwidth: the row length,
// as on one rank; the packed rank-major order of the distributed matrix has a band as wide as
// a subdomain), and each application gathers the whole vector (VecScatterCreateToAll), solves
// it there (the same factor on every rank: the preconditioner of the one-rank run) and keeps
// its own rows. A factor failing (not positive) falls back to PETSc's Cholesky of the whole
// matrix on every rank, as the one-rank shell does. On the paper's 20 x 1 x 80 grid this leaves
// CG the one iteration per step of the one-rank run, where GAMG took ~3.3 at several times the
// cost (docs/performance-gas-coupling.md "Session 18").
struct RedundantBandPC {
  BandCholesky band;
  bool use_band = false;
  PC inner = nullptr;     // the fallback, on the whole matrix
  Mat* whole = nullptr;   // the whole matrix on this rank (SeqAIJ, packed numbering)
  IS all_rows = nullptr;  // 0 .. N - 1 (for MatCreateSubMatrices)
  VecScatter to_all = nullptr;
  Vec full = nullptr, full_y = nullptr;  // the whole vector on this rank (packed numbering)
  std::vector<PetscInt> packed_of_nat;   // packed row of natural (global) cell g
  std::vector<int> nat_of_packed;        // and back
  std::vector<int> ptr, col;             // the pattern in natural order
  int w = 0;                             // its half bandwidth
  std::vector<PetscInt> pos;             // entry k of that pattern: its place in whole's values
  std::vector<double> val, y;            // natural-order values, work vector
  PetscInt lo = 0, n = 0;                // this rank's packed rows
  ~RedundantBandPC() {
    if (inner) PCDestroy(&inner);
    if (whole) MatDestroySubMatrices(1, &whole);
    if (all_rows) ISDestroy(&all_rows);
    if (to_all) VecScatterDestroy(&to_all);
    if (full) VecDestroy(&full);
    if (full_y) VecDestroy(&full_y);
  }
};

// The half bandwidth of the grid's natural cell order (i fastest), as the 5- or 7-point
// pressure stencil gives it: the largest stride of an axis with more than one cell (a periodic
// axis couples its first and last cells, (n - 1) strides apart).
std::int64_t natural_bandwidth(const CellGrid& g, const std::array<bool, 3>& periodic) {
  std::int64_t w = 0, stride = 1;
  for (int a = 0; a < 3; ++a) {
    const std::int64_t na = g.n[std::size_t(a)];
    if (na > 1) w = std::max(w, stride * (periodic[std::size_t(a)] && na > 2 ? na - 1 : 1));
    stride *= na;
  }
  return w;
}

PetscErrorCode redundant_pc_setup(PC pc) {
  void* ctx = nullptr;
  PetscCall(PCShellGetContext(pc, &ctx));
  auto& s = *static_cast<RedundantBandPC*>(ctx);
  Mat A = nullptr, P = nullptr;
  PetscCall(PCGetOperators(pc, &A, &P));
  const PetscInt N = PetscInt(s.packed_of_nat.size());
  if (!s.all_rows) PetscCall(ISCreateStride(PETSC_COMM_SELF, N, 0, 1, &s.all_rows));
  const bool first = s.whole == nullptr;
  PetscCall(
      MatCreateSubMatrices(P, 1, &s.all_rows, &s.all_rows, first ? MAT_INITIAL_MATRIX : MAT_REUSE_MATRIX, &s.whole));
  Mat W = s.whole[0];
  try {
    PetscInt nr = 0;
    const PetscInt *ia = nullptr, *ja = nullptr;
    PetscBool done = PETSC_FALSE;
    PetscCall(MatGetRowIJ(W, 0, PETSC_FALSE, PETSC_FALSE, &nr, &ia, &ja, &done));
    bool ok = false;
    if (done && nr == N) {
      if (s.ptr.empty()) {  // the natural-order pattern, once (the pattern never changes)
        s.ptr.assign(std::size_t(N) + 1, 0);
        std::vector<std::pair<int, PetscInt>> row;
        for (PetscInt g = 0; g < N; ++g) {
          const PetscInt p = s.packed_of_nat[std::size_t(g)];
          row.clear();
          for (PetscInt e = ia[p]; e < ia[p + 1]; ++e) row.emplace_back(s.nat_of_packed[std::size_t(ja[e])], e);
          std::sort(row.begin(), row.end());
          for (const auto& [c, e] : row) {
            s.col.push_back(c);
            s.pos.push_back(e);
          }
          s.ptr[std::size_t(g) + 1] = int(s.col.size());
        }
        s.val.resize(s.col.size());
        s.y.resize(std::size_t(N));
        s.w = BandCholesky::bandwidth(int(N), s.ptr.data(), s.col.data());
      }
      const int w = s.w;
      if (w <= kBandMax) {
        const PetscScalar* a = nullptr;
        PetscCall(MatSeqAIJGetArrayRead(W, &a));
        for (std::size_t k = 0; k < s.pos.size(); ++k) s.val[k] = a[s.pos[k]];
        PetscCall(MatSeqAIJRestoreArrayRead(W, &a));
        ok = s.band.factor(int(N), w, s.ptr.data(), s.col.data(), s.val.data());
      }
    }
    PetscCall(MatRestoreRowIJ(W, 0, PETSC_FALSE, PETSC_FALSE, &nr, &ia, &ja, &done));
    s.use_band = ok;
  } catch (const std::exception& e) {
    SETERRQ(PETSC_COMM_SELF, PETSC_ERR_LIB, "redundant band Cholesky set-up: %s", e.what());
  }
  // every rank holds the same matrix, so every rank takes the same branch
  if (s.use_band) {
    PetscCall(PCShellSetName(pc, "ccdm band Cholesky of the whole matrix on every rank (natural ordering)"));
    return 0;
  }
  return inner_cholesky_setup(pc, s.inner, W, W,
                              "ccdm redundant band Cholesky: not positive, PETSc Cholesky on every rank");
}

PetscErrorCode redundant_pc_apply(PC pc, Vec x, Vec y) {
  void* ctx = nullptr;
  PetscCall(PCShellGetContext(pc, &ctx));
  auto& s = *static_cast<RedundantBandPC*>(ctx);
  if (!s.to_all) {
    PetscCall(VecScatterCreateToAll(x, &s.to_all, &s.full));
    PetscCall(VecDuplicate(s.full, &s.full_y));
  }
  PetscCall(VecScatterBegin(s.to_all, x, s.full, INSERT_VALUES, SCATTER_FORWARD));
  PetscCall(VecScatterEnd(s.to_all, x, s.full, INSERT_VALUES, SCATTER_FORWARD));
  PetscScalar* py = nullptr;
  PetscCall(VecGetArray(y, &py));
  if (s.use_band) {
    const PetscScalar* pf = nullptr;
    PetscCall(VecGetArrayRead(s.full, &pf));
    for (std::size_t g = 0; g < s.y.size(); ++g) s.y[g] = pf[s.packed_of_nat[g]];
    PetscCall(VecRestoreArrayRead(s.full, &pf));
    s.band.solve(s.y.data(), s.y.data());
    for (PetscInt i = 0; i < s.n; ++i) py[i] = s.y[std::size_t(s.nat_of_packed[std::size_t(s.lo + i)])];
  } else {
    PetscCall(PCApply(s.inner, s.full, s.full_y));
    const PetscScalar* pf = nullptr;
    PetscCall(VecGetArrayRead(s.full_y, &pf));
    for (PetscInt i = 0; i < s.n; ++i) py[i] = pf[s.lo + i];
    PetscCall(VecRestoreArrayRead(s.full_y, &pf));
  }
  PetscCall(VecRestoreArray(y, &py));
  return 0;
}

PetscErrorCode redundant_pc_destroy(PC pc) {
  void* ctx = nullptr;
  PetscCall(PCShellGetContext(pc, &ctx));
  delete static_cast<RedundantBandPC*>(ctx);
  return 0;
}

// The place of each entry (row-major, global columns) in the blocks of an assembled MPIAIJ
// matrix: >= 0 in the diagonal block's values, -(place + 1) in the off-diagonal block's. Empty
// unless every value of both blocks is exactly one entry.
std::vector<PetscInt> mpi_positions(Mat A, const PressureRows& rows, std::int64_t lo, std::size_t nnz) {
  Mat Ad = nullptr, Ao = nullptr;
  const PetscInt* garray = nullptr;
  if (MatMPIAIJGetSeqAIJ(A, &Ad, &Ao, &garray) != 0) return {};
  PetscInt cstart = 0, cend = 0;
  if (MatGetOwnershipRangeColumn(A, &cstart, &cend) != 0) return {};
  PetscInt nd = 0, no = 0;
  const PetscInt *id = nullptr, *jd = nullptr, *io = nullptr, *jo = nullptr;
  PetscBool dd = PETSC_FALSE, od = PETSC_FALSE;
  std::vector<PetscInt> pos(nnz);
  bool ok = MatGetRowIJ(Ad, 0, PETSC_FALSE, PETSC_FALSE, &nd, &id, &jd, &dd) == 0 && dd;
  ok = MatGetRowIJ(Ao, 0, PETSC_FALSE, PETSC_FALSE, &no, &io, &jo, &od) == 0 && od && ok;
  const std::size_t n = rows.ptr.size() - 1;
  ok = ok && nd == PetscInt(n) && no == PetscInt(n) && PetscInt(lo) == cstart;
  if (ok) {
    std::vector<char> hit_d(static_cast<std::size_t>(id[n]), 0), hit_o(static_cast<std::size_t>(io[n]), 0);
    ok = std::size_t(id[n] + io[n]) == nnz;
    for (std::size_t i = 0; i < n && ok; ++i)
      for (int p = rows.ptr[i]; p < rows.ptr[i + 1] && ok; ++p) {
        const PetscInt j = PetscInt(rows.col[std::size_t(p)]);
        PetscInt q = -1;
        if (j >= cstart && j < cend) {
          for (PetscInt k = id[i]; k < id[i + 1]; ++k)
            if (jd[k] == j - cstart) q = k;
          ok = q >= 0 && hit_d[std::size_t(q)]++ == 0;
          pos[std::size_t(p)] = q;
        } else {
          for (PetscInt k = io[i]; k < io[i + 1]; ++k)
            if (garray[jo[k]] == j) q = k;
          ok = q >= 0 && hit_o[std::size_t(q)]++ == 0;
          pos[std::size_t(p)] = -q - 1;
        }
      }
  }
  if (dd) MatRestoreRowIJ(Ad, 0, PETSC_FALSE, PETSC_FALSE, &nd, &id, &jd, &dd);
  if (od) MatRestoreRowIJ(Ao, 0, PETSC_FALSE, PETSC_FALSE, &no, &io, &jo, &od);
  if (!ok) pos.clear();
  return pos;
}

// Whether the options database holds any option of the preconditioner (-[prefix]pc_...): the
// user has chosen or tuned a PETSc preconditioner, which the band shell must not take over.
bool user_pc_options(const char* prefix) {
  char* all = nullptr;
  if (PetscOptionsGetAll(nullptr, &all) != 0 || !all) return false;
  const std::string opts = std::string(" ") + all, key = std::string(" -") + (prefix ? prefix : "") + "pc_";
  PetscFree(all);
  return opts.find(key) != std::string::npos;
}
}  // namespace

// The vector reductions of the Krylov iteration (dot products, 2-norms) with the local sums in
// vector lanes (use_lane_reductions): Debian's PETSc calls the reference BLAS ddot_, one chain of
// dependent additions (~1 us per call on the paper's 1 600 cells, four calls per CG iteration).
// The same reduction over the ranks as PETSc's VecDot_MPI / VecNorm_MPI (one MPI_Allreduce of
// the local sum); the local sum in another order (32 partial sums): results move at round-off.
namespace {
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
inline __attribute__((always_inline)) double local_dot_body(const double* x, const double* y, std::size_t n) {
  V8r a0{}, a1{}, a2{}, a3{};
  std::size_t i = 0;
  for (; i + 32 <= n; i += 32) {
    a0 += ld(x + i) * ld(y + i);
    a1 += ld(x + i + 8) * ld(y + i + 8);
    a2 += ld(x + i + 16) * ld(y + i + 16);
    a3 += ld(x + i + 24) * ld(y + i + 24);
  }
  for (; i + 8 <= n; i += 8) a0 += ld(x + i) * ld(y + i);
  double s = hsum((a0 + a1) + (a2 + a3));
  for (; i < n; ++i) s += x[i] * y[i];
  return s;
}
#pragma GCC diagnostic pop
#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx512f"))) double local_dot_avx512(const double* x, const double* y, std::size_t n) {
  return local_dot_body(x, y, n);
}
#endif
}  // namespace

double local_dot(const double* x, const double* y, std::size_t n) {
#if defined(__x86_64__) && defined(__GNUC__)
  if (cpu_has_avx512f()) return local_dot_avx512(x, y, n);
#endif
  return local_dot_body(x, y, n);
}

namespace {
// the norms of PETSc's MPI and sequential vectors (the other norm types go there)
PetscErrorCode (*petsc_norm[2])(Vec, NormType, PetscReal*) = {nullptr, nullptr};
int type_index(Vec v) {  // 0: VECMPI, 1: VECSEQ, -1: another type
  PetscBool is = PETSC_FALSE;
  PetscObjectTypeCompare((PetscObject)v, VECMPI, &is);
  if (is) return 0;
  PetscObjectTypeCompare((PetscObject)v, VECSEQ, &is);
  return is ? 1 : -1;
}
}  // namespace

// x'y over the ranks: the local sums in lanes (local_dot), one MPI_Allreduce (lanes.hpp)
PetscErrorCode global_dot(Vec x, Vec y, double* out) {
  PetscFunctionBeginUser;
  PetscInt n = 0;
  const PetscScalar *xa = nullptr, *ya = nullptr;
  PetscCall(VecGetLocalSize(x, &n));
  PetscCall(VecGetArrayRead(x, &xa));
  if (y != x) PetscCall(VecGetArrayRead(y, &ya));
  const double loc = local_dot(xa, y != x ? ya : xa, std::size_t(n));
  PetscCall(VecRestoreArrayRead(x, &xa));
  if (y != x) PetscCall(VecRestoreArrayRead(y, &ya));
  PetscCall(PetscLogFlops(n > 0 ? 2.0 * PetscLogDouble(n) - 1 : 0.0));
  PetscCallMPI(MPI_Allreduce(&loc, out, 1, MPI_DOUBLE, MPI_SUM, PetscObjectComm((PetscObject)x)));
  PetscFunctionReturn(0);
}

namespace {
PetscErrorCode fast_dot(Vec x, Vec y, PetscScalar* z) {
  PetscFunctionBeginUser;
  double d = 0;
  PetscCall(global_dot(x, y, &d));
  *z = d;
  PetscFunctionReturn(0);
}
// VecAXPY of PETSc's sequential and MPI vectors (VecAXPY_Seq: nothing for alpha = 0, else the
// BLAS's daxpy on the local part)
PetscErrorCode fast_axpy(Vec y, PetscScalar alpha, Vec x) {
  PetscFunctionBeginUser;
  if (alpha == PetscScalar(0)) PetscFunctionReturn(0);
  PetscInt n = 0;
  const PetscScalar* xa = nullptr;
  PetscScalar* ya = nullptr;
  PetscCall(VecGetLocalSize(y, &n));
  PetscCall(VecGetArrayRead(x, &xa));
  PetscCall(VecGetArray(y, &ya));
  axpy_lanes(alpha, xa, ya, std::size_t(n));
  PetscCall(VecRestoreArray(y, &ya));
  PetscCall(VecRestoreArrayRead(x, &xa));
  PetscCall(PetscLogFlops(2.0 * PetscLogDouble(n)));
  PetscFunctionReturn(0);
}
PetscErrorCode fast_norm(Vec x, NormType type, PetscReal* z) {
  PetscFunctionBeginUser;
  if (type != NORM_2) {
    PetscCall(petsc_norm[type_index(x)](x, type, z));
    PetscFunctionReturn(0);
  }
  double d = 0;
  PetscCall(global_dot(x, x, &d));
  *z = std::sqrt(d);
  PetscFunctionReturn(0);
}
}  // namespace

void use_lane_reductions(Vec v) {
  if (!v || v->ops->dot == fast_dot) return;
  const int t = type_index(v);
  if (t < 0) return;
  if (!petsc_norm[t]) petsc_norm[t] = v->ops->norm;
  if (v->ops->norm != petsc_norm[t]) return;  // not the norm this replaces
  v->ops->dot = fast_dot;
  v->ops->tdot = fast_dot;
  v->ops->norm = fast_norm;
  v->ops->axpy = fast_axpy;
}

namespace {
// use_row_mult's copy of the matrix's rows (the pattern is fixed for the matrix's life), with
// its groups of eight rows for the vector kernel (row_mult.hpp); op: the caller's operator, whose
// product replaces that of the values (PressureSolver::use_operator)
struct RowMult : RowPattern {
  const PressureSolver::MatrixOperator* op = nullptr;
};
// PETSc's own product of the last matrix given a RowMult: taken by a matrix that carries
// row_mult without the pattern (a duplicate whose operations were copied)
PetscErrorCode (*petsc_seqaij_mult)(Mat, Vec, Vec) = nullptr;
constexpr const char* kRowMultKey = "ccdm_row_mult";
PetscErrorCode row_mult_destroy(void* ctx) {
  delete static_cast<RowMult*>(ctx);
  return 0;
}
PetscErrorCode row_mult(Mat A, Vec x, Vec y) {
  PetscFunctionBeginUser;
  PetscContainer c = nullptr;
  PetscCall(PetscObjectQuery(reinterpret_cast<PetscObject>(A), kRowMultKey, reinterpret_cast<PetscObject*>(&c)));
  if (!c) {
    PetscCall(petsc_seqaij_mult(A, x, y));
    PetscFunctionReturn(0);
  }
  void* ctx = nullptr;
  PetscCall(PetscContainerGetPointer(c, &ctx));
  const RowMult& r = *static_cast<const RowMult*>(ctx);
  const PetscScalar *a = nullptr, *xa = nullptr;
  PetscScalar* ya = nullptr;
  PetscCall(VecGetArrayRead(x, &xa));
  PetscCall(VecGetArrayWrite(y, &ya));
  if (r.op) {  // the caller's operator (the values in the matrix may lag)
    r.op->product(r.op->ctx, xa, ya);
  } else {
    PetscCall(MatSeqAIJGetArrayRead(A, &a));
    row_mult_apply(r, a, xa, ya);
    PetscCall(MatSeqAIJRestoreArrayRead(A, &a));
  }
  PetscCall(VecRestoreArrayWrite(y, &ya));
  PetscCall(VecRestoreArrayRead(x, &xa));
  const PetscInt nz = r.ptr.back(), m = PetscInt(r.ptr.size()) - 1;
  PetscCall(PetscLogFlops(2.0 * PetscLogDouble(nz) - PetscLogDouble(m)));
  PetscFunctionReturn(0);
}
}  // namespace

bool use_row_mult(Mat A) {
  if (!A) return false;
  PetscBool seq = PETSC_FALSE;
  CCDM_PETSC(PetscObjectTypeCompare(reinterpret_cast<PetscObject>(A), MATSEQAIJ, &seq));
  if (!seq) return false;
  if (A->ops->mult == row_mult) {  // (a copy's operations without the pattern: PETSc's product)
    PetscContainer c = nullptr;
    CCDM_PETSC(PetscObjectQuery(reinterpret_cast<PetscObject>(A), kRowMultKey, reinterpret_cast<PetscObject*>(&c)));
    return c != nullptr;
  }
  PetscInt nr = 0;
  const PetscInt *ia = nullptr, *ja = nullptr;
  PetscBool done = PETSC_FALSE;
  CCDM_PETSC(MatGetRowIJ(A, 0, PETSC_FALSE, PETSC_FALSE, &nr, &ia, &ja, &done));
  auto* r = new RowMult;
  if (done) {
    r->ptr.assign(ia, ia + nr + 1);  // (PetscInt to int: one rank's rows and entries)
    r->col.assign(ja, ja + ia[nr]);
    find_row_groups(*r);
  }
  CCDM_PETSC(MatRestoreRowIJ(A, 0, PETSC_FALSE, PETSC_FALSE, &nr, &ia, &ja, &done));
  PetscInt m = 0, nc = 0;
  CCDM_PETSC(MatGetLocalSize(A, &m, &nc));
  if (!done || PetscInt(r->ptr.size()) != m + 1) {
    delete r;
    return false;
  }
  PetscContainer c = nullptr;
  CCDM_PETSC(PetscContainerCreate(PETSC_COMM_SELF, &c));
  CCDM_PETSC(PetscContainerSetPointer(c, r));
  CCDM_PETSC(PetscContainerSetUserDestroy(c, row_mult_destroy));
  CCDM_PETSC(PetscObjectCompose(reinterpret_cast<PetscObject>(A), kRowMultKey, reinterpret_cast<PetscObject>(c)));
  CCDM_PETSC(PetscContainerDestroy(&c));  // the matrix holds the reference
  petsc_seqaij_mult = A->ops->mult;
  A->ops->mult = row_mult;
  return true;
}

struct PressureSolver::Impl {
  const parallel::CellHalo& halo;
  bool singular = false;
  bool symmetric = true;
  bool have_matrix = false;
  bool operators_set = false;  // KSPSetOperators(A, A) done (A is made once: later changes are its values)
  int reuse_set = -1;          // the KSPSetReusePreconditioner flag last set (-1: none)
  // Entries of the sparsity pattern given to MatSetPreallocationCOO on the first set_matrix
  // (CSR order of the rows: global row and column per entry); every later set_matrix only hands
  // PETSc the values (MatSetValuesCOO: one call instead of one MatSetValues per row and the
  // assembly).
  std::size_t coo_nnz = 0;
  // On one rank (MATSEQAIJ): the position of each entry in the AIJ value array, and the number
  // of AIJ values; later matrices are written there directly. Empty: MatSetValuesCOO.
  std::vector<PetscInt> aij_pos;
  PetscInt aij_nz = 0;
  bool aij_one_to_one = false;        // each AIJ value receives exactly one entry
  bool aij_in_order = false;          // entry e is AIJ value e (rows in the AIJ order: sorted columns)
  PetscScalar* aij_values = nullptr;  // aij_in_order: the matrix's value array (values_in_place)
  // use_operator's: the caller's operator (op_active: the matrix's products are its; the values
  // in aij_values are written at each preconditioner set-up only)
  PressureSolver::MatrixOperator op;
  bool op_active = false;
  RowMult* op_rows = nullptr;  // use_row_mult's context, whose product is the operator's
  // On several ranks (MATMPIAIJ): entry e's place in the diagonal block's values (>= 0) or,
  // as -(place + 1), in the off-diagonal block's, used when mpi_direct (on every rank or on
  // none); else MatSetValuesCOO
  std::vector<PetscInt> mpi_pos;
  bool mpi_direct = false;
  bool options_checked = false;
  bool reductions_set = false;  // use_lane_reductions applied to the KSP's vectors
  bool zero_guess = false;      // the KSP starts from x = 0 (else from the given x)
  int pc_lag = 1;               // max matrix updates between preconditioner rebuilds
  int since_rebuild = 0;        // matrix updates since the last rebuild
  int base_iterations = -1;     // KSP iterations of the first solve after a rebuild
  int last_iterations = 0;
  bool factor_pc = false;    // the preconditioner is one of the band factor shells
  int factor_cost = 0;       // their set-up's cost in iterations (0: no cost rule)
  int extra_iterations = 0;  // iterations beyond base_iterations since the last rebuild
  int solves = 0;            // solves since the last rebuild
  static constexpr int kWindow = 32;
  std::array<int, kWindow> recent{};  // the last solves' extra iterations (ring, by solves % kWindow)
  int recent_sum = 0;
  double rtol = 1e-8, atol = 1e-50, dtol = 1e300;
  std::vector<std::string> inserted;  // option names this solver put into the database
  Mat A = nullptr;
  Vec x = nullptr, b = nullptr, r = nullptr;
  KSP ksp = nullptr;
  MatNullSpace nullspace = nullptr;
  explicit Impl(const parallel::CellHalo& h) : halo(h) {}
};

PressureSolver::PressureSolver(const parallel::CellHalo& halo, const LinearSolverConfig& cfg,
                               const std::string& petsc_options)
    : impl_(new Impl(halo)) {
  PetscBool initialized = PETSC_FALSE;
  CCDM_PETSC(PetscInitialized(&initialized));
  CCDM_CHECK(initialized, "the gas solver needs PETSc: call ccdm::gas::petsc_initialize first");
  auto& m = *impl_;
  m.singular = cfg.singular;
  m.symmetric = cfg.symmetric;
  m.options_checked = !cfg.check_options;
  m.pc_lag = std::max(1, cfg.pc_lag);
  if (!petsc_options.empty()) {
    CCDM_PETSC(PetscOptionsInsertString(nullptr, petsc_options.c_str()));
    // remember the names, to take them out of the database again when this solver goes
    std::size_t i = 0;
    while (i < petsc_options.size()) {
      while (i < petsc_options.size() && std::isspace((unsigned char)petsc_options[i])) ++i;
      std::size_t j = i;
      while (j < petsc_options.size() && !std::isspace((unsigned char)petsc_options[j])) ++j;
      if (j > i + 1 && petsc_options[i] == '-' && std::isalpha((unsigned char)petsc_options[i + 1]))
        m.inserted.push_back(petsc_options.substr(i, j - i));
      i = j;
    }
  }
  const PetscInt n = halo.n_owned();
  const PetscInt N = PetscInt(halo.n_global());
  CCDM_PETSC(VecCreateMPI(halo.comm(), n, N, &m.x));
  CCDM_PETSC(VecDuplicate(m.x, &m.b));
  CCDM_PETSC(VecDuplicate(m.x, &m.r));
  CCDM_PETSC(KSPCreate(halo.comm(), &m.ksp));
  if (cfg.prefix) CCDM_PETSC(KSPSetOptionsPrefix(m.ksp, cfg.prefix));
  // SPD: ccdm's fused CG (fused_cg.hpp; `-ksp_type cg` for PETSc's own)
  if (cfg.symmetric) register_fused_cg();
  CCDM_PETSC(KSPSetType(m.ksp, cfg.symmetric ? kFusedCG : KSPBCGS));
  PC pc = nullptr;
  CCDM_PETSC(KSPGetPC(m.ksp, &pc));
  // Default preconditioner: algebraic multigrid (GAMG, scalable: bounded iterations on large
  // grids); on one rank with a small (quasi-2D) grid a sparse Cholesky factor, which, lagged over several
  // matrix updates, leaves CG 2-3 iterations and is several times cheaper per step there.
  // -pc_type (or any other option) overrides.
  if (!cfg.symmetric) {
    CCDM_PETSC(PCSetType(pc, halo.size() == 1 ? PCILU : PCBJACOBI));
  } else if (halo.size() == 1 && !cfg.singular &&
             (halo.n_global() <= kSmallDirect3d ||
              (halo.n_global() <= kSmallDirect &&
               std::min({halo.grid().n[0], halo.grid().n[1], halo.grid().n[2]}) == 1))) {
    if (user_pc_options(cfg.prefix)) {
      CCDM_PETSC(PCSetType(pc, PCCHOLESKY));
    } else {
      CCDM_PETSC(PCSetType(pc, PCSHELL));
      CCDM_PETSC(PCShellSetContext(pc, new BandPC));
      CCDM_PETSC(PCShellSetSetUp(pc, band_pc_setup));
      CCDM_PETSC(PCShellSetApply(pc, band_pc_apply));
      CCDM_PETSC(PCShellSetDestroy(pc, band_pc_destroy));
      CCDM_PETSC(PCShellSetName(pc, "ccdm band Cholesky"));
      m.factor_pc = true;
    }
  } else if (halo.size() > 1 && !cfg.singular && halo.n_global() <= kSmallDirect &&
             natural_bandwidth(halo.grid(), halo.periodic()) <= kBandMax && !user_pc_options(cfg.prefix)) {
    // several ranks, a small grid of a narrow band: the one-rank direct preconditioner,
    // redundantly on every rank
    auto* r = new RedundantBandPC;
    r->packed_of_nat.resize(std::size_t(N));
    r->nat_of_packed.resize(std::size_t(N));
    for (std::int64_t g = 0; g < std::int64_t(N); ++g) {
      const std::int64_t p = halo.packed_of_global(g);
      r->packed_of_nat[std::size_t(g)] = PetscInt(p);
      r->nat_of_packed[std::size_t(p)] = int(g);
    }
    r->lo = PetscInt(halo.packed_offset(halo.rank()));
    r->n = PetscInt(halo.n_owned());
    CCDM_PETSC(PCSetType(pc, PCSHELL));
    CCDM_PETSC(PCShellSetContext(pc, r));
    CCDM_PETSC(PCShellSetSetUp(pc, redundant_pc_setup));
    CCDM_PETSC(PCShellSetApply(pc, redundant_pc_apply));
    CCDM_PETSC(PCShellSetDestroy(pc, redundant_pc_destroy));
    CCDM_PETSC(PCShellSetName(pc, "ccdm band Cholesky of the whole matrix on every rank"));
    m.factor_pc = true;
  } else {
    CCDM_PETSC(PCSetType(pc, PCGAMG));
    // reusing the interpolation makes the preconditioner depend on history; pc_lag = 1 asks for
    // a history-free solver (bitwise-exact restarts)
    CCDM_PETSC(PCGAMGSetReuseInterpolation(pc, cfg.pc_lag > 1 ? PETSC_TRUE : PETSC_FALSE));
  }
  if (m.factor_pc && m.pc_lag > 1) {  // a band factor's lag (see matrix_changed)
    m.pc_lag = std::max(m.pc_lag, cfg.factor_lag);
    m.factor_cost = std::max(0, cfg.factor_cost);
  }
  // No divergence tolerance: a warm start far from a tiny right-hand side is legitimate (steady
  // flow); failures show as NaN or the iteration limit.
  m.rtol = cfg.rtol;
  m.atol = cfg.atol;
  CCDM_PETSC(KSPSetTolerances(m.ksp, cfg.rtol, cfg.atol, m.dtol, PETSC_DEFAULT));
  CCDM_PETSC(KSPSetInitialGuessNonzero(m.ksp, PETSC_TRUE));
  CCDM_PETSC(KSPSetFromOptions(m.ksp));
  {  // the user's -ksp_rtol / -ksp_atol / -ksp_divtol win over the case values
    PetscReal rt = 0, at = 0, dt = 0;
    PetscInt mi = 0;
    CCDM_PETSC(KSPGetTolerances(m.ksp, &rt, &at, &dt, &mi));
    m.rtol = double(rt);
    m.atol = double(at);
    m.dtol = double(dt);
  }
  // CG monitors the true (unpreconditioned) residual, so rtol bounds the mass-balance
  // residual itself; other methods keep their default norm.
  KSPType type = nullptr;
  CCDM_PETSC(KSPGetType(m.ksp, &type));
  PetscBool is_cg = PETSC_FALSE, is_fused = PETSC_FALSE, user_norm = PETSC_FALSE;
  CCDM_PETSC(PetscStrcmp(type, KSPCG, &is_cg));
  CCDM_PETSC(PetscStrcmp(type, kFusedCG, &is_fused));
  CCDM_PETSC(PetscOptionsHasName(nullptr, cfg.prefix, "-ksp_norm_type", &user_norm));
  if ((is_cg || is_fused) && !user_norm) CCDM_PETSC(KSPSetNormType(m.ksp, KSP_NORM_UNPRECONDITIONED));
}

PressureSolver::~PressureSolver() {
  auto& m = *impl_;
  if (m.nullspace) MatNullSpaceDestroy(&m.nullspace);
  if (m.ksp) KSPDestroy(&m.ksp);
  if (m.A) MatDestroy(&m.A);
  if (m.x) VecDestroy(&m.x);
  if (m.b) VecDestroy(&m.b);
  if (m.r) VecDestroy(&m.r);
  for (const auto& o : m.inserted) PetscOptionsClearValue(nullptr, o.c_str());
  delete impl_;
}

void PressureSolver::set_matrix(const PressureRows& rows) {
  auto& m = *impl_;
  const auto& halo = m.halo;
  const PetscInt n = halo.n_owned();
  CCDM_CHECK(rows.ptr.size() == std::size_t(n) + 1, "pressure rows: one row per owned cell");
  CCDM_CHECK(!m.op_active, "PressureSolver::set_matrix with the caller's operator (end_operator first)");
  const std::int64_t lo = halo.packed_offset(halo.rank());
  // The pattern is that of the first call for the solver's whole life (the gas solver builds
  // its rows once per partition, and a repartition makes new solvers): later calls bring only
  // new values.
  if (!m.have_matrix) {
    const PetscInt N = PetscInt(halo.n_global());
    CCDM_PETSC(MatCreate(halo.comm(), &m.A));
    CCDM_PETSC(MatSetSizes(m.A, n, n, N, N));
    CCDM_PETSC(MatSetType(m.A, MATAIJ));
    const std::size_t nnz = std::size_t(rows.ptr[std::size_t(n)]);
    std::vector<PetscInt> ci(nnz), cj(nnz);
    for (PetscInt i = 0; i < n; ++i)
      for (int p = rows.ptr[std::size_t(i)]; p < rows.ptr[std::size_t(i) + 1]; ++p) {
        ci[std::size_t(p)] = PetscInt(lo + i);
        cj[std::size_t(p)] = PetscInt(rows.col[std::size_t(p)]);
      }
    CCDM_PETSC(MatSetPreallocationCOO(m.A, PetscCount(nnz), ci.data(), cj.data()));
    if (m.symmetric) {
      CCDM_PETSC(MatSetOption(m.A, MAT_SYMMETRIC, PETSC_TRUE));
      CCDM_PETSC(MatSetOption(m.A, MAT_SYMMETRY_ETERNAL, PETSC_TRUE));
    }
    if (m.singular) {
      CCDM_PETSC(MatNullSpaceCreate(halo.comm(), PETSC_TRUE, 0, nullptr, &m.nullspace));
      CCDM_PETSC(MatSetNullSpace(m.A, m.nullspace));
    }
    m.coo_nnz = nnz;
  }
  CCDM_CHECK(rows.col.size() == m.coo_nnz && rows.val.size() == m.coo_nnz,
             "pressure rows: the sparsity pattern changed after the first matrix");
  if (!m.aij_pos.empty()) {
    // One rank: the values straight into the AIJ array, at the positions found on the first
    // call (an entry repeated in a row adds up, as in MatSetValuesCOO).
    // (MatSeqAIJRestoreArray raises the matrix's object state, by which the preconditioner
    // set-up sees a new matrix.)
    PetscScalar* a = nullptr;
    CCDM_PETSC(MatSeqAIJGetArray(m.A, &a));
    if (m.aij_in_order) {  // the entries are the AIJ values in their order: one copy
      std::copy(rows.val.begin(), rows.val.end(), a);
    } else if (m.aij_one_to_one) {  // every AIJ value is one entry: a plain scatter
      for (std::size_t e = 0; e < m.coo_nnz; ++e) a[m.aij_pos[e]] = rows.val[e];
    } else {
      std::fill(a, a + m.aij_nz, PetscScalar(0));
      for (std::size_t e = 0; e < m.coo_nnz; ++e) a[m.aij_pos[e]] += rows.val[e];
    }
    CCDM_PETSC(MatSeqAIJRestoreArray(m.A, &a));
  } else if (m.mpi_direct) {
    // Several ranks: the values straight into the diagonal and off-diagonal blocks of the
    // MPIAIJ matrix (each value one entry; positions found on the first call), then a new
    // state for the whole matrix (the blocks' Restore raises only theirs).
    Mat Ad = nullptr, Ao = nullptr;
    const PetscInt* garray = nullptr;
    CCDM_PETSC(MatMPIAIJGetSeqAIJ(m.A, &Ad, &Ao, &garray));
    PetscScalar *ad = nullptr, *ao = nullptr;
    CCDM_PETSC(MatSeqAIJGetArray(Ad, &ad));
    CCDM_PETSC(MatSeqAIJGetArray(Ao, &ao));
    for (std::size_t e = 0; e < m.coo_nnz; ++e) {
      const PetscInt q = m.mpi_pos[e];
      if (q >= 0)
        ad[q] = rows.val[e];
      else
        ao[-q - 1] = rows.val[e];
    }
    CCDM_PETSC(MatSeqAIJRestoreArray(Ao, &ao));
    CCDM_PETSC(MatSeqAIJRestoreArray(Ad, &ad));
    CCDM_PETSC(PetscObjectStateIncrease(reinterpret_cast<PetscObject>(m.A)));
  } else {
    CCDM_PETSC(MatSetValuesCOO(m.A, rows.val.data(), INSERT_VALUES));
    PetscBool mpi = PETSC_FALSE;
    CCDM_PETSC(PetscObjectTypeCompare(reinterpret_cast<PetscObject>(m.A), MATMPIAIJ, &mpi));
    if (mpi && !m.have_matrix) {
      // the direct writes on every rank or on none (MatSetValuesCOO is collective)
      auto pos = mpi_positions(m.A, rows, lo, m.coo_nnz);
      int ok = pos.size() == m.coo_nnz ? 1 : 0, all = 0;
      MPI_Allreduce(&ok, &all, 1, MPI_INT, MPI_MIN, halo.comm());
      if (all) {
        m.mpi_pos = std::move(pos);
        m.mpi_direct = true;
      }
    }
    PetscBool seq = PETSC_FALSE;
    CCDM_PETSC(PetscObjectTypeCompare(reinterpret_cast<PetscObject>(m.A), MATSEQAIJ, &seq));
    if (seq && !m.have_matrix) {  // find each entry's place in the assembled AIJ rows
      PetscInt nr = 0;
      const PetscInt *ia = nullptr, *ja = nullptr;
      PetscBool done = PETSC_FALSE;
      CCDM_PETSC(MatGetRowIJ(m.A, 0, PETSC_FALSE, PETSC_FALSE, &nr, &ia, &ja, &done));
      if (done && nr == n) {
        std::vector<PetscInt> pos(m.coo_nnz);
        bool ok = true;
        for (PetscInt i = 0; i < n && ok; ++i)
          for (int p = rows.ptr[std::size_t(i)]; p < rows.ptr[std::size_t(i) + 1]; ++p) {
            const PetscInt* f = std::lower_bound(ja + ia[i], ja + ia[i + 1], PetscInt(rows.col[std::size_t(p)]));
            if (f == ja + ia[i + 1] || *f != PetscInt(rows.col[std::size_t(p)])) {
              ok = false;
              break;
            }
            pos[std::size_t(p)] = PetscInt(f - ja);
          }
        if (ok) {
          // one-to-one: as many entries as AIJ values, each value hit once
          std::vector<char> hit(static_cast<std::size_t>(ia[n]), 0);
          bool bijective = PetscInt(m.coo_nnz) == ia[n];
          for (std::size_t e = 0; e < m.coo_nnz && bijective; ++e) bijective = hit[std::size_t(pos[e])]++ == 0;
          m.aij_one_to_one = bijective;
          bool in_order = bijective;
          for (std::size_t e = 0; e < m.coo_nnz && in_order; ++e) in_order = pos[e] == PetscInt(e);
          m.aij_in_order = in_order;
          m.aij_pos = std::move(pos);
          m.aij_nz = ia[n];
        }
      }
      CCDM_PETSC(MatRestoreRowIJ(m.A, 0, PETSC_FALSE, PETSC_FALSE, &nr, &ia, &ja, &done));
    }
  }
  if (!m.have_matrix && !m.aij_pos.empty()) use_row_mult(m.A);  // one rank: the matrix is SeqAIJ
  if (!m.have_matrix && m.aij_in_order) {
    // (SeqAIJ keeps its value array for the matrix's life: the pattern never changes)
    // (the Restore nulls the pointer it is given: a copy)
    PetscScalar* a = nullptr;
    CCDM_PETSC(MatSeqAIJGetArray(m.A, &a));
    m.aij_values = a;
    CCDM_PETSC(MatSeqAIJRestoreArray(m.A, &a));
  }
  m.have_matrix = true;
  matrix_changed();
}

double* PressureSolver::values_in_place() { return impl_->aij_values; }

void PressureSolver::values_written() {
  auto& m = *impl_;
  CCDM_CHECK(m.aij_values, "PressureSolver::values_written without values_in_place");
  CCDM_CHECK(!m.op_active, "PressureSolver::values_written with the caller's operator");
  // a new object state for the matrix (by which the preconditioner's set-up sees new values)
  PetscScalar* a = nullptr;
  CCDM_PETSC(MatSeqAIJGetArray(m.A, &a));
  CCDM_PETSC(MatSeqAIJRestoreArray(m.A, &a));
  matrix_changed();
}

// The caller's operator (see the header): the product through use_row_mult's context; refused
// where anything but the preconditioner's set-up reads the values (a PC other than the band
// factor shell, a method other than CG, diagonal scaling, the KSP's matrix viewers).
bool PressureSolver::use_operator(const MatrixOperator& op) {
  auto& m = *impl_;
  if (!m.aij_values || !m.factor_pc || m.halo.size() != 1 || !op.product || !op.fill || !m.A) return false;
  PC pc = nullptr;
  CCDM_PETSC(KSPGetPC(m.ksp, &pc));
  PetscBool shell = PETSC_FALSE, is_cg = PETSC_FALSE, is_fused = PETSC_FALSE, scaled = PETSC_FALSE;
  CCDM_PETSC(PetscObjectTypeCompare(reinterpret_cast<PetscObject>(pc), PCSHELL, &shell));
  KSPType type = nullptr;
  CCDM_PETSC(KSPGetType(m.ksp, &type));
  CCDM_PETSC(PetscStrcmp(type, KSPCG, &is_cg));
  CCDM_PETSC(PetscStrcmp(type, kFusedCG, &is_fused));
  CCDM_PETSC(KSPGetDiagonalScale(m.ksp, &scaled));
  if (!shell || !(is_cg || is_fused) || scaled) return false;
  const char* prefix = nullptr;
  CCDM_PETSC(KSPGetOptionsPrefix(m.ksp, &prefix));
  for (const char* name : {"-ksp_view_mat", "-ksp_view_pmat"}) {
    PetscBool has = PETSC_FALSE;
    CCDM_PETSC(PetscOptionsHasName(nullptr, prefix, name, &has));
    if (has) return false;
  }
  PetscContainer c = nullptr;
  CCDM_PETSC(PetscObjectQuery(reinterpret_cast<PetscObject>(m.A), kRowMultKey, reinterpret_cast<PetscObject*>(&c)));
  if (!c) return false;
  void* ctx = nullptr;
  CCDM_PETSC(PetscContainerGetPointer(c, &ctx));
  m.op = op;
  m.op_rows = static_cast<RowMult*>(ctx);
  m.op_rows->op = &m.op;
  m.op_active = true;
  return true;
}

namespace {
// The caller's operator's current values into the matrix, with a new object state for it (by
// which PCSetUp sees them).
void write_operator_values(const PressureSolver::MatrixOperator& op, Mat A, PetscScalar* values) {
  op.fill(op.ctx, values);
  PetscScalar* a = nullptr;
  CCDM_PETSC(MatSeqAIJGetArray(A, &a));
  CCDM_PETSC(MatSeqAIJRestoreArray(A, &a));
}
}  // namespace

void PressureSolver::operator_changed() {
  auto& m = *impl_;
  CCDM_CHECK(m.op_active, "PressureSolver::operator_changed without use_operator");
  // the preconditioner is set up again in the next solve: it reads the values
  if (matrix_changed()) write_operator_values(m.op, m.A, m.aij_values);
}

void PressureSolver::end_operator() {
  auto& m = *impl_;
  if (!m.op_active) return;
  write_operator_values(m.op, m.A, m.aij_values);
  m.op_rows->op = nullptr;
  m.op_rows = nullptr;
  m.op_active = false;
}

bool PressureSolver::matrix_changed() {
  auto& m = *impl_;
  // Preconditioner lagging: the new matrix is always the operator (so the solve is exact to
  // the tolerance), but the (costly) preconditioner set-up is redone only every pc_lag matrix
  // updates, or as soon as the iteration count grows past 1.5x (+2) that of a fresh set-up, or
  // (a band factor, factor_cost > 0) when the stale factor's extra iterations now cost more per
  // solve than the factor has cost on average since its set-up: the extra iterations of the
  // last (up to kWindow) solves per solve above (factor_cost + all extra iterations since the
  // set-up) per solve since it, everything counted in iterations. The factor is then renewed
  // near the age of least cost per step whether the bed changes fast (a few hundred steps) or
  // slowly (up to pc_lag), and an isolated extra iteration does not renew it. The counts are
  // the same on every rank (the decision is collective).
  bool cost_rule = false;
  if (m.factor_cost > 0 && m.solves > 0) {
    const int w = std::min(m.solves, Impl::kWindow);
    cost_rule = std::int64_t(m.recent_sum) * m.solves > std::int64_t(w) * (m.factor_cost + m.extra_iterations);
  }
  bool rebuild = m.base_iterations < 0 || ++m.since_rebuild >= m.pc_lag ||
                 m.last_iterations > (3 * m.base_iterations) / 2 + 2 || cost_rule;
  if (rebuild) {
    m.since_rebuild = 0;
    m.base_iterations = -1;
    m.extra_iterations = 0;
    m.solves = 0;
    m.recent.fill(0);
    m.recent_sum = 0;
  }
  // The operator once: new values raise the matrix's state, from which PCSetUp (in KSPSolve)
  // knows to set up again unless told to reuse; the flag only when it changes.
  const int reuse = rebuild ? 0 : 1;
  if (reuse != m.reuse_set) {
    CCDM_PETSC(KSPSetReusePreconditioner(m.ksp, reuse ? PETSC_TRUE : PETSC_FALSE));
    m.reuse_set = reuse;
  }
  if (!m.operators_set) {
    CCDM_PETSC(KSPSetOperators(m.ksp, m.A, m.A));
    m.operators_set = true;
  }
  return rebuild;
}

PressureSolveResult PressureSolver::solve(const double* b, double* x, double atol, double rhs_norm, bool zero_guess) {
  auto& m = *impl_;
  CCDM_CHECK(!zero_guess || rhs_norm >= 0, "pressure solve from zero: the unshifted right-hand side's norm is needed");
  if (zero_guess) {
    // the relative test against the unshifted ||b0||, as an absolute one
    const double at = std::max({atol, m.atol, m.rtol * rhs_norm});
    CCDM_PETSC(KSPSetTolerances(m.ksp, 0.0, PetscReal(at), m.dtol, PETSC_DEFAULT));
  } else if (atol >= 0) {
    CCDM_PETSC(KSPSetTolerances(m.ksp, m.rtol, PetscReal(std::max(atol, m.atol)), m.dtol, PETSC_DEFAULT));
  } else if (m.zero_guess) {  // back from a solve from zero: the configured tolerances
    CCDM_PETSC(KSPSetTolerances(m.ksp, m.rtol, m.atol, m.dtol, PETSC_DEFAULT));
  }
  if (zero_guess != m.zero_guess) {
    CCDM_PETSC(KSPSetInitialGuessNonzero(m.ksp, zero_guess ? PETSC_FALSE : PETSC_TRUE));
    m.zero_guess = zero_guess;
  }
  CCDM_CHECK(m.have_matrix, "pressure solve before the matrix was set");
  const PetscInt n = m.halo.n_owned();
  PetscScalar* pb = nullptr;
  // The caller's arrays as the KSP's b and x for this solve (VecPlaceArray: no copies in or
  // out); b is copied where the solve would change it (it is the caller's const): the null
  // space is removed from it, or the KSP scales it (-ksp_diagonal_scale).
  struct Unplace {  // the vectors' own arrays back, however the solve ends
    Vec b, x;
    bool b_placed = false, x_placed = false;
    ~Unplace() {
      if (b_placed) VecResetArray(b);
      if (x_placed) VecResetArray(x);
    }
  } unplace{m.b, m.x};
  PetscBool scaled = PETSC_FALSE;
  CCDM_PETSC(KSPGetDiagonalScale(m.ksp, &scaled));
  if (!m.nullspace && !scaled) {
    CCDM_PETSC(VecPlaceArray(m.b, b));
    unplace.b_placed = true;
  } else {
    CCDM_PETSC(VecGetArray(m.b, &pb));
    std::copy(b, b + n, pb);
    CCDM_PETSC(VecRestoreArray(m.b, &pb));
    if (m.nullspace) CCDM_PETSC(MatNullSpaceRemove(m.nullspace, m.b));
  }
  CCDM_PETSC(VecPlaceArray(m.x, x));
  unplace.x_placed = true;

  if (!m.reductions_set) {  // the KSP's work vectors exist after its first set-up
    CCDM_PETSC(KSPSetUp(m.ksp));
    use_lane_reductions(m.b);
    use_lane_reductions(m.x);
    for (PetscInt i = 0; i < m.ksp->nwork; ++i) use_lane_reductions(m.ksp->work[i]);
    m.reductions_set = true;
  }
  CCDM_PETSC(KSPSolve(m.ksp, m.b, m.x));

  if (!m.options_checked) {
    m.options_checked = true;
    PetscInt nleft = 0;
    char** names = nullptr;
    char** values = nullptr;
    CCDM_PETSC(PetscOptionsLeftGet(nullptr, &nleft, &names, &values));
    if (nleft > 0) {
      std::string list;
      for (PetscInt i = 0; i < nleft; ++i) {
        list += std::string(i ? ", -" : "-") + names[i];
        const std::string opt = std::string("-") + names[i];
        PetscOptionsClearValue(nullptr, opt.c_str());
      }
      PetscOptionsLeftRestore(nullptr, &nleft, &names, &values);
      throw InputError("unused PETSc option(s) (misspelled, or not meant for the gas pressure solver): " + list +
                       " (gas.solver.petsc_options or the command line)");
    }
    PetscOptionsLeftRestore(nullptr, &nleft, &names, &values);
  }

  PressureSolveResult res;
  PetscInt its = 0;
  KSPConvergedReason reason{};
  CCDM_PETSC(KSPGetIterationNumber(m.ksp, &its));
  CCDM_PETSC(KSPGetConvergedReason(m.ksp, &reason));
  res.iterations = int(its);
  m.last_iterations = res.iterations;
  if (m.base_iterations < 0) m.base_iterations = res.iterations;
  {
    const int extra = std::max(0, res.iterations - m.base_iterations);
    int& slot = m.recent[std::size_t(m.solves % Impl::kWindow)];
    m.recent_sum += extra - slot;
    slot = extra;
    m.extra_iterations += extra;
    ++m.solves;
  }
  res.reason = int(reason);
  PetscReal rn = 0, bn = PetscReal(rhs_norm);
  CCDM_PETSC(KSPGetResidualNorm(m.ksp, &rn));
  if (rhs_norm < 0) CCDM_PETSC(VecNorm(m.b, NORM_2, &bn));
  res.residual_norm = double(rn);
  res.rhs_norm = double(bn);
  {
    PetscReal rt = 0, at = 0, dt = 0;
    PetscInt mi = 0;
    CCDM_PETSC(KSPGetTolerances(m.ksp, &rt, &at, &dt, &mi));
    res.tolerance = std::max(double(rt) * double(bn), double(at));
  }
  if (reason < 0 || !std::isfinite(rn)) {
    // true residual r = b - A x, and its largest entry
    CCDM_PETSC(MatMult(m.A, m.x, m.r));
    CCDM_PETSC(VecAYPX(m.r, -1.0, m.b));
    CCDM_PETSC(VecNorm(m.r, NORM_2, &rn));
    res.residual_norm = double(rn);
    PetscInt loc = -1;
    PetscReal mx = 0;
    CCDM_PETSC(VecAbs(m.r));
    CCDM_PETSC(VecMax(m.r, &loc, &mx));
    res.worst_packed_row = loc;
    res.worst_residual = double(mx);
  }
  return res;
}

}  // namespace ccdm::gas::detail
