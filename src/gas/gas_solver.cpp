// GasSolver: staggered finite volumes, semi-implicit drag, pressure projection (see the header).
// The per-face and per-cell loops below are plain array code; MPI appears only in the halo
// exchanges and reductions between them, PETSc only behind PressureSolver.
#include "ccdm/gas/gas_solver.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>

#include "ccdm/core/error.hpp"

#if defined(__x86_64__) && defined(__GNUC__)
// GCC 12's intrinsics pass _mm512_undefined_pd() as the unused source of unmasked
// operations, which -Wmaybe-uninitialized reports at every use.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>
#endif
#include "pressure_solver.hpp"

#ifdef CCDM_GAS_PHASE_TIMERS
#include <x86intrin.h>
// the phase that ends at each mark, in the step's order (detail::phase_ticks)
#define CCDM_PHASE_START(m) (m).phase_t = __rdtsc()
#define CCDM_PHASE(m, k)                          \
  do {                                            \
    const unsigned long long t_ = __rdtsc();      \
    (m).phase_sum[k] += double(t_ - (m).phase_t); \
    (m).phase_t = t_;                             \
  } while (0)
#else
#define CCDM_PHASE_START(m) ((void)0)
#define CCDM_PHASE(m, k) ((void)0)
#endif

namespace ccdm::gas {

namespace {
// Neighbour codes (cells are >= 0).
constexpr int kWall = -1, kInlet = -2, kOutlet = -3, kMissing = -4;

// f(std::integral_constant<int, b>) for the axes b != A in increasing order.
template <int A, class F>
inline void for_other_axes(F&& f) {
  if constexpr (A != 0) f(std::integral_constant<int, 0>{});
  if constexpr (A != 1) f(std::integral_constant<int, 1>{});
  if constexpr (A != 2) f(std::integral_constant<int, 2>{});
}

// f.template operator()<P, Q>() with the run-time flags p, q as template arguments (two axes'
// activity), so that the loops over the axes fold at compile time.
template <class F>
inline void with_flags(bool p, bool q, F&& f) {
  if (p && q)
    f.template operator()<true, true>();
  else if (p)
    f.template operator()<true, false>();
  else if (q)
    f.template operator()<false, true>();
  else
    f.template operator()<false, false>();
}
// The same with the activity of the x and y axes (z, the inlet axis, is always active).
template <class F>
inline void with_active_xy(bool x, bool y, F&& f) {
  with_flags(x, y, std::forward<F>(f));
}

// 0 + n[a] / h[a] summed over the active axes in increasing order (z always active), each
// quotient as the product with ih[a] = 1 / h[a] (div_u's operations).
template <bool X, bool Y>
inline double sum_of_quotients(const double* n, const double* ih) {
  constexpr bool on[3] = {X, Y, true};
  double d = 0;
  for (int a = 0; a < 3; ++a)
    if (on[a]) d += n[a] * ih[a];
  return d;
}

// Eight interior faces of one axis whose cells are consecutive (c0 .. c0 + 7) and whose
// neighbours sit at the same offsets from their cells (a row of a structured grid): the
// predictor's vector kernel loads them as contiguous lanes.
struct FaceGroup {
  int c0;
  int dN, dM, dcp[2], dcm[2], dnp[2], dnm[2];
  // lanes whose edge towards -b (wm) / +b (wp) of other axis j is the domain's boundary
  // (FaceStencil::bnd), and its kind there (km, kp: kWall, kInlet or kOutlet; one per group)
  unsigned char wm[2], wp[2];
  signed char km[2], kp[2];
};

// The inputs and outputs of the kernel: the step's fields component by component (SoA copies:
// X[k] is component k of the Vec3 field X), the scalar fields as they are.
struct PredictData {
  const double *e, *bt, *dv;
  const double *U[3], *F[3], *US[3], *S[3], *FE[3];
  double *SD, *SUST;  // component a of d and u** (SoA: the kernel writes no Vec3)
  double *FC, *FQ;    // component a of the face coefficient and the volume flux (build_rows)
  bool* fc_changed;   // set if a face coefficient written differs from the one it replaces
  double area;        // of the a-faces
  double rho_dt, conv, mu, mu_aa, inv_ha, Ga;
  double mu_bb[3], mu_ab[3];
  double cin[3];              // an inlet edge along b: the inflow's rho u_in A_b / V
  const double* eo;           // the voidage at the step's start (the inlet's old U / eps)
  double u_in, uin_new, fin;  // the inlet's old and new velocity, its old flux u_in A_a
  bool no_slip;               // the walls' shear (the boundary lanes of FaceGroup)
};

// solvers made from now on take wall faces as lanes (detail::set_side_runs)
bool side_runs_enabled = true;
// solvers made from now on keep the pressure matrix as its stencil (detail::set_matrix_operator)
bool matrix_operator_enabled = true;

#if defined(__x86_64__) && defined(__GNUC__)
typedef __m512d V8d;
struct Lanes8 {
  V8d diag, r, kn[6];
};
__attribute__((target("avx512f"), always_inline)) inline V8d at(const double* x, int c0, int off) {
  return _mm512_loadu_pd(x + c0 + off);
}
// A boundary lane (FaceGroup::wm / wp) adds what the boundary code adds: nothing through a
// wall or the outlet (k = +0: diag and kn as they were), the inflow's rho u_in A_b / V to diag
// through the inlet.
template <int a, int b, int j>
__attribute__((target("avx512f"), always_inline)) inline void conv_edges8(const FaceGroup& g, const PredictData& P,
                                                                          Lanes8& L) {
  const V8d zero = _mm512_setzero_pd(), conv = _mm512_set1_pd(P.conv), nconv = _mm512_set1_pd(-P.conv);
  const double* Fb = P.F[b];
  {  // +b edge
    const V8d k = _mm512_mask_mov_pd(
        _mm512_mul_pd(nconv, _mm512_min_pd(_mm512_add_pd(at(Fb, g.c0, 0), at(Fb, g.c0, g.dN)), zero)), g.wp[j], zero);
    L.diag = _mm512_add_pd(L.diag, k);
    L.kn[2 * b + 1] = _mm512_add_pd(L.kn[2 * b + 1], k);
  }
  {  // -b edge
    const V8d k = _mm512_mask_mov_pd(
        _mm512_mul_pd(conv, _mm512_max_pd(_mm512_add_pd(at(Fb, g.c0, g.dcm[j]), at(Fb, g.c0, g.dnm[j])), zero)),
        g.wm[j], zero);
    const V8d kd = g.km[j] == kInlet ? _mm512_mask_mov_pd(k, g.wm[j], _mm512_set1_pd(P.cin[b])) : k;
    L.diag = _mm512_add_pd(L.diag, kd);
    L.kn[2 * b] = _mm512_add_pd(L.kn[2 * b], k);
  }
}
// A boundary lane (FaceGroup::wm / wp) takes the boundary code's terms instead: k = +0 (kn and
// diag as they were), diag += (ec + eN) mu_bb at the inlet and a no-slip wall (+0 at a
// free-slip wall and the outlet), no transpose term (+0 taken off r, -0 added: r as it was).
// Outlet (the face's front is the outlet, N = c): no transpose terms (the -b one reads
// U[Q] - U[Q] = +0, taken off r; the +b one is -0, added).
template <int a, int b, int j, bool Outlet>
__attribute__((target("avx512f"), always_inline)) inline void visc_edges8(const FaceGroup& g, const PredictData& P,
                                                                          V8d ec, V8d eN, Lanes8& L) {
  const V8d quarter = _mm512_set1_pd(0.25);
  const V8d mu_bb = _mm512_set1_pd(P.mu_bb[b]), mu_ab = _mm512_set1_pd(P.mu_ab[b]);
  const double* Ub = P.U[b];
  const V8d zero = _mm512_setzero_pd(), nzero = _mm512_set1_pd(-0.0);
  const V8d shear = _mm512_mul_pd(_mm512_add_pd(ec, eN), mu_bb);
  const auto sheared = [&](int kind) { return kind == kInlet || (kind == kWall && P.no_slip); };
  {  // s = 0: the -b edge
    const __mmask8 m = g.wm[j];
    const V8d ee = _mm512_mul_pd(
        quarter, _mm512_add_pd(_mm512_add_pd(_mm512_add_pd(ec, eN), at(P.e, g.c0, g.dcm[j])), at(P.e, g.c0, g.dnm[j])));
    const V8d k = _mm512_mask_mov_pd(_mm512_mul_pd(ee, mu_bb), m, zero);
    L.diag = _mm512_add_pd(L.diag, m && sheared(g.km[j]) ? _mm512_mask_mov_pd(k, m, shear) : k);
    L.kn[2 * b] = _mm512_add_pd(L.kn[2 * b], k);
    const V8d t = _mm512_mask_mov_pd(
        _mm512_mul_pd(_mm512_mul_pd(ee, mu_ab), _mm512_sub_pd(at(Ub, g.c0, g.dnm[j]), at(Ub, g.c0, g.dcm[j]))), m,
        zero);
    L.r = _mm512_sub_pd(L.r, t);
  }
  {  // s = 1: the +b edge
    const __mmask8 m = g.wp[j];
    const V8d ee = _mm512_mul_pd(
        quarter, _mm512_add_pd(_mm512_add_pd(_mm512_add_pd(ec, eN), at(P.e, g.c0, g.dcp[j])), at(P.e, g.c0, g.dnp[j])));
    const V8d k = _mm512_mask_mov_pd(_mm512_mul_pd(ee, mu_bb), m, zero);
    L.diag = _mm512_add_pd(L.diag, m && sheared(g.kp[j]) ? _mm512_mask_mov_pd(k, m, shear) : k);
    L.kn[2 * b + 1] = _mm512_add_pd(L.kn[2 * b + 1], k);
    const V8d t = Outlet ? nzero
                         : _mm512_mask_mov_pd(_mm512_mul_pd(_mm512_mul_pd(ee, mu_ab),
                                                            _mm512_sub_pd(at(Ub, g.c0, g.dN), at(Ub, g.c0, 0))),
                                              m, nzero);
    L.r = _mm512_add_pd(L.r, t);
  }
}
template <int a, int b, int j>
__attribute__((target("avx512f"), always_inline)) inline void lag_edges8(const FaceGroup& g, const PredictData& P,
                                                                         Lanes8& L) {
  const double* Ua = P.U[a];
  L.r = _mm512_add_pd(L.r, _mm512_mul_pd(L.kn[2 * b], at(Ua, g.c0, g.dcm[j])));
  L.r = _mm512_add_pd(L.r, _mm512_mul_pd(L.kn[2 * b + 1], at(Ua, g.c0, g.dcp[j])));
}

// predict_faces' interior loop (lagged neighbours) for groups of eight faces in a row: the
// scalar loop's IEEE operations in its order, lane by lane (the file has no FMA contraction),
// the upwind selections as max / min (an outflow face adds k = +-0, which leaves diag (> 0) and
// kn (+0) as they are: the scalar loop's doubles). B0 / B1: the other axes b0 < b1 of a are
// active.
// Kind: 0 inner faces, 1 the outlet in front (FaceStencil::outlet), 2 the inlet behind
// (FaceStencil::inlet).
template <int a, bool B0, bool B1, bool Viscous, bool ModelA, int Kind>
__attribute__((target("avx512f"))) void predict_groups8(const std::vector<FaceGroup>& groups, const PredictData& P) {
  constexpr bool Outlet = Kind == 1, Inlet = Kind == 2;
  constexpr int b0 = a == 0 ? 1 : 0, b1 = a == 2 ? 1 : 2;
  const V8d zero = _mm512_setzero_pd(), half = _mm512_set1_pd(0.5);
  const V8d one = _mm512_set1_pd(1.0), two3 = _mm512_set1_pd(2.0 / 3.0);
  const V8d rho_dt = _mm512_set1_pd(P.rho_dt), conv = _mm512_set1_pd(P.conv), nconv = _mm512_set1_pd(-P.conv);
  const V8d mu = _mm512_set1_pd(P.mu), mu_aa = _mm512_set1_pd(P.mu_aa), inv_ha = _mm512_set1_pd(P.inv_ha);
  const V8d Ga = _mm512_set1_pd(P.Ga);
  const V8d area = _mm512_set1_pd(P.area);
  const double *Ua = P.U[a], *Fa = P.F[a];
  __mmask8 fch = 0;
  for (const FaceGroup& g : groups) {
    const int c0 = g.c0;
    const V8d uo = at(Ua, c0, 0);
    const V8d ef = at(P.FE[a], c0, 0);
    const V8d ec = at(P.e, c0, 0), eN = at(P.e, c0, g.dN);
    const V8d bf = _mm512_mul_pd(half, _mm512_add_pd(at(P.bt, c0, 0), at(P.bt, c0, g.dN)));
    const V8d usf = _mm512_mul_pd(half, _mm512_add_pd(at(P.US[a], c0, 0), at(P.US[a], c0, g.dN)));
    // (no source anywhere: 0.5 (0 + 0) = +0, the value itself)
    const V8d sf = P.S[a] ? _mm512_mul_pd(half, _mm512_add_pd(at(P.S[a], c0, 0), at(P.S[a], c0, g.dN))) : zero;
    const V8d th = ModelA ? ef : one;
    Lanes8 L;
    L.diag = _mm512_add_pd(_mm512_mul_pd(rho_dt, ef), bf);
    L.r = _mm512_add_pd(
        _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(_mm512_mul_pd(rho_dt, ef), uo), _mm512_mul_pd(bf, usf)), sf),
        _mm512_mul_pd(th, Ga));
    for (int d = 0; d < 6; ++d) L.kn[d] = zero;
    // the inlet behind: its velocity U / eps (new, for the implicit terms; old, for the strain)
    [[maybe_unused]] const V8d ulo = Inlet ? _mm512_div_pd(_mm512_set1_pd(P.uin_new), ec) : zero;
    if constexpr (Inlet) {  // convection, back face: the inlet's flux U A; its k times U / eps into r
      const V8d k = _mm512_mul_pd(conv, _mm512_max_pd(_mm512_add_pd(_mm512_set1_pd(P.fin), at(Fa, c0, 0)), zero));
      L.diag = _mm512_add_pd(L.diag, k);
      L.r = _mm512_add_pd(L.r, _mm512_mul_pd(k, ulo));
    } else {  // convection, back face: inflow when q > 0
      const V8d k = _mm512_mul_pd(conv, _mm512_max_pd(_mm512_add_pd(at(Fa, c0, g.dM), at(Fa, c0, 0)), zero));
      L.diag = _mm512_add_pd(L.diag, k);
      L.kn[2 * a] = _mm512_add_pd(L.kn[2 * a], k);
    }
    if constexpr (!Outlet) {  // front face: inflow when q < 0 (the outlet: zero gradient, none)
      const V8d k = _mm512_mul_pd(nconv, _mm512_min_pd(_mm512_add_pd(at(Fa, c0, 0), at(Fa, c0, g.dN)), zero));
      L.diag = _mm512_add_pd(L.diag, k);
      L.kn[2 * a + 1] = _mm512_add_pd(L.kn[2 * a + 1], k);
    }
    if constexpr (B0) conv_edges8<a, b0, 0>(g, P, L);
    if constexpr (B1) conv_edges8<a, b1, 1>(g, P, L);
    if constexpr (Viscous) {
      const V8d kc = _mm512_mul_pd(ec, mu_aa);
      L.diag = _mm512_add_pd(L.diag, kc);
      if constexpr (Inlet)
        L.r = _mm512_add_pd(L.r, _mm512_mul_pd(kc, ulo));
      else
        L.kn[2 * a] = _mm512_add_pd(L.kn[2 * a], kc);
      const V8d u_m = Inlet ? _mm512_div_pd(_mm512_set1_pd(P.u_in), at(P.eo, c0, 0)) : at(Ua, c0, g.dM);
      const V8d dudx_c = _mm512_mul_pd(_mm512_sub_pd(uo, u_m), inv_ha);
      const V8d tau_c =
          _mm512_mul_pd(_mm512_mul_pd(ec, mu), _mm512_sub_pd(dudx_c, _mm512_mul_pd(two3, at(P.dv, c0, 0))));
      if constexpr (Outlet) {  // traction-free outlet: tau_N = tau_c = 0, r += (0 - 0) / h
        (void)tau_c;
        L.r = _mm512_add_pd(L.r, _mm512_mul_pd(_mm512_sub_pd(zero, zero), inv_ha));
      } else {
        const V8d uNN = at(Ua, c0, g.dN);
        const V8d kN = _mm512_mul_pd(eN, mu_aa);
        L.diag = _mm512_add_pd(L.diag, kN);
        L.kn[2 * a + 1] = _mm512_add_pd(L.kn[2 * a + 1], kN);
        const V8d tau_N = _mm512_mul_pd(
            _mm512_mul_pd(eN, mu),
            _mm512_sub_pd(_mm512_mul_pd(_mm512_sub_pd(uNN, uo), inv_ha), _mm512_mul_pd(two3, at(P.dv, c0, g.dN))));
        L.r = _mm512_add_pd(L.r, _mm512_mul_pd(_mm512_sub_pd(tau_N, tau_c), inv_ha));
      }
      if constexpr (B0) visc_edges8<a, b0, 0, Outlet>(g, P, ec, eN, L);
      if constexpr (B1) visc_edges8<a, b1, 1, Outlet>(g, P, ec, eN, L);
    }
    const V8d inv_diag = _mm512_div_pd(one, L.diag);
    const V8d dc = _mm512_mul_pd(th, inv_diag);
    _mm512_storeu_pd(P.SD + c0, dc);
    // the lagged neighbours in the order d = 0..5
    if constexpr (B0 && b0 < a) lag_edges8<a, b0, 0>(g, P, L);
    if constexpr (B1 && b1 < a) lag_edges8<a, b1, 1>(g, P, L);
    if constexpr (!Inlet) L.r = _mm512_add_pd(L.r, _mm512_mul_pd(L.kn[2 * a], at(Ua, c0, g.dM)));
    if constexpr (!Outlet) L.r = _mm512_add_pd(L.r, _mm512_mul_pd(L.kn[2 * a + 1], at(Ua, c0, g.dN)));
    if constexpr (B0 && b0 > a) lag_edges8<a, b0, 0>(g, P, L);
    if constexpr (B1 && b1 > a) lag_edges8<a, b1, 1>(g, P, L);
    const V8d u = _mm512_mul_pd(L.r, inv_diag);
    _mm512_storeu_pd(P.SUST + c0, u);
    {  // build_rows' coefficient (ef A) d / h and flux (ef A) u**, as its scalar loop computes them
      const V8d efA = _mm512_mul_pd(ef, area);
      const V8d fc = _mm512_mul_pd(_mm512_mul_pd(efA, dc), inv_ha);
      fch |= _mm512_cmp_pd_mask(fc, _mm512_loadu_pd(P.FC + c0), _CMP_NEQ_UQ);
      _mm512_storeu_pd(P.FC + c0, fc);
      _mm512_storeu_pd(P.FQ + c0, _mm512_mul_pd(efA, u));
    }
  }
  if (fch) *P.fc_changed = true;
}
const bool cpu_avx512 = [] {
  __builtin_cpu_init();
  return bool(__builtin_cpu_supports("avx512f"));
}();
bool predict_avx512 = [] {
  const char* v = std::getenv("CCDM_GAS_LANES");
  return cpu_avx512 && !(v && (std::string(v) == "0" || std::string(v) == "scalar"));
}();
#else
template <int a, bool B0, bool B1, bool Viscous, bool ModelA, int Kind>
void predict_groups8(const std::vector<FaceGroup>&, const PredictData&) {}
constexpr bool cpu_avx512 = false;
bool predict_avx512 = false;
#endif

// The checks of the step's inputs and results over flat arrays of doubles, eight values at a
// time (GCC vector types: one AVX-512 register where the CPU has it, else narrower registers),
// with the answers of the element-by-element loops they replace: a sum of x - x is 0 exactly
// when every x is finite (the order of the sum cannot change that), and minima / maxima of
// finite values do not depend on the order.
static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 arrays are checked as doubles");
// a Vec3 array as its doubles (no member access: the array of a rank without cells may be null)
inline const double* as_doubles(const Vec3* v) { return reinterpret_cast<const double*>(v); }
// (the helpers are inlined into their clones: no V8 crosses a call, whatever the ABI)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
using V8 = double __attribute__((vector_size(64)));
using M8 = long long __attribute__((vector_size(64)));
inline __attribute__((always_inline)) V8 load8(const double* x) {
  V8 v;
  std::memcpy(&v, x, sizeof v);
  return v;
}
inline __attribute__((always_inline)) double lanes_sum(V8 v) {
  double s = 0;
  for (int k = 0; k < 8; ++k) s += v[k];
  return s;
}
// The step's checks of a field as it is written (correct()): the largest |x| w (w > 0, the
// field's weight) and the finiteness probe (the sum of x - x: 0 if and only if every x is
// finite), lane by lane in a kernel's eight lanes, then folded into one MaxProbe. The maximum
// is exact in any order; with a NaN present the probe is NaN and the maximum is not used.
struct MaxProbe {
  double max = 0, probe = 0;
  void add(double x, double w) {
    max = std::max(max, std::abs(x) * w);
    probe += x - x;
  }
};
struct MaxProbe8 {
  V8 max{}, probe{};
  inline __attribute__((always_inline)) void add(V8 x, double w) {
    const V8 a = V8(M8(x) & ~M8(-V8{})) * w;  // |x| w (the sign bit cleared)
    max = a > max ? a : max;
    probe += x - x;
  }
  inline __attribute__((always_inline)) void fold(MaxProbe& m) const {
    for (int k = 0; k < 8; ++k) m.max = std::max(m.max, max[k]);
    m.probe += lanes_sum(probe);
  }
};
// The sum of x - x over x[0..n) (0: all finite; NaN otherwise; four sums: no chain of dependent
// additions), and whether every x is +0.0 (no bit set), in one pass
inline __attribute__((always_inline)) double probe_zero_body(const double* x, std::size_t n, bool* all_zero) {
  V8 acc{}, acc1{}, acc2{}, acc3{};
  M8 bits{};
  std::size_t i = 0;
  for (; i + 32 <= n; i += 32) {
    const V8 v0 = load8(x + i), v1 = load8(x + i + 8), v2 = load8(x + i + 16), v3 = load8(x + i + 24);
    acc += v0 - v0;
    acc1 += v1 - v1;
    acc2 += v2 - v2;
    acc3 += v3 - v3;
    bits |= (M8(v0) | M8(v1)) | (M8(v2) | M8(v3));
  }
  for (; i + 8 <= n; i += 8) {
    const V8 v = load8(x + i);
    acc += v - v;
    bits |= M8(v);
  }
  long long any = 0;
  for (int k = 0; k < 8; ++k) any |= bits[k];
  double s = lanes_sum((acc + acc1) + (acc2 + acc3));
  for (; i < n; ++i) {
    s += x[i] - x[i];
    long long b;
    std::memcpy(&b, x + i, sizeof b);
    any |= b;
  }
  *all_zero = any == 0;
  return s;
}
// the probe alone (the zero test's operations drop out)
inline __attribute__((always_inline)) double nonfinite_probe_body(const double* x, std::size_t n) {
  bool all_zero = false;
  return probe_zero_body(x, n, &all_zero);
}
// whether every x of x[0..n) is in the interval from lo to hi, each end closed or open (LoClosed,
// HiClosed); false for NaN
template <bool LoClosed, bool HiClosed>
inline __attribute__((always_inline)) bool in_range1(double v, double lo, double hi) {
  return (LoClosed ? v >= lo : v > lo) & (HiClosed ? v <= hi : v < hi);
}
template <bool LoClosed, bool HiClosed>
inline __attribute__((always_inline)) bool all_in_range_body(const double* x, std::size_t n, double lo, double hi) {
  M8 ok = ~M8{};
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    const V8 v = load8(x + i);
    M8 a, b;
    if constexpr (LoClosed)
      a = v >= lo;
    else
      a = v > lo;
    if constexpr (HiClosed)
      b = v <= hi;
    else
      b = v < hi;
    ok &= a & b;
  }
  bool r = true;
  for (int k = 0; k < 8; ++k) r &= ok[k] != 0;
  for (; i < n; ++i) r &= in_range1<LoClosed, HiClosed>(x[i], lo, hi);
  return r;
}
inline __attribute__((always_inline)) void store8(double* x, V8 v) { std::memcpy(x, &v, sizeof v); }
// Component k of eight Vec3 (x: their 24 doubles) by two two-vector shuffles (vpermt2pd with
// AVX-512F).
inline __attribute__((always_inline)) V8 comp8(V8 a, V8 b, V8 d, int k) {
  if (k == 0)
    return __builtin_shuffle(__builtin_shuffle(a, b, M8{0, 3, 6, 9, 12, 15, 0, 0}), d, M8{0, 1, 2, 3, 4, 5, 10, 13});
  if (k == 1)
    return __builtin_shuffle(__builtin_shuffle(a, b, M8{1, 4, 7, 10, 13, 0, 0, 0}), d, M8{0, 1, 2, 3, 4, 8, 11, 14});
  return __builtin_shuffle(__builtin_shuffle(a, b, M8{2, 5, 8, 11, 14, 0, 0, 0}), d, M8{0, 1, 2, 3, 4, 9, 12, 15});
}
inline __attribute__((always_inline)) V8 comp8_of(const double* x, int k) {
  return comp8(load8(x), load8(x + 8), load8(x + 16), k);
}
// The components of n Vec3 (x: their 3n doubles) into separate arrays (o_k[i] = x[3 i + k];
// a null o_k is skipped), eight Vec3 at a time, the same doubles as element by element; and
// nonfinite_probe of the 3 n doubles in the same pass (0 if and only if every one is finite)
inline __attribute__((always_inline)) double deinterleave3_probe_body(const double* x, std::size_t n, double* o0,
                                                                      double* o1, double* o2) {
  V8 acc{};
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    const V8 a = load8(x + 3 * i), b = load8(x + 3 * i + 8), d = load8(x + 3 * i + 16);
    acc += (a - a) + (b - b) + (d - d);
    if (o0) store8(o0 + i, comp8(a, b, d, 0));
    if (o1) store8(o1 + i, comp8(a, b, d, 1));
    if (o2) store8(o2 + i, comp8(a, b, d, 2));
  }
  double s = lanes_sum(acc);
  for (; i < n; ++i) {
    s += (x[3 * i] - x[3 * i]) + (x[3 * i + 1] - x[3 * i + 1]) + (x[3 * i + 2] - x[3 * i + 2]);
    if (o0) o0[i] = x[3 * i];
    if (o1) o1[i] = x[3 * i + 1];
    if (o2) o2[i] = x[3 * i + 2];
  }
  return s;
}
// The components alone (o_k[i] = x[3 i + k]; a null o_k is skipped): the same copies, the
// probe unused (its arithmetic drops out where inlined)
inline __attribute__((always_inline)) void deinterleave3_body(const double* x, std::size_t n, double* o0, double* o1,
                                                              double* o2) {
  (void)deinterleave3_probe_body(x, n, o0, o1, o2);
}
// y += x (the doubles of axpy_lanes(1, x, y): 1 x is x) and nonfinite_probe of the new y, in one
// pass
inline __attribute__((always_inline)) double add_probe_body(const double* x, double* y, std::size_t n) {
  V8 acc{};
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    const V8 v = load8(y + i) + load8(x + i);
    store8(y + i, v);
    acc += v - v;
  }
  double s = lanes_sum(acc);
  for (; i < n; ++i) {
    y[i] += x[i];
    s += y[i] - y[i];
  }
  return s;
}
#if defined(__x86_64__) && defined(__GNUC__)
#define CCDM_GAS_CHECK_CLONES(name, ret, params, args)                                     \
  __attribute__((target("avx512f"))) ret name##_avx512 params { return name##_body args; } \
  ret name##_base params { return name##_body args; }                                      \
  ret name params { return cpu_avx512 ? name##_avx512 args : name##_base args; }
#else
#define CCDM_GAS_CHECK_CLONES(name, ret, params, args) \
  ret name params { return name##_body args; }
#endif
CCDM_GAS_CHECK_CLONES(nonfinite_probe, double, (const double* x, std::size_t n), (x, n))
// all_in_range with AVX-512F masks where the CPU has them (GCC 12 compares the lanes of the
// body's AVX-512 clone one by one, ~6 cycles per value): the same answer, false for NaN
// (ordered, non-signalling compares)
#if defined(__x86_64__) && defined(__GNUC__)
template <bool LoClosed, bool HiClosed>
__attribute__((target("avx512f"))) bool all_in_range_avx512(const double* x, std::size_t n, double lo, double hi) {
  const __m512d L = _mm512_set1_pd(lo), H = _mm512_set1_pd(hi);
  __mmask8 ok = 0xff;
  std::size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    const __m512d v = _mm512_loadu_pd(x + i);
    ok &= __mmask8(_mm512_cmp_pd_mask(v, L, LoClosed ? _CMP_GE_OQ : _CMP_GT_OQ) &
                   _mm512_cmp_pd_mask(v, H, HiClosed ? _CMP_LE_OQ : _CMP_LT_OQ));
  }
  bool r = ok == 0xff;
  for (; i < n; ++i) r &= in_range1<LoClosed, HiClosed>(x[i], lo, hi);
  return r;
}
#endif
template <bool LoClosed, bool HiClosed>
bool all_in_range(const double* x, std::size_t n, double lo, double hi) {
#if defined(__x86_64__) && defined(__GNUC__)
  if (cpu_avx512) return all_in_range_avx512<LoClosed, HiClosed>(x, n, lo, hi);
#endif
  return all_in_range_body<LoClosed, HiClosed>(x, n, lo, hi);
}
CCDM_GAS_CHECK_CLONES(probe_zero, double, (const double* x, std::size_t n, bool* all_zero), (x, n, all_zero))
CCDM_GAS_CHECK_CLONES(deinterleave3, void, (const double* x, std::size_t n, double* o0, double* o1, double* o2),
                      (x, n, o0, o1, o2))
CCDM_GAS_CHECK_CLONES(deinterleave3_probe, double, (const double* x, std::size_t n, double* o0, double* o1, double* o2),
                      (x, n, o0, o1, o2))
CCDM_GAS_CHECK_CLONES(add_probe, double, (const double* x, double* y, std::size_t n), (x, y, n))
#undef CCDM_GAS_CHECK_CLONES
#pragma GCC diagnostic pop

// Owned cells whose neighbours along every active axis are local cells, as runs of consecutive
// cells whose neighbours sit at the same offsets (the rows of the structured grid, on a slab of
// it): the per-cell kernels below take eight cells of a run at a time (c + lo[a] / c + hi[a]
// instead of loaded neighbour indices, the Vec3 fields' components by two-vector shuffles), the
// rest of a run one by one; each cell gets the operations of the general loops they replace, in
// their order (the same doubles; -ffp-contract=off for this file).
struct CellRun {
  int c0, n;
  int lo[3], hi[3];  // offset of the low / high neighbour along each axis (0 on an inactive axis)
};
// (-Wpsabi for the rest of the file: these helpers are inlined, no V8 crosses a call; GCC reports
// the warning at the end of the file, past any pop)
#pragma GCC diagnostic ignored "-Wpsabi"
// component k of v[c .. c + 7]
inline __attribute__((always_inline)) V8 comp8(const Vec3* v, int c, int k) {
  return comp8_of(as_doubles(v) + 3 * std::ptrdiff_t(c), k);
}
// v[c .. c + 7] = the components w[0..2]
inline __attribute__((always_inline)) void put8(Vec3* v, int c, const V8* w) {
  double* x = reinterpret_cast<double*>(v) + 3 * std::ptrdiff_t(c);
  store8(x, __builtin_shuffle(__builtin_shuffle(w[0], w[1], M8{0, 8, 0, 1, 9, 0, 2, 10}), w[2],
                              M8{0, 1, 8, 3, 4, 9, 6, 7}));
  store8(x + 8, __builtin_shuffle(__builtin_shuffle(w[0], w[1], M8{0, 3, 11, 0, 4, 12, 0, 5}), w[2],
                                  M8{10, 1, 2, 11, 4, 5, 12, 7}));
  store8(x + 16, __builtin_shuffle(__builtin_shuffle(w[0], w[1], M8{13, 0, 6, 14, 0, 7, 15, 0}), w[2],
                                   M8{0, 13, 2, 3, 14, 5, 6, 15}));
}
// component k of v[c .. c + 7] from its SoA copy S[k] where there is one (the same doubles)
inline __attribute__((always_inline)) V8 comp8_soa(const Vec3* v, const double* const* S, int c, int k) {
  return S[k] ? load8(S[k] + c) : comp8(v, c, k);
}
// put8, and the active components also into SO[a][c .. c + 7] where SO[a] (the predictor's SoA
// copies, written by the kernels that make the Vec3 field)
template <bool X, bool Y>
inline __attribute__((always_inline)) void put8_soa(Vec3* v, int c, const V8* w, double* const* SO) {
  constexpr bool on[3] = {X, Y, true};
  put8(v, c, w);
  for (int a = 0; a < 3; ++a)
    if (on[a] && SO[a]) store8(SO[a] + c, w[a]);
}
// the same for one cell: SO[a][c] = v[a] where SO[a] (an active component)
inline __attribute__((always_inline)) void put1_soa(double* const* SO, int c, const Vec3& v) {
  for (int a = 0; a < 3; ++a)
    if (SO[a]) SO[a][c] = v[a];
}
// X, Y: the x and y axes active (z always is); each kernel takes eight cells of a run at a time,
// then the run's last cells one by one.
// u^{n+1} = u** - d (p_N - p_c) / h (correct(); SUS, SD: u** and d by component where kept, else
// the Vec3 arrays), and the new volume flux eps_f u A of the face (FE: the step's face voidage by
// component; FL, SOF: the flux and its SoA copy)
template <bool X, bool Y, bool Vec>
inline __attribute__((always_inline)) void runs_correct_u_body(const CellRun* R, std::size_t nr, const double* P,
                                                               const Vec3* UST, const Vec3* D, const double* const* SUS,
                                                               const double* const* SD, const double* IH, Vec3* U,
                                                               double* const* SO, const double* const* FE,
                                                               const double* A3, Vec3* FL, double* const* SOF,
                                                               MaxProbe* UM) {
  constexpr bool on[3] = {X, Y, true};
  MaxProbe8 um8;
  for (std::size_t k = 0; k < nr; ++k) {
    const CellRun& run = R[k];
    const int end = run.c0 + run.n;
    int c = run.c0;
    for (; Vec && c + 8 <= end; c += 8) {
      V8 u[3] = {V8{}, V8{}, V8{}};
      const V8 pc = load8(P + c);
      for (int a = 0; a < 3; ++a)
        if (on[a]) {
          u[a] = comp8_soa(UST, SUS, c, a) - comp8_soa(D, SD, c, a) * (load8(P + c + run.hi[a]) - pc) * IH[a];
          um8.add(u[a], A3[a]);
        }
      put8_soa<X, Y>(U, c, u, SO);
      V8 f[3] = {V8{}, V8{}, V8{}};
      for (int a = 0; a < 3; ++a)
        if (on[a]) f[a] = load8(FE[a] + c) * u[a] * A3[a];
      put8_soa<X, Y>(FL, c, f, SOF);
    }
    for (; c < end; ++c) {
      for (int a = 0; a < 3; ++a) {
        if (!on[a]) {
          U[c][a] = 0.0;
          continue;
        }
        const double ua = SUS[a] ? SUS[a][c] : UST[c][a], da = SD[a] ? SD[a][c] : D[c][a];
        U[c][a] = ua - da * (P[c + run.hi[a]] - P[c]) * IH[a];
        UM->add(U[c][a], A3[a]);
      }
      put1_soa(SO, c, U[c]);
      for (int a = 0; a < 3; ++a) FL[c][a] = on[a] ? FE[a][c] * U[c][a] * A3[a] : 0.0;
      put1_soa(SOF, c, FL[c]);
    }
  }
  um8.fold(*UM);
}
// the discrete continuity residual of a cell from the new volume fluxes of its faces (correct();
// SF: the fluxes' SoA copies where kept, else the Vec3 array FL)
template <bool X, bool Y, bool Vec>
inline __attribute__((always_inline)) void runs_mass_res_body(const CellRun* R, std::size_t nr, const double* E,
                                                              const double* EO, const Vec3* FL, const double* const* SF,
                                                              double vol_dt, double* MR, MaxProbe* RM) {
  constexpr bool on[3] = {X, Y, true};
  MaxProbe8 rm8;
  for (std::size_t k = 0; k < nr; ++k) {
    const CellRun& run = R[k];
    const int end = run.c0 + run.n;
    int c = run.c0;
    for (; Vec && c + 8 <= end; c += 8) {
      V8 r = (load8(E + c) - load8(EO + c)) * vol_dt;
      for (int a = 0; a < 3; ++a) {
        if (!on[a]) continue;
        const int M = c + run.lo[a];
        if (SF[a]) {
          r += load8(SF[a] + c);
          r -= load8(SF[a] + M);
        } else {
          r += comp8(FL, c, a);
          r -= comp8(FL, M, a);
        }
      }
      store8(MR + c, r);
      rm8.add(r, 1.0);
    }
    for (; c < end; ++c) {
      double r = (E[c] - EO[c]) * vol_dt;
      for (int a = 0; a < 3; ++a) {
        if (!on[a]) continue;
        r += FL[c][a];
        r -= FL[c + run.lo[a]][a];
      }
      MR[c] = r;
      RM->add(r, 1.0);
    }
  }
  rm8.fold(*RM);
}
// the step's face voidage of the active axes (step()), by component (FE[a]): the mean of the
// two cells (every active neighbour a cell); an inactive component has none
template <bool X, bool Y, bool Vec>
inline __attribute__((always_inline)) void runs_feps_body(const CellRun* R, std::size_t nr, const double* E,
                                                          double* const* FE) {
  constexpr bool on[3] = {X, Y, true};
  for (std::size_t k = 0; k < nr; ++k) {
    const CellRun& run = R[k];
    const int end = run.c0 + run.n;
    int c = run.c0;
    for (; Vec && c + 8 <= end; c += 8) {
      V8 f[3] = {V8{}, V8{}, V8{}};
      const V8 e = load8(E + c);
      for (int a = 0; a < 3; ++a)
        if (on[a]) f[a] = 0.5 * (e + load8(E + c + run.hi[a]));
      for (int a = 0; a < 3; ++a)
        if (on[a]) store8(FE[a] + c, f[a]);
    }
    for (; c < end; ++c)
      for (int a = 0; a < 3; ++a)
        if (on[a]) FE[a][c] = 0.5 * (E[c] + E[c + run.hi[a]]);
  }
}
// the cell-centre velocity and pressure gradient handed to the coupling (outputs())
template <bool X, bool Y, bool Vec>
inline __attribute__((always_inline)) void runs_cell_fields_body(const CellRun* R, std::size_t nr, const Vec3* U,
                                                                 const double* const* SU, const double* P,
                                                                 const double* IH, Vec3 G, Vec3* UC, Vec3* GP) {
  constexpr bool on[3] = {X, Y, true};
  for (std::size_t k = 0; k < nr; ++k) {
    const CellRun& run = R[k];
    const int end = run.c0 + run.n;
    int c = run.c0;
    for (; Vec && c + 8 <= end; c += 8) {
      V8 u[3] = {V8{}, V8{}, V8{}}, g[3] = {V8{}, V8{}, V8{}};
      const V8 pc = load8(P + c);
      for (int a = 0; a < 3; ++a) {
        if (!on[a]) continue;
        const int N = c + run.hi[a], M = c + run.lo[a];
        u[a] = 0.5 * (comp8_soa(U, SU, c, a) + comp8_soa(U, SU, M, a));
        V8 sum = V8{};
        sum += load8(P + N) - pc;
        sum += pc - load8(P + M);
        g[a] = sum * (0.5 * IH[a]);
      }
      for (int a = 0; a < 3; ++a) g[a] = g[a] - G[a];
      put8(UC, c, u);
      put8(GP, c, g);
    }
    for (; c < end; ++c) {
      Vec3 u{}, g{};
      for (int a = 0; a < 3; ++a) {
        if (!on[a]) continue;
        const int N = c + run.hi[a], M = c + run.lo[a];
        u[a] = 0.5 * (U[c][a] + U[M][a]);
        double sum = 0;
        sum += P[N] - P[c];
        sum += P[c] - P[M];
        g[a] = sum * (0.5 * IH[a]);
      }
      UC[c] = u;
      GP[c] = g - G;
    }
  }
}
// div u at the cell centre (predict(); IH: 1 / h): sum_of_quotients' operations lane by lane
template <bool X, bool Y, bool Vec>
inline __attribute__((always_inline)) void runs_div_u_body(const CellRun* R, std::size_t nr, const Vec3* U,
                                                           const double* const* SU, const double* IH, double* D) {
  constexpr bool on[3] = {X, Y, true};
  for (std::size_t k = 0; k < nr; ++k) {
    const CellRun& run = R[k];
    const int end = run.c0 + run.n;
    int c = run.c0;
    for (; Vec && c + 8 <= end; c += 8) {
      V8 num[3] = {V8{}, V8{}, V8{}};
      for (int a = 0; a < 3; ++a)
        if (on[a]) num[a] = comp8_soa(U, SU, c, a) - comp8_soa(U, SU, c + run.lo[a], a);
      V8 d = V8{};
      for (int a = 0; a < 3; ++a)
        if (on[a]) d += num[a] * IH[a];
      store8(D + c, d);
    }
    for (; c < end; ++c) {
      double num[3] = {0, 0, 0};
      for (int a = 0; a < 3; ++a)
        if (on[a]) num[a] = U[c][a] - U[c + run.lo[a]][a];
      D[c] = sum_of_quotients<X, Y>(num, IH);
    }
  }
}
// Each kernel in an AVX-512F clone (eight cells at a time) and a base one (every cell one by one),
// chosen as the predictor's kernel is (predict_avx512: the CPU, CCDM_GAS_LANES, set_predict_lanes): name<X, Y>(...)
#if defined(__x86_64__) && defined(__GNUC__)
#define CCDM_GAS_RUN_CLONES(name, params, args)                  \
  template <bool X, bool Y>                                      \
  __attribute__((target("avx512f"))) void name##_avx512 params { \
    name##_body<X, Y, true> args;                                \
  }                                                              \
  template <bool X, bool Y>                                      \
  void name##_base params {                                      \
    name##_body<X, Y, false> args;                               \
  }                                                              \
  template <bool X, bool Y>                                      \
  void name params {                                             \
    if (predict_avx512)                                          \
      name##_avx512<X, Y> args;                                  \
    else                                                         \
      name##_base<X, Y> args;                                    \
  }
#else
#define CCDM_GAS_RUN_CLONES(name, params, args) \
  template <bool X, bool Y>                     \
  void name params {                            \
    name##_body<X, Y, false> args;              \
  }
#endif
CCDM_GAS_RUN_CLONES(runs_correct_u,
                    (const CellRun* R, std::size_t nr, const double* P, const Vec3* UST, const Vec3* D,
                     const double* const* SUS, const double* const* SD, const double* IH, Vec3* U, double* const* SO,
                     const double* const* FE, const double* A3, Vec3* FL, double* const* SOF, MaxProbe* UM),
                    (R, nr, P, UST, D, SUS, SD, IH, U, SO, FE, A3, FL, SOF, UM))
CCDM_GAS_RUN_CLONES(runs_mass_res,
                    (const CellRun* R, std::size_t nr, const double* E, const double* EO, const Vec3* FL,
                     const double* const* SF, double vol_dt, double* MR, MaxProbe* RM),
                    (R, nr, E, EO, FL, SF, vol_dt, MR, RM))
CCDM_GAS_RUN_CLONES(runs_feps, (const CellRun* R, std::size_t nr, const double* E, double* const* FE), (R, nr, E, FE))
CCDM_GAS_RUN_CLONES(runs_cell_fields,
                    (const CellRun* R, std::size_t nr, const Vec3* U, const double* const* SU, const double* P,
                     const double* IH, Vec3 G, Vec3* UC, Vec3* GP),
                    (R, nr, U, SU, P, IH, G, UC, GP))
CCDM_GAS_RUN_CLONES(runs_div_u,
                    (const CellRun* R, std::size_t nr, const Vec3* U, const double* const* SU, const double* IH,
                     double* D),
                    (R, nr, U, SU, IH, D))
#undef CCDM_GAS_RUN_CLONES

// The pressure rows' entries of a cell in their CSR order (build_rows): the low neighbours
// along z, y, x, the diagonal, the high neighbours along x, y, z (active axes only; the
// columns in increasing order on a grid numbered x fastest).
template <bool X, bool Y>
struct RowOrder {
  static constexpr bool on[3] = {X, Y, true};
  static constexpr int K = 3 + 2 * (int(X) + int(Y));  // entries per row
  static constexpr int pos_lo(int a) {
    int q = 0;
    for (int b = 2; b > a; --b) q += on[b];
    return q;
  }
  static constexpr int pos_diag = int(X) + int(Y) + 1;
  static constexpr int pos_hi(int a) {
    int q = pos_diag + 1;
    for (int b = 0; b < a; ++b) q += on[b];
    return q;
  }
};
// Eight consecutive owned cells c0 .. c0 + 7 whose rows are packed from k0 on: row c0 + l's
// entries those of RowOrder that it has. Along each active axis a, lane l's low neighbour is the
// cell c + lo[a] (bit l of lo_cell[a]), the inlet (lo_inlet[a]) or none (a wall), its high one
// the cell c + hi[a] (hi_cell[a]), the outlet (hi_out[a]) or none; shape: the group's pattern of
// entries (its RowShape).
struct RowCells8 {
  int c0, k0, shape;
  bool full;  // a cell on both sides of every lane along every active axis
  int lo[3], hi[3];
  unsigned char lo_cell[3], lo_inlet[3], hi_cell[3], hi_out[3];
};
// The interleave of a group's entries (the vectors S[j] of entry j of RowOrder, lane l that of
// row c0 + l) into its rows' consecutive values: output vector o (values k0 + 8 o ..) takes lane
// q from the pair (S[2 pr], S[2 pr + 1]) where bit q of msk[o][pr] is set (pair 0 where none is),
// at lane idx[o][pr][q] of the pair; nout vectors, of the last one the lanes in last.
struct RowShape {
  alignas(64) long long idx[7][4][8];
  unsigned char msk[7][4];
  int nout;
  unsigned char last;
};
#if defined(__x86_64__) && defined(__GNUC__)
// One group of rows_groups_avx512; Full: every lane has a cell on both sides along every active
// axis (the masks all ones: plain operations). Op: the diagonal into DG (compared with the one it
// replaces), no matrix values (the stencil is the operator: op_mode).
template <bool X, bool Y, bool Full, bool Op>
__attribute__((target("avx512f"), always_inline)) inline void rows_group8(
    const RowCells8& g, const RowShape& sh, const double* const* FC, const double* const* FQ, const double* E,
    const double* EO, const double* P, const double* uA, __m512d nvol_dt, bool delta, double* V, double* DG,
    double* RHS, __m512d& g2, __m512d& bb, __mmask8& ch) {
  using O = RowOrder<X, Y>;
  constexpr int K = O::K, NP = (K + 1) / 2;
  const __m512d zero = _mm512_setzero_pd();
  const int c = g.c0;
  __m512d b = _mm512_mul_pd(_mm512_sub_pd(_mm512_loadu_pd(E + c), _mm512_loadu_pd(EO + c)), nvol_dt);
  __m512d gross = _mm512_abs_pd(b), dsum = zero, ap = zero;
  __m512d S[2 * NP];
  S[2 * NP - 1] = zero;  // (K odd: the last pair's second source)
  for (int a = 0; a < 3; ++a) {
    if (!O::on[a]) continue;
    {  // the high face: a cell (an entry) or the outlet (p = 0 half a cell out)
      const __mmask8 hc = Full ? __mmask8(0xff) : __mmask8(g.hi_cell[a]), ho = Full ? 0 : g.hi_out[a], h = hc | ho;
      const __m512d cf = _mm512_maskz_loadu_pd(h, FC[a] + c), q = _mm512_maskz_loadu_pd(h, FQ[a] + c);
      b = _mm512_mask_sub_pd(b, h, b, q);
      gross = _mm512_mask_add_pd(gross, h, gross, _mm512_abs_pd(q));
      dsum = _mm512_mask_add_pd(dsum, hc, dsum, cf);
      if (ho) dsum = _mm512_mask_add_pd(dsum, ho, dsum, _mm512_mul_pd(_mm512_set1_pd(2.0), cf));
      S[O::pos_hi(a)] = _mm512_sub_pd(zero, cf);
      ap = _mm512_mask_add_pd(ap, hc, ap, _mm512_mul_pd(cf, _mm512_maskz_loadu_pd(hc, P + c + g.hi[a])));
    }
    {  // the low face: a cell or the inlet
      const __mmask8 lc = Full ? __mmask8(0xff) : __mmask8(g.lo_cell[a]), li = Full ? 0 : g.lo_inlet[a];
      const int M = c + g.lo[a];
      const __m512d cf = _mm512_maskz_loadu_pd(lc, FC[a] + M), q = _mm512_maskz_loadu_pd(lc, FQ[a] + M);
      b = _mm512_mask_add_pd(b, lc, b, q);
      gross = _mm512_mask_add_pd(gross, lc, gross, _mm512_abs_pd(q));
      dsum = _mm512_mask_add_pd(dsum, lc, dsum, cf);
      S[O::pos_lo(a)] = _mm512_sub_pd(zero, cf);
      ap = _mm512_mask_add_pd(ap, lc, ap, _mm512_mul_pd(cf, _mm512_maskz_loadu_pd(lc, P + M)));
      if (li) {
        const __m512d u = _mm512_set1_pd(uA[a]);
        b = _mm512_mask_add_pd(b, li, b, u);
        gross = _mm512_mask_add_pd(gross, li, gross, _mm512_abs_pd(u));
      }
    }
  }
  S[O::pos_diag] = dsum;
  _mm512_storeu_pd(RHS + c,
                   delta ? _mm512_sub_pd(b, _mm512_sub_pd(_mm512_mul_pd(dsum, _mm512_loadu_pd(P + c)), ap)) : b);
  g2 = _mm512_add_pd(g2, _mm512_mul_pd(gross, gross));
  bb = _mm512_add_pd(bb, _mm512_mul_pd(b, b));
  if constexpr (Op) {
    ch |= _mm512_cmp_pd_mask(dsum, _mm512_loadu_pd(DG + c), _CMP_NEQ_UQ);
    _mm512_storeu_pd(DG + c, dsum);
    (void)sh;
    (void)V;
    return;
  }
  double* v = V + g.k0;
  for (int o = 0; o < sh.nout; ++o) {
    __m512d w = _mm512_permutex2var_pd(S[0], _mm512_load_si512(sh.idx[o][0]), S[1]);
    for (int pr = 1; pr < NP; ++pr)
      w = _mm512_mask_mov_pd(w, sh.msk[o][pr],
                             _mm512_permutex2var_pd(S[2 * pr], _mm512_load_si512(sh.idx[o][pr]), S[2 * pr + 1]));
    const __mmask8 m = o + 1 < sh.nout ? __mmask8(0xff) : __mmask8(sh.last);
    ch |= _mm512_mask_cmp_pd_mask(m, w, _mm512_maskz_loadu_pd(m, v + 8 * o), _CMP_NEQ_UQ);
    _mm512_mask_storeu_pd(v + 8 * o, m, w);
  }
}
// build_rows' cells eight at a time in AVX-512F lanes (its scalar loop's operations on every
// cell, in its order: the same doubles; a term a lane's row does not have is masked off), the
// entries of the eight rows interleaved into their consecutive values by two-source permutes
// (the group's RowShape) and compared with the values they replace (changed); the lanes'
// partial sums of gross^2 and b^2 into g2l / bbl (eight each). uA: the inlet's volume flux
// through a cell's face along each axis (u_in A).
template <bool X, bool Y, bool Op>
__attribute__((target("avx512f"))) void rows_groups_avx512(const RowCells8* G, std::size_t ng, const RowShape* SH,
                                                           const double* const* FC, const double* const* FQ,
                                                           const double* E, const double* EO, const double* P,
                                                           const double* uA, double nvol_dt, bool delta, double* V,
                                                           double* DG, double* RHS, double* g2l, double* bbl,
                                                           bool* changed) {
  const __m512d vnd = _mm512_set1_pd(nvol_dt);
  __m512d g2 = _mm512_setzero_pd(), bb = _mm512_setzero_pd();
  __mmask8 ch = 0;
  for (std::size_t k = 0; k < ng; ++k) {
    const RowCells8& g = G[k];
    if (g.full)
      rows_group8<X, Y, true, Op>(g, SH[g.shape], FC, FQ, E, EO, P, uA, vnd, delta, V, DG, RHS, g2, bb, ch);
    else
      rows_group8<X, Y, false, Op>(g, SH[g.shape], FC, FQ, E, EO, P, uA, vnd, delta, V, DG, RHS, g2, bb, ch);
  }
  _mm512_storeu_pd(g2l, g2);
  _mm512_storeu_pd(bbl, bb);
  *changed = ch != 0;
}
// op_product's groups (op_mode): y = A x of eight rows in lanes from the stencil, the doubles of
// the AIJ product of the values rows_group8 writes (row_mult.cpp: the sum from 0 over the row's
// entries in their order, RowOrder; an entry a lane's row does not have masked off; an
// off-diagonal value is 0 - FC).
template <bool X, bool Y>
__attribute__((target("avx512f"))) void op_groups_avx512(const RowCells8* G, std::size_t ng, const double* const* FC,
                                                         const double* DG, const double* x, double* y) {
  constexpr bool on[3] = {X, Y, true};
  const __m512d zero = _mm512_setzero_pd();
  for (std::size_t k = 0; k < ng; ++k) {
    const RowCells8& g = G[k];
    const int c = g.c0;
    __m512d s = zero;
    for (int a = 2; a >= 0; --a) {  // the low neighbours along z, y, x
      if (!on[a]) continue;
      const __mmask8 lc = g.full ? __mmask8(0xff) : __mmask8(g.lo_cell[a]);
      const int M = c + g.lo[a];
      const __m512d v = _mm512_sub_pd(zero, _mm512_maskz_loadu_pd(lc, FC[a] + M));
      s = _mm512_mask_add_pd(s, lc, s, _mm512_mul_pd(v, _mm512_maskz_loadu_pd(lc, x + M)));
    }
    s = _mm512_add_pd(s, _mm512_mul_pd(_mm512_loadu_pd(DG + c), _mm512_loadu_pd(x + c)));
    for (int a = 0; a < 3; ++a) {  // the high ones along x, y, z
      if (!on[a]) continue;
      const __mmask8 hc = g.full ? __mmask8(0xff) : __mmask8(g.hi_cell[a]);
      const int N = c + g.hi[a];
      const __m512d v = _mm512_sub_pd(zero, _mm512_maskz_loadu_pd(hc, FC[a] + c));
      s = _mm512_mask_add_pd(s, hc, s, _mm512_mul_pd(v, _mm512_maskz_loadu_pd(hc, x + N)));
    }
    _mm512_storeu_pd(y + c, s);
  }
}
// outputs()' cell-centre velocity and pressure gradient of groups of eight cells (lanes8) in
// AVX-512F lanes: the edge cells' operations lane by lane (a wall's velocity +0, the inlet's
// U / eps, the outlet's p = 0 half a cell out, the mean of the one-sided differences that exist),
// a term a lane does not have masked off; SU: u by component (the SoA copy of every local cell).
template <bool X, bool Y>
__attribute__((target("avx512f"))) void fields_groups_avx512(const RowCells8* G, std::size_t ng,
                                                             const double* const* SU, const double* P, const double* E,
                                                             const double* IH, double uin, Vec3 Gd, Vec3* UC,
                                                             Vec3* GP) {
  constexpr bool on[3] = {X, Y, true};
  const __m512d zero = _mm512_setzero_pd(), half = _mm512_set1_pd(0.5), m2 = _mm512_set1_pd(-2.0);
  for (std::size_t k = 0; k < ng; ++k) {
    const RowCells8& g = G[k];
    const int c = g.c0;
    const __m512d pc = _mm512_loadu_pd(P + c);
    V8 u[3] = {V8{}, V8{}, V8{}}, gr[3];
    for (int a = 0; a < 3; ++a) {
      if (!on[a]) {
        gr[a] = V8(_mm512_sub_pd(zero, _mm512_set1_pd(Gd[a])));
        continue;
      }
      const __mmask8 hc = g.hi_cell[a], ho = g.hi_out[a], h = hc | ho, lc = g.lo_cell[a], li = g.lo_inlet[a];
      const int N = c + g.hi[a], M = c + g.lo[a];
      const __m512d uh = _mm512_maskz_loadu_pd(h, SU[a] + c);
      __m512d ul = _mm512_maskz_loadu_pd(lc, SU[a] + M);
      if (li) ul = _mm512_mask_div_pd(ul, li, _mm512_set1_pd(uin), _mm512_loadu_pd(E + c));
      u[a] = V8(_mm512_mul_pd(half, _mm512_add_pd(uh, ul)));
      __m512d sum = _mm512_mask_add_pd(zero, hc, zero, _mm512_sub_pd(_mm512_maskz_loadu_pd(hc, P + N), pc));
      if (ho) sum = _mm512_mask_add_pd(sum, ho, sum, _mm512_mul_pd(m2, pc));
      sum = _mm512_mask_add_pd(sum, lc, sum, _mm512_sub_pd(pc, _mm512_maskz_loadu_pd(lc, P + M)));
      const __m512d f = _mm512_mask_blend_pd(h & lc, _mm512_set1_pd(IH[a]), _mm512_set1_pd(0.5 * IH[a]));
      gr[a] = V8(_mm512_sub_pd(_mm512_mul_pd(sum, f), _mm512_set1_pd(Gd[a])));
    }
    put8(UC, c, u);
    put8(GP, c, gr);
  }
}
#endif
}  // namespace

GasParams GasParams::from_case(const Case& c) {
  CCDM_CHECK(c.gas.has_value(), "GasParams::from_case: the case has no gas block");
  const Gas& g = *c.gas;
  GasParams p;
  p.density = g.density;
  p.viscosity = g.viscosity;
  p.grid.lo = c.domain.lo;
  p.grid.hi = c.domain.hi;
  p.grid.n = g.cells;
  p.formulation = g.formulation;
  p.walls = g.walls;
  for (int a = 0; a < 3; ++a)
    p.periodic[std::size_t(a)] = c.domain.boundaries[std::size_t(a)] == BoundaryKind::periodic;
  p.rtol = g.solver.rtol;
  p.petsc_options = g.solver.petsc_options;
  return p;
}

struct GasSolver::Impl {
  GasParams prm;
  const parallel::CellHalo& halo;
  MPI_Comm comm;
  int nl = 0, no = 0;
  std::array<int, 3> n{};
  std::array<double, 3> h{}, inv_h{}, area{};
  double vol = 0;
  std::array<bool, 3> active{};
  bool model_a = false;
  std::array<std::vector<int>, 6> nb;  // direction d = 2 a + (0 lo, 1 hi)
  // Interior faces of the momentum predictor: the owned high a-face of cell c whose cells c and
  // N, the low neighbour M and, along each other active axis (j = 0, 1 in increasing order),
  // the neighbours of c and N on both sides are all local cells, so no boundary branch applies
  // (M may stand for a wall behind c: see setup).
  struct FaceStencil {
    int c, N, M;
    int cp[2], cm[2], np[2], nm[2];  // +b / -b neighbours of c and of N along other axis j
    // bit 0 / 1: the -b / +b neighbours of c and N along other axis j are the domain's
    // boundary, of kind km / kp (kWall, kInlet, kOutlet), and cm, nm / cp, np are local cells
    // in their place, read only in terms the boundary code's replace (see setup; lagged
    // neighbours only)
    unsigned char bnd[2];
    int km[2], kp[2];
    // the face's front is the outlet: N is c itself (the boundary code's N-side values are c's),
    // no front-face or traction terms (lagged neighbours only; predict_groups8<..., 1>)
    bool outlet;
    // the face's back is the inlet: M is c itself and not read (predict_groups8<..., 2>)
    bool inlet;
  };
  std::array<std::vector<FaceStencil>, 3> fast_faces;
  // The vector kernel's share of fast_faces (groups of 8 faces in a row) and the rest (indices
  // into fast_faces); the step's fields component by component for it (predict()).
  std::array<std::vector<FaceGroup>, 3> face_groups, outlet_groups, inlet_groups;  // (FaceStencil::outlet, inlet)
  std::array<std::vector<int>, 3> rest_faces;
  std::array<std::array<std::vector<double>, 3>, 4> soa;  // U, F, US, S
  // soa_step: this step's predictor took them (the vector kernels); soa_fresh: soa[0] and soa[1]
  // hold the current u and flux (written by correct() and update_flux() next to uf and flux)
  bool soa_step = false, soa_fresh = false;
  // predict_faces<a, true> has set the inactive component a of u** and d to zero (once)
  std::array<bool, 3> inactive_zeroed{false, false, false};
  // the active components of soa[f] (nullptr: inactive, or the SoA copies not kept this step)
  std::array<double*, 3> soa_out(int f) {
    std::array<double*, 3> o{nullptr, nullptr, nullptr};
    if (soa_step)
      for (int k = 0; k < 3; ++k) {
        auto& v = soa[std::size_t(f)][std::size_t(k)];
        if (active[std::size_t(k)] && v.size() == std::size_t(nl)) o[std::size_t(k)] = v.data();
      }
    return o;
  }
  std::array<std::vector<int>, 3> slow_faces;  // the other owned cells (their high a-face)
  // Owned cells whose low and high neighbours along every active axis are local cells (no wall,
  // inlet or outlet next to them): the per-cell loops of correct(), update_flux() and outputs()
  // take them without boundary branches, the other owned cells (edge_cells) the general code.
  std::vector<int> inner_cells, edge_cells;
  // inner_cells as runs of consecutive cells whose neighbours sit at the same offsets (the
  // per-cell kernels above)
  std::vector<CellRun> inner_runs;
  // The same for the kernels that read one side only, with a wall face taken as a lane: hi_runs
  // (the new velocity and flux of each cell's high faces: a wall face's u** and d are +0, so
  // u** - d (p_N - p_c) / h gives +0 with any finite p_N, the offset's cell; also the face
  // voidage, read at a wall face only in products with those zeros) and lo_runs (the mass
  // residual and div u: a low wall face's flux and u are read from the cell at the offset, whose
  // high face on that axis is a wall, +0 there); hi_edge / lo_edge the other owned cells
  // (make_side_runs)
  std::vector<CellRun> hi_runs, lo_runs;
  std::vector<int> hi_edge, lo_edge;
  void make_side_runs(bool hi, std::vector<CellRun>& runs, std::vector<int>& rest);

  // inputs
  std::vector<double> eps, beta;
  std::vector<Vec3> us, src;
  // state
  std::vector<double> eps_old, p;
  std::vector<Vec3> uf;
  std::vector<Vec3> flux;  // volume flux eps u A on the high faces, time level n
  // voidage on the high faces of the local cells during the step, by component (the active ones;
  // an inactive component has none)
  std::array<std::vector<double>, 3> feps;
  // per high face and active axis a: ef A d / h and ef A u** (the pressure rows' coefficient and
  // volume flux); fc_done[a]: predict() wrote those of the faces in face_groups[a] this step (the
  // vector kernel), build_rows computes the others (fc_rest[a], then the ghosts)
  std::array<std::vector<double>, 3> fcoef, fq;
  std::array<bool, 3> fc_done{};
  // d and u** by component (predict_faces, when soa_step): of every owned face of an active
  // axis; the Vec3 dcoef / ustar then hold only the faces the vector kernel did not take (until
  // predict() fills them in for a ghost exchange)
  std::array<std::vector<double>, 3> dsoa, usoa;
  std::array<std::vector<int>, 3> fc_rest;  // owned cells whose high a-face no group holds
  std::vector<int> slot;                    // per owned cell and direction: entry of that neighbour in its row
  std::vector<int> diag_slot;               // per owned cell: entry of the diagonal in its row
  double time = 0, u_in = 0, ramp_from = 0, ramp_to = 0, ramp_t0 = 0;
  double ramp_time = -1;  // of the ramp in progress; < 0: prm.inlet_ramp_time
  bool first_step = true;
  // work
  std::vector<Vec3> ustar, dcoef, adiag, rfix;
  std::vector<double> knb;   // per owned face (c, a): 6 neighbour coefficients
  std::vector<double> divu;  // div u of the local cells at time level n (predict)
  detail::PressureRows mrows;
  std::vector<double> mrhs;
  std::array<std::unique_ptr<detail::PressureSolver>, 3> msolver;
  std::vector<double> xbuf, rhs, mass_res;
  std::vector<double> pack;
  detail::PressureRows rows;
  // Unless slots_unique, build_rows assembles into next_vals and swaps it with rows.val when the
  // values changed (rows.val always holds the values the solver was last given; no copy per step).
  std::vector<double> next_vals;
  bool rows_given = false;
  // every matrix entry build_rows writes is written by one cell and direction only (no merged
  // neighbour columns, no neighbour that is the cell itself): then it writes rows.val in place,
  // comparing each value with the one it replaces (no next_vals, no comparison pass)
  bool slots_unique = false;
  // build_rows' vector kernel: groups of eight consecutive owned cells with packed rows
  // (RowOrder; set up when slots_unique), their patterns of entries, and the owned cells no group
  // holds, in increasing order (find_row_cells)
  std::vector<RowCells8> row_cells;
  std::vector<RowShape> row_shapes;
  std::vector<int> rows_rest;
  // The pressure equation solved for the step's change of p from zero (saves KSP the product
  // of its initial residual: build_rows forms b - A p^n as it makes the rows); not with a
  // singular matrix (no outlet), whose tolerance is relative to the projected right-hand side.
  bool delta_form = false;
  double rhs_norm = 0;    // 2-norm of the pressure right-hand side
  double gross_norm = 0;  // 2-norm over cells of the gross (absolute) volume flux per cell
  std::unique_ptr<detail::PressureSolver> psolver;
  detail::LinearSolverConfig pcfg, mcfg;  // as built, for reset_linear_solvers()
  bool force_matrix = false;              // set the pressure matrix at the next step
  // build_rows writes the matrix values into the pressure solver's own array (one rank,
  // PressureSolver::values_in_place): rows.val is then not kept; sync_rows() copies them back
  // before that solver goes
  double* vals_direct = nullptr;
  void sync_rows() {
    if (op_mode) psolver->end_operator();  // (the values written first)
    op_mode = op_tried = false;
    if (vals_direct) std::copy(vals_direct, vals_direct + rows.val.size(), rows.val.begin());
    vals_direct = nullptr;
  }
  // The pressure matrix kept as its stencil (op_mode: PressureSolver::use_operator, from the
  // second matrix on; one rank, values in place): build_rows writes the diagonal dg of every
  // owned row, the face coefficients fcoef are the predictor's, and the solver's products are
  // formed from them (op_product: the doubles of the AIJ product of the values build_rows would
  // write); the values are written (op_fill) only for a preconditioner set-up. op_ent: every
  // row's entries in their CSR order (rows.ptr), each value's source (a < 0: dg[i], else
  // 0 - fcoef[a][i]) and its column's owned index (op_product takes rows_rest by them, and
  // row_cells' groups in lanes).
  struct OpEntry {
    int a, i, col;
  };
  std::vector<OpEntry> op_ent;
  std::vector<double> dg;
  bool op_mode = false, op_tried = false;
  bool allow_op = matrix_operator_enabled;  // (as the solver is made)
  bool fc_changed = false;                  // a face coefficient changed this step (predictor, build_rows)
  bool setup_operator();
  void op_product(const double* x, double* y) const;
  void op_fill(double* v) const;
  // outputs
  std::vector<Vec3> ucell, gradp;
  // profiling builds: TSC ticks per phase of step() (CCDM_GAS_PHASE_TIMERS)
  static constexpr int kPhases = 10;
  std::array<double, kPhases> phase_sum{};
  unsigned long long phase_t = 0;

  Impl(const GasParams& p_, const parallel::CellHalo& h_, MPI_Comm c) : prm(p_), halo(h_), comm(c) {}

  int nbr(int d, int c) const { return nb[std::size_t(d)][std::size_t(c)]; }
  // One rank and no ghost cells: the ghost exchanges have nothing to move (and no partner).
  bool no_ghosts() const { return halo.size() == 1 && nl == no; }
  double theta(double e) const { return model_a ? e : 1.0; }

  // Velocity on the low a-face of cell c (wall 0; inlet U / eps_c along z).
  double u_lo(int c, int a, double uin, const std::vector<double>& e) const {
    const int M = nbr(2 * a, c);
    if (M >= 0) return uf[std::size_t(M)][a];
    if (M == kInlet) return uin / e[std::size_t(c)];
    return 0.0;
  }
  // Volume flux eps u A through the high / low a-face of cell c at time level n (stored, so
  // ghost cells have it without their own neighbours).
  double flux_hi_old(int c, int a) const { return flux[std::size_t(c)][a]; }
  double flux_lo_old(int c, int a) const {  // inward (along +a) flux through the low face
    const int M = nbr(2 * a, c);
    if (M >= 0) return flux_hi_old(M, a);
    if (M == kInlet) return u_in * area[std::size_t(a)];
    return 0.0;
  }
  double div_u(int c) const {  // div u at a cell centre (time level n velocities)
    double d = 0;
    for (int a = 0; a < 3; ++a) {
      if (!active[std::size_t(a)]) continue;
      d += (uf[std::size_t(c)][a] - u_lo(c, a, u_in, eps_old)) * inv_h[std::size_t(a)];
    }
    return d;
  }

  void setup();
  void exchange_inputs();
  void update_ghost_pair(std::vector<Vec3>& f, std::vector<Vec3>& g);
  void check_inputs();
  bool src_zero = false;  // the source is +0 in every local cell this step (check_inputs)
  // correct(): of every owned cell, the largest |u_a| A_a and u's probe; the largest |mass
  // residual| and its probe (step()'s checks)
  MaxProbe u_check, mr_check;
  // check_inputs took the SoA copy of u_s (soa[2]) of this step with its probe (soa_step)
  bool us_soa_done = false;
  // the SoA copies soa[f][k] of the active components, sized to the local cells (nullptr for the
  // inactive ones)
  std::array<double*, 3> soa_sized(int f) {
    std::array<double*, 3> o{nullptr, nullptr, nullptr};
    for (int k = 0; k < 3; ++k) {
      auto& v = soa[std::size_t(f)][std::size_t(k)];
      if (!active[std::size_t(k)]) {
        v.clear();
        continue;
      }
      v.resize(std::size_t(nl));
      o[std::size_t(k)] = v.data();
    }
    return o;
  }
  void predict(double dt, double uin_new);
  template <int a, bool lagged>
  void predict_faces(double dt, double uin_new);
  bool build_rows(double dt, double uin_new);
  void find_row_cells();
  // The neighbours of owned cells c0 .. c0 + 7 as lanes (RowCells8's offsets and masks along the
  // active axes); false where a lane's neighbour cell is not at the others' offset, or a
  // neighbour is another boundary than a wall, the inlet on the low side or the outlet on the
  // high one.
  bool lanes8(int c0, RowCells8& g) const;
  // outputs()' groups of eight consecutive owned cells (lanes8), and the other owned cells
  void find_field_groups();
  std::vector<RowCells8> field_groups;
  std::vector<int> field_rest;
  void correct(double dt, double uin_new);
  void outputs(double uin_new);
  void update_flux();
  [[noreturn]] void fail_cell(std::int64_t g, const std::string& what) const;
  std::int64_t first_bad_global(bool local_bad, std::int64_t g) const;
};

void GasSolver::Impl::setup() {
  const CellGrid& gr = prm.grid;
  const CellGrid& hg = halo.grid();
  for (int a = 0; a < 3; ++a) {
    CCDM_CHECK(gr.n[std::size_t(a)] == hg.n[std::size_t(a)] && gr.lo[a] == hg.lo[a] && gr.hi[a] == hg.hi[a],
               "GasSolver: the gas grid differs from the halo's partition grid");
    CCDM_CHECK(prm.periodic[std::size_t(a)] == halo.periodic()[std::size_t(a)],
               "GasSolver: periodic axes differ between the gas parameters and the halo");
  }
  CCDM_CHECK(halo.width() >= 1, "GasSolver: the cell halo needs width >= 1");
  CCDM_CHECK(gr.n[2] > 1, "GasSolver: the inlet axis z needs more than one cell");
  CCDM_CHECK(prm.density > 0 && prm.viscosity >= 0, "GasSolver: density must be > 0 and viscosity >= 0");
  n = gr.n;
  const Vec3 sp = gr.spacing();
  for (int a = 0; a < 3; ++a) {
    h[std::size_t(a)] = sp[a];
    inv_h[std::size_t(a)] = 1.0 / sp[a];
    active[std::size_t(a)] = n[std::size_t(a)] > 1;
  }
  area = {h[1] * h[2], h[0] * h[2], h[0] * h[1]};
  vol = h[0] * h[1] * h[2];
  model_a = prm.formulation != Formulation::B;
  nl = halo.n_local();
  no = halo.n_owned();
  for (int d = 0; d < 6; ++d) nb[std::size_t(d)].assign(std::size_t(nl), kMissing);
  for (int c = 0; c < nl; ++c) {
    const auto ijk = gr.ijk(halo.global_of_local(c));
    for (int a = 0; a < 3; ++a) {
      for (int s = 0; s < 2; ++s) {
        auto q = ijk;
        q[std::size_t(a)] += s ? 1 : -1;
        int code = kMissing;
        if (q[std::size_t(a)] < 0 || q[std::size_t(a)] >= n[std::size_t(a)]) {
          if (prm.periodic[std::size_t(a)]) {
            q[std::size_t(a)] = (q[std::size_t(a)] + n[std::size_t(a)]) % n[std::size_t(a)];
          } else if (a == 2) {
            code = s ? kOutlet : kInlet;
          } else {
            code = kWall;
          }
        }
        if (code == kMissing) {
          const int l = halo.local_of_global(gr.index(q[0], q[1], q[2]));
          if (l >= 0) code = l;
        }
        nb[std::size_t(2 * a + s)][std::size_t(c)] = code;
      }
    }
  }
  for (int a = 0; a < 3; ++a) {
    fast_faces[std::size_t(a)].clear();
    slow_faces[std::size_t(a)].clear();
    fc_rest[std::size_t(a)].clear();
    if (!active[std::size_t(a)]) continue;
    for (int c = 0; c < no; ++c) {
      FaceStencil f{};
      f.c = c;
      f.N = nbr(2 * a + 1, c);
      f.M = nbr(2 * a, c);
      // A wall behind the face (lagged neighbours only): M is then the cell across at N's
      // mirrored offset whose high a-face is a wall (u and flux +0 there, as u_lo and the
      // flux of a wall): its terms kn u_M and the back face's flux add +0 where the boundary
      // code adds k 0 (the same doubles)
      if (f.M == kWall && f.N >= 0 && !prm.implicit_momentum && side_runs_enabled) {
        const int t = c - (f.N - c);
        if (t >= 0 && t < nl && nbr(2 * a + 1, t) == kWall) f.M = t;
      }
      const bool subst = !prm.implicit_momentum && side_runs_enabled;
      if (subst && f.N == kOutlet && f.M >= 0) {  // N's values are c's (QN = Q, eN = ec, ...)
        f.N = c;
        f.outlet = true;
      } else if (subst && f.M == kInlet && f.N >= 0) {  // the inlet's terms instead of M's
        f.M = c;
        f.inlet = true;
      }
      bool interior = f.N >= 0 && f.M >= 0;
      const auto local = [&](int t) { return t >= 0 && t < nl; };
      for (int b = 0, j = 0; b < 3 && interior; ++b) {
        if (b == a) continue;
        if (active[std::size_t(b)]) {
          f.cp[j] = nbr(2 * b + 1, c);
          f.cm[j] = nbr(2 * b, c);
          f.np[j] = nbr(2 * b + 1, f.N);
          f.nm[j] = nbr(2 * b, f.N);
          // The domain's boundary along b on one side of both c and N (a wall, the inlet or
          // the outlet; lagged neighbours only): the boundary lanes' terms (conv_edges8,
          // visc_edges8) read local cells in its place, at the mirrored offsets of the other
          // side's neighbours where those are local (the offsets of a row's inner faces),
          // else c and N themselves.
          const auto boundary = [](int code) { return code == kWall || code == kInlet || code == kOutlet; };
          if (subst && boundary(f.cm[j]) && f.nm[j] == f.cm[j]) {
            int t = f.cp[j] >= 0 ? c - (f.cp[j] - c) : c, tn = f.np[j] >= 0 ? f.N - (f.np[j] - f.N) : f.N;
            if (!local(t) || !local(tn)) t = c, tn = f.N;
            f.km[j] = f.cm[j];
            f.cm[j] = t;
            f.nm[j] = tn;
            f.bnd[j] |= 1;
          }
          if (subst && boundary(f.cp[j]) && f.np[j] == f.cp[j]) {
            int t = f.cm[j] >= 0 ? c + (c - f.cm[j]) : c, tn = f.nm[j] >= 0 ? f.N + (f.N - f.nm[j]) : f.N;
            if ((f.bnd[j] & 1) || !local(t) || !local(tn)) t = c, tn = f.N;
            f.kp[j] = f.cp[j];
            f.cp[j] = t;
            f.np[j] = tn;
            f.bnd[j] |= 2;
          }
          interior = f.cp[j] >= 0 && f.cm[j] >= 0 && f.np[j] >= 0 && f.nm[j] >= 0;
        }
        ++j;
      }
      if (interior)
        fast_faces[std::size_t(a)].push_back(f);
      else
        slow_faces[std::size_t(a)].push_back(c);
    }
    // groups of 8 consecutive cells whose stencil offsets agree: the runs of such faces (rows of
    // the grid) cut into groups of 8, the last group of a run shifted back to end with it (its
    // first faces are also in the group before: computed twice, the same doubles); runs
    // shorter than 8 go to the scalar loop
    const auto& ff = fast_faces[std::size_t(a)];
    auto& groups = face_groups[std::size_t(a)];
    auto& ogroups = outlet_groups[std::size_t(a)];
    auto& igroups = inlet_groups[std::size_t(a)];
    auto& rest = rest_faces[std::size_t(a)];
    groups.clear();
    ogroups.clear();
    igroups.clear();
    rest.clear();
    const bool other_active[2] = {active[std::size_t(a == 0 ? 1 : 0)], active[std::size_t(a == 2 ? 1 : 2)]};
    const auto same_offsets = [&](const FaceStencil& f0, const FaceStencil& fk) {
      bool ok =
          fk.N - fk.c == f0.N - f0.c && fk.M - fk.c == f0.M - f0.c && fk.outlet == f0.outlet && fk.inlet == f0.inlet;
      for (int j = 0; j < 2 && ok; ++j)  // the stencil of an inactive axis is not set
        ok = !other_active[j] || (fk.cp[j] - fk.c == f0.cp[j] - f0.c && fk.cm[j] - fk.c == f0.cm[j] - f0.c &&
                                  fk.np[j] - fk.c == f0.np[j] - f0.c && fk.nm[j] - fk.c == f0.nm[j] - f0.c);
      return ok;
    };
    const auto group_at = [&](std::size_t k) {
      const FaceStencil& f0 = ff[k];
      FaceGroup g{};
      g.c0 = f0.c;
      g.dN = f0.N - f0.c;
      g.dM = f0.M - f0.c;
      for (int j = 0; j < 2; ++j) {
        g.dcp[j] = f0.cp[j] - f0.c;
        g.dcm[j] = f0.cm[j] - f0.c;
        g.dnp[j] = f0.np[j] - f0.c;
        g.dnm[j] = f0.nm[j] - f0.c;
        for (int l = 0; l < 8; ++l) {
          const FaceStencil& fl = ff[k + std::size_t(l)];
          const unsigned w = fl.bnd[j];
          g.wm[j] = (unsigned char)(g.wm[j] | ((w & 1u) << l));
          g.wp[j] = (unsigned char)(g.wp[j] | (((w >> 1) & 1u) << l));
          if (w & 1u) g.km[j] = (signed char)fl.km[j];
          if (w & 2u) g.kp[j] = (signed char)fl.kp[j];
        }
      }
      (f0.outlet ? ogroups : f0.inlet ? igroups : groups).push_back(g);
    };
    // (a run's boundary lanes have one kind per edge: the vector kernel's per-group kinds)
    const auto same_kinds = [&](std::size_t s0, std::size_t e) {
      for (int j = 0; j < 2; ++j)
        for (std::size_t k = s0; k < e; ++k) {
          if ((ff[k].bnd[j] & 1) && (ff[e].bnd[j] & 1) && ff[k].km[j] != ff[e].km[j]) return false;
          if ((ff[k].bnd[j] & 2) && (ff[e].bnd[j] & 2) && ff[k].kp[j] != ff[e].kp[j]) return false;
        }
      return true;
    };
    for (std::size_t s0 = 0; s0 < ff.size();) {
      std::size_t e = s0 + 1;
      while (e < ff.size() && ff[e].c == ff[e - 1].c + 1 && same_offsets(ff[s0], ff[e]) && same_kinds(s0, e)) ++e;
      if (e - s0 >= 8) {
        for (std::size_t k = s0; k + 8 <= e; k += 8) group_at(k);
        if ((e - s0) % 8 != 0) group_at(e - 8);
      } else {
        for (std::size_t k = s0; k < e; ++k) rest.push_back(int(k));
      }
      s0 = e;
    }
    // the cells whose high a-face no group holds (build_rows' coefficients for them)
    auto& fr = fc_rest[std::size_t(a)];
    fr = slow_faces[std::size_t(a)];
    for (const int k : rest) fr.push_back(ff[std::size_t(k)].c);
    std::sort(fr.begin(), fr.end());
  }
  inner_cells.clear();
  edge_cells.clear();
  for (int c = 0; c < no; ++c) {
    bool inner = true;
    for (int a = 0; a < 3; ++a)
      inner = inner && (!active[std::size_t(a)] || (nbr(2 * a, c) >= 0 && nbr(2 * a + 1, c) >= 0));
    (inner ? inner_cells : edge_cells).push_back(c);
  }
  inner_runs.clear();
  for (const int c : inner_cells) {
    CellRun r{c, 1, {0, 0, 0}, {0, 0, 0}};
    for (int a = 0; a < 3; ++a)
      if (active[std::size_t(a)]) {
        r.lo[a] = nbr(2 * a, c) - c;
        r.hi[a] = nbr(2 * a + 1, c) - c;
      }
    if (!inner_runs.empty()) {
      CellRun& q = inner_runs.back();
      if (q.c0 + q.n == c && std::equal(q.lo, q.lo + 3, r.lo) && std::equal(q.hi, q.hi + 3, r.hi)) {
        ++q.n;
        continue;
      }
    }
    inner_runs.push_back(r);
  }
  if (prm.implicit_momentum || !side_runs_enabled) {  // (implicit: u** of a wall face from a linear solve)
    hi_runs = inner_runs;
    hi_edge = edge_cells;
  } else {
    make_side_runs(true, hi_runs, hi_edge);
  }
  if (side_runs_enabled) {
    make_side_runs(false, lo_runs, lo_edge);
  } else {
    lo_runs = inner_runs;
    lo_edge = edge_cells;
  }
  eps.assign(std::size_t(nl), 1.0);
  beta.assign(std::size_t(nl), 0.0);
  us.assign(std::size_t(nl), Vec3{});
  src.assign(std::size_t(nl), Vec3{});
  eps_old.assign(std::size_t(nl), 1.0);
  p.assign(std::size_t(nl), 0.0);
  uf.assign(std::size_t(nl), Vec3{});
  flux.assign(std::size_t(nl), Vec3{});
  ustar.assign(std::size_t(nl), Vec3{});
  dcoef.assign(std::size_t(nl), Vec3{});
  if (prm.implicit_momentum) {  // (the implicit momentum solve's arrays: read nowhere else)
    adiag.assign(std::size_t(no), Vec3{});
    rfix.assign(std::size_t(no), Vec3{});
    knb.assign(std::size_t(no) * 18, 0.0);
    mrhs.assign(std::size_t(no), 0.0);
  }
  ucell.assign(std::size_t(nl), Vec3{});
  gradp.assign(std::size_t(nl), Vec3{});
  xbuf.assign(std::size_t(no), 0.0);
  rhs.assign(std::size_t(no), 0.0);
  mass_res.assign(std::size_t(no), 0.0);
  // Pressure-matrix pattern: the diagonal and each existing neighbour cell (merged duplicates),
  // each row's columns in increasing order (the order of PETSc's AIJ rows: on one rank the
  // values go to the matrix as one copy).
  rows = {};
  slot.assign(std::size_t(no) * 6, -1);
  diag_slot.assign(std::size_t(no), -1);
  for (int c = 0; c < no; ++c) {
    const std::int64_t self = halo.packed_of_global(halo.global_of_local(c));
    std::int64_t dcol[6];
    std::int64_t cols[7];
    int nc = 0;
    cols[nc++] = self;
    for (int d = 0; d < 6; ++d) {
      dcol[d] = -1;
      if (!active[std::size_t(d / 2)]) continue;
      const int q = nbr(d, c);
      CCDM_CHECK(q != kMissing, "GasSolver: a neighbour cell is missing from the halo");
      if (q < 0) continue;
      dcol[d] = halo.packed_of_global(halo.global_of_local(q));
      if (std::find(cols, cols + nc, dcol[d]) == cols + nc) cols[nc++] = dcol[d];
    }
    for (int i = 1; i < nc; ++i)  // insertion sort of the few columns
      for (int j = i; j > 0 && cols[j] < cols[j - 1]; --j) std::swap(cols[j], cols[j - 1]);
    const int row_start = int(rows.col.size());
    rows.col.insert(rows.col.end(), cols, cols + nc);
    const auto at = [&](std::int64_t col) { return row_start + int(std::find(cols, cols + nc, col) - cols); };
    diag_slot[std::size_t(c)] = at(self);
    for (int d = 0; d < 6; ++d)
      if (dcol[d] >= 0) slot[std::size_t(c) * 6 + std::size_t(d)] = at(dcol[d]);
    rows.ptr.push_back(int(rows.col.size()));
  }
  rows.val.assign(rows.col.size(), 0.0);
  rows_given = false;
  {
    std::vector<char> hit(rows.col.size(), 0);
    slots_unique = true;
    for (int c = 0; c < no && slots_unique; ++c) {
      hit[std::size_t(diag_slot[std::size_t(c)])] = 1;
      for (int d = 0; d < 6 && slots_unique; ++d) {
        const int sl = slot[std::size_t(c) * 6 + std::size_t(d)];
        if (sl >= 0) slots_unique = hit[std::size_t(sl)]++ == 0;
      }
    }
  }
  find_row_cells();
  find_field_groups();
  detail::LinearSolverConfig pc;
  pc.symmetric = true;
  pc.singular = prm.periodic[2];  // no outlet: p is fixed up to a constant
  delta_form = !prm.periodic[2];
  pc.rtol = prm.rtol;
  pc.atol = prm.atol;
  pc.pc_lag = prm.pc_lag;
  pc.factor_lag = prm.factor_pc_lag;
  pc.factor_cost = prm.factor_pc_cost;
  // The pressure solver first: it inserts gas.solver.petsc_options into the database.
  pcfg = pc;
  psolver = std::make_unique<detail::PressureSolver>(halo, pc, prm.petsc_options);
  if (prm.implicit_momentum) {
    mrows = rows;
    detail::LinearSolverConfig mc;
    mc.symmetric = false;
    mc.prefix = "gas_momentum_";
    mc.rtol = prm.momentum_rtol;
    mc.atol = prm.atol;
    mc.pc_lag = 1;
    mc.check_options = false;  // the pressure solver checks the whole database
    mcfg = mc;
    for (int a = 0; a < 3; ++a)
      if (active[std::size_t(a)]) msolver[std::size_t(a)] = std::make_unique<detail::PressureSolver>(halo, mc, "");
  }
}

// Ghost values of two vector fields in one exchange (nothing to do on one rank without ghosts).
void GasSolver::Impl::update_ghost_pair(std::vector<Vec3>& f, std::vector<Vec3>& g) {
  if (no_ghosts()) return;
  constexpr int k = 6;
  pack.resize(std::size_t(nl) * k);
  for (int c = 0; c < no; ++c)
    for (int a = 0; a < 3; ++a) {
      pack[std::size_t(c) * k + std::size_t(a)] = f[std::size_t(c)][a];
      pack[std::size_t(c) * k + 3 + std::size_t(a)] = g[std::size_t(c)][a];
    }
  halo.update_ghosts(pack.data(), k);
  for (int c = no; c < nl; ++c)
    for (int a = 0; a < 3; ++a) {
      f[std::size_t(c)][a] = pack[std::size_t(c) * k + std::size_t(a)];
      g[std::size_t(c)][a] = pack[std::size_t(c) * k + 3 + std::size_t(a)];
    }
}

void GasSolver::Impl::exchange_inputs() {
  if (no_ghosts()) return;
  const int k = prm.source ? 8 : 5;  // (without a source its ghosts stay +0: nothing to move)
  pack.resize(std::size_t(nl) * std::size_t(k));
  for (int c = 0; c < no; ++c) {
    double* q = &pack[std::size_t(c) * std::size_t(k)];
    q[0] = eps[std::size_t(c)];
    q[1] = beta[std::size_t(c)];
    for (int a = 0; a < 3; ++a) {
      q[2 + a] = us[std::size_t(c)][a];
      if (prm.source) q[5 + a] = src[std::size_t(c)][a];
    }
  }
  halo.update_ghosts(pack.data(), k);
  for (int c = no; c < nl; ++c) {
    const double* q = &pack[std::size_t(c) * std::size_t(k)];
    eps[std::size_t(c)] = q[0];
    beta[std::size_t(c)] = q[1];
    for (int a = 0; a < 3; ++a) {
      us[std::size_t(c)][a] = q[2 + a];
      if (prm.source) src[std::size_t(c)][a] = q[5 + a];
    }
  }
}

namespace {
// Residuals and times in failure messages (std::to_string prints 1e-9 as 0.000000).
std::string sci(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}
}  // namespace

std::int64_t GasSolver::Impl::first_bad_global(bool local_bad, std::int64_t g) const {
  long long v = local_bad ? (long long)g : std::numeric_limits<long long>::max();
  long long all = 0;
  MPI_Allreduce(&v, &all, 1, MPI_LONG_LONG, MPI_MIN, comm);
  return all == std::numeric_limits<long long>::max() ? -1 : std::int64_t(all);
}

void GasSolver::Impl::fail_cell(std::int64_t g, const std::string& what) const {
  const auto ijk = prm.grid.ijk(g);
  throw NumericalError("gas solver: " + what + " in cell " + std::to_string(g) + " (i, j, k) = (" +
                       std::to_string(ijk[0]) + ", " + std::to_string(ijk[1]) + ", " + std::to_string(ijk[2]) +
                       ") at gas time " + sci(time) +
                       " s; likely remedy: a smaller gas step or a check of the voidage/drag input");
}

void GasSolver::Impl::check_inputs() {
  // A branch-free pass first: x - x is 0 for every finite x and NaN otherwise, and the range
  // tests are false for NaN (eps's and beta's are false for +-inf too: they need no probe); only
  // a rank that finds something looks for the first bad cell. The source's pass also tells
  // whether it is zero in every local cell (src_zero: the predictor then reads none of it).
  // Without a source (GasParams::source false) S stays +0 everywhere: nothing to read.
  // With the vector predictor's SoA copies (soa_step) u_s's probe comes with its copy (the
  // ghosts, exchanged already, copied after; the predictor then copies it no more).
  const std::size_t nc = std::size_t(no);
  bool owned_zero = !prm.source;
  double us_probe = 0;
  us_soa_done = soa_step;
  if (soa_step) {
    const auto o = soa_sized(2);
    us_probe = deinterleave3_probe(as_doubles(us.data()), nc, o[0], o[1], o[2]);
    if (nl > no) {
      const auto at_ghosts = [&](double* v) { return v ? v + no : nullptr; };
      deinterleave3(as_doubles(us.data() + no), std::size_t(nl - no), at_ghosts(o[0]), at_ghosts(o[1]),
                    at_ghosts(o[2]));
    }
  } else {
    us_probe = nonfinite_probe(as_doubles(us.data()), 3 * nc);
  }
  const double probe = us_probe + (prm.source ? probe_zero(as_doubles(src.data()), 3 * nc, &owned_zero) : 0.0);
  src_zero = owned_zero;
  for (int c = no; c < nl && src_zero && prm.source; ++c) {  // the ghosts (their owners check them)
    const Vec3& q = src[std::size_t(c)];
    for (int a = 0; a < 3; ++a) src_zero = src_zero && std::signbit(q[a]) == false && q[a] == 0.0;
  }
  // eps in (0, 1], beta in [0, inf)
  const bool in_range = all_in_range<false, true>(eps.data(), nc, 0.0, 1 + 1e-12) &&
                        all_in_range<true, false>(beta.data(), nc, 0.0, std::numeric_limits<double>::infinity());
  std::int64_t bad = -1;
  if (!(probe == 0) || !in_range)
    for (int c = 0; c < no && bad < 0; ++c) {
      const double e = eps[std::size_t(c)], b = beta[std::size_t(c)];
      bool ok = std::isfinite(e) && e > 0 && e <= 1 + 1e-12 && std::isfinite(b) && b >= 0;
      for (int a = 0; a < 3; ++a)
        ok = ok && std::isfinite(us[std::size_t(c)][a]) && std::isfinite(src[std::size_t(c)][a]);
      if (!ok) bad = halo.global_of_local(c);
    }
  const std::int64_t g = first_bad_global(bad >= 0, bad);
  if (g >= 0) fail_cell(g, "invalid input (voidage outside (0, 1], negative beta, or NaN)");
}

// The face equations of component a on every owned cell (a template on the axis, so the
// component selections below are compile-time). The step's constants (rho / dt, 1 / vol, the
// viscous mu / h^2 factors) are formed once, so a face costs one division. With lagged
// neighbours u** follows at once and the coefficients stay local; the implicit path keeps
// a_f, r_f and the k_d for its matrices.
template <int a, bool lagged>
void GasSolver::Impl::predict_faces(double dt, double uin_new) {
  if (!active[std::size_t(a)]) {  // inactive component: u** = 0, d = 0
    // (lagged: written once; nothing else writes an inactive component of u** or d)
    if (lagged && inactive_zeroed[std::size_t(a)]) return;
    if (lagged) inactive_zeroed[std::size_t(a)] = true;
    for (int c = 0; c < no; ++c) {
      dcoef[std::size_t(c)][a] = 0.0;
      if (lagged) {
        ustar[std::size_t(c)][a] = 0.0;
      } else {
        std::fill_n(&knb[(std::size_t(c) * 3 + std::size_t(a)) * 6], 6, 0.0);
        adiag[std::size_t(c)][a] = 1.0;
        rfix[std::size_t(c)][a] = 0.0;
      }
    }
    return;
  }
  const double rho = prm.density, mu = prm.viscosity;
  const double Ga = prm.driving_pressure_gradient[a];
  const double rho_dt = rho / dt;
  const double inv_vol = 1.0 / vol;
  const double conv = 0.5 * rho * inv_vol;  // mass flux per unit volume of half a volume-flux sum
  const double ha = h[std::size_t(a)], inv_ha = 1.0 / ha;
  const double mu_aa = mu / (ha * ha);
  std::array<double, 3> mu_bb{}, mu_ab{};  // mu / hb^2 and mu / (ha hb)
  for (int b = 0; b < 3; ++b) {
    mu_bb[std::size_t(b)] = mu / (h[std::size_t(b)] * h[std::size_t(b)]);
    mu_ab[std::size_t(b)] = mu / (ha * h[std::size_t(b)]);
  }
  const bool no_slip = prm.walls == GasWalls::no_slip;
  // d and u** of the owned faces also component by component (dsoa, usoa) when the step keeps
  // SoA copies: correct() reads those (the vector kernel writes only them)
  double* SD = nullptr;
  double* SUS = nullptr;
  if (lagged && soa_step) {
    dsoa[std::size_t(a)].resize(std::size_t(nl));
    usoa[std::size_t(a)].resize(std::size_t(nl));
    SD = dsoa[std::size_t(a)].data();
    SUS = usoa[std::size_t(a)].data();
  }
  // Faces next to a wall, the inlet, the outlet or the halo's edge: every case handled.
  for (const int c : slow_faces[std::size_t(a)]) {
    double kloc[6] = {0, 0, 0, 0, 0, 0};
    double* kn = lagged ? kloc : &knb[(std::size_t(c) * 3 + std::size_t(a)) * 6];
    if (!lagged) std::fill(kn, kn + 6, 0.0);
    const int N = nbr(2 * a + 1, c);
    if (N == kWall) {  // wall face: u** = 0, d = 0
      dcoef[std::size_t(c)][a] = 0.0;
      if (lagged) {
        ustar[std::size_t(c)][a] = 0.0;
        if (SD) SD[c] = SUS[c] = 0.0;
      } else {
        adiag[std::size_t(c)][a] = 1.0;
        rfix[std::size_t(c)][a] = 0.0;
      }
      continue;
    }
    const bool outlet = N == kOutlet;
    const double uo = uf[std::size_t(c)][a];
    const double ef = feps[std::size_t(a)][std::size_t(c)];
    const double ec = eps[std::size_t(c)], eN = outlet ? ec : eps[std::size_t(N)];
    const double bf = outlet ? beta[std::size_t(c)] : 0.5 * (beta[std::size_t(c)] + beta[std::size_t(N)]);
    const double usf = outlet ? us[std::size_t(c)][a] : 0.5 * (us[std::size_t(c)][a] + us[std::size_t(N)][a]);
    const double sf = src_zero ? 0.0
                      : outlet ? src[std::size_t(c)][a]
                               : 0.5 * (src[std::size_t(c)][a] + src[std::size_t(N)][a]);
    double diag = rho_dt * ef + bf;
    double r = rho_dt * ef * uo + bf * usf + sf + theta(ef) * Ga;
    const int M = nbr(2 * a, c);
    // boundary value of the low face (wall 0, inlet U / eps) when M is not a cell
    const double ulo_bc = M >= 0 ? 0.0 : u_lo(c, a, uin_new, eps);

    // --- convection (upwind, inflow coefficients implicit): through each face of the control
    // volume the mass flux m = rho * (mean of two volume fluxes); inflow (m < 0) adds -m / vol
    // back face (centre of c), outward -a
    {
      const double q = flux_lo_old(c, a) + flux_hi_old(c, a);  // m = -0.5 rho q
      if (q > 0) {
        const double k = conv * q;
        diag += k;
        if (M >= 0)
          kn[2 * a] += k;
        else
          r += k * ulo_bc;
      }
    }
    if (!outlet) {  // front face (centre of N), outward +a; the outlet is zero-gradient
      const double q = flux_hi_old(c, a) + flux_hi_old(N, a);  // m = 0.5 rho q
      if (q < 0) {
        const double k = -conv * q;
        diag += k;
        kn[2 * a + 1] += k;
      }
    }
    for_other_axes<a>([&](auto b_) {
      constexpr int b = decltype(b_)::value;
      if (!active[std::size_t(b)]) return;
      const int Pp = nbr(2 * b + 1, c);
      if (Pp >= 0) {  // +b edge (walls carry no flux; the outlet is zero-gradient)
        const double fN = outlet ? flux_hi_old(c, b) : flux_hi_old(N, b);
        const double q = flux_hi_old(c, b) + fN;  // m = 0.5 rho q
        if (q < 0) {
          const double k = -conv * q;
          diag += k;
          kn[2 * b + 1] += k;
        }
      }
      const int Pm = nbr(2 * b, c);
      if (Pm >= 0) {  // -b edge
        const int Nm = outlet ? Pm : nbr(2 * b, N);
        const double q = flux_hi_old(Pm, b) + (Nm >= 0 ? flux_hi_old(Nm, b) : 0.0);  // m = -0.5 rho q
        if (q > 0) {
          const double k = conv * q;
          diag += k;
          kn[2 * b] += k;
        }
      } else if (Pm == kInlet) {
        diag += rho * u_in * area[std::size_t(b)] * inv_vol;  // inflow with zero tangential velocity
      }
    });

    // --- viscous term div(eps tau)
    if (mu > 0) {
      // normal part along a at the centres of c and N: eps mu d_a u_a implicit (neighbours
      // lagged or implicit), plus the explicit transpose and dilatation parts
      // eps mu d_a u_a - (2/3) eps mu div u.
      const double kc = ec * mu_aa;
      diag += kc;
      if (M >= 0)
        kn[2 * a] += kc;
      else
        r += kc * ulo_bc;
      const double dudx_c = (uo - u_lo(c, a, u_in, eps_old)) * inv_ha;
      double tau_c = ec * mu * (dudx_c - (2.0 / 3.0) * divu[std::size_t(c)]);
      double tau_N = 0;
      if (!outlet) {
        const double uNN = uf[std::size_t(N)][a];  // 0 on a wall
        const double kN = eN * mu_aa;
        diag += kN;
        kn[2 * a + 1] += kN;
        tau_N = eN * mu * ((uNN - uo) * inv_ha - (2.0 / 3.0) * divu[std::size_t(N)]);
      } else {
        tau_c = 0;  // traction-free outlet for the explicit parts
      }
      r += (tau_N - tau_c) * inv_ha;
      // shear along each other active axis b
      for_other_axes<a>([&](auto b_) {
        constexpr int b = decltype(b_)::value;
        if (!active[std::size_t(b)]) return;
        for (int s = 0; s < 2; ++s) {
          const int Q = nbr(2 * b + s, c);  // cell across the edge on side s
          if (Q >= 0) {
            const int QN = outlet ? Q : nbr(2 * b + s, N);
            const double eQ = eps[std::size_t(Q)];
            const double eQN = outlet ? eQ : (QN >= 0 ? eps[std::size_t(QN)] : eQ);
            const double ee = 0.25 * (ec + eN + eQ + eQN);
            const double k = ee * mu_bb[std::size_t(b)];
            diag += k;
            kn[2 * b + s] += k;
            // transpose part eps mu d_a u_b at the edge (explicit): u_b on the b-faces between
            // (c, Q) and (N, QN); zero-gradient across the outlet
            if (!outlet) {
              const int fc = s ? c : Q, fN = s ? N : QN;
              const double ubN = fN >= 0 ? uf[std::size_t(fN)][b] : 0.0;
              const double ubc = uf[std::size_t(fc)][b];
              const double t = ee * mu_ab[std::size_t(b)] * (ubN - ubc);
              r += s ? t : -t;
            }
          } else if (Q == kInlet || (Q == kWall && no_slip)) {
            // no-slip wall or distributor: ghost u = -u, shear 2 eps mu u / h
            diag += (ec + eN) * mu_bb[std::size_t(b)];
          }
          // free-slip wall or outlet: no shear
        }
      });
    }
    const double inv_diag = 1.0 / diag;
    dcoef[std::size_t(c)][a] = theta(ef) * inv_diag;
    if (!lagged) {
      adiag[std::size_t(c)][a] = diag;
      rfix[std::size_t(c)][a] = r;
    } else {  // lagged neighbours: u** at once
      // k_d > 0 only towards a neighbour cell (along an active axis), in the order d = 0..5
      auto lag = [&](auto d_) {
        constexpr int d = decltype(d_)::value;
        if (active[std::size_t(d / 2)] && kn[d] != 0.0) r += kn[d] * uf[std::size_t(nbr(d, c))][a];
      };
      lag(std::integral_constant<int, 0>{});
      lag(std::integral_constant<int, 1>{});
      lag(std::integral_constant<int, 2>{});
      lag(std::integral_constant<int, 3>{});
      lag(std::integral_constant<int, 4>{});
      lag(std::integral_constant<int, 5>{});
      ustar[std::size_t(c)][a] = r * inv_diag;
      if (SD) {
        SD[c] = dcoef[std::size_t(c)][a];
        SUS[c] = ustar[std::size_t(c)][a];
      }
    }
  }

  // Interior faces: the same terms in the same order as above with every neighbour a cell, so
  // the boundary branches drop out and the neighbours come from one stencil record per face
  // (the results are bitwise those of the loop above). B0 / B1: the other axes are active.
  const auto interior = [&]<bool B0, bool B1>() {
    // the step's constants as locals: through the closure's references they would be reloaded
    // after every store to the output arrays (which could alias them)
    const double k_rho_dt = rho_dt, k_conv = conv, k_mu = mu, k_mu_aa = mu_aa, k_inv_ha = inv_ha, k_Ga = Ga;
    const std::array<double, 3> k_mu_bb = mu_bb, k_mu_ab = mu_ab;
    std::array<double, 3> k_cin{};  // inflow through an inlet edge along b, as the boundary code's
    for (int b = 0; b < 3; ++b) k_cin[std::size_t(b)] = rho * u_in * area[std::size_t(b)] * inv_vol;
    const bool k_model_a = model_a, viscous = mu > 0, k_no_slip = no_slip;
    const auto th = [k_model_a](double x) { return k_model_a ? x : 1.0; };
    const double* e = eps.data();
    const double* bt = beta.data();
    const double* dv = divu.data();
    const Vec3* U = uf.data();
    const Vec3* F = flux.data();
    const Vec3* US = us.data();
    const Vec3* S = src.data();
    const double* FE = feps[std::size_t(a)].data();  // (component a)
    Vec3* D = dcoef.data();
    Vec3* UST = ustar.data();
    const std::vector<FaceStencil>& faces = fast_faces[std::size_t(a)];
    const bool vec = lagged && predict_avx512 &&
                     !(face_groups[std::size_t(a)].empty() && outlet_groups[std::size_t(a)].empty() &&
                       inlet_groups[std::size_t(a)].empty());
    if (vec) {
      PredictData P{};
      P.e = e;
      P.bt = bt;
      P.dv = dv;
      for (int k = 0; k < 3; ++k) {
        P.U[k] = soa[0][std::size_t(k)].data();
        P.F[k] = soa[1][std::size_t(k)].data();
        P.US[k] = soa[2][std::size_t(k)].data();
        P.S[k] = src_zero ? nullptr : soa[3][std::size_t(k)].data();
        P.FE[k] = feps[std::size_t(k)].data();
        P.mu_bb[k] = k_mu_bb[std::size_t(k)];
        P.mu_ab[k] = k_mu_ab[std::size_t(k)];
        P.cin[k] = k_cin[std::size_t(k)];
      }
      P.SD = SD;
      P.SUST = SUS;
      fcoef[std::size_t(a)].resize(std::size_t(nl));
      fq[std::size_t(a)].resize(std::size_t(nl));
      P.FC = fcoef[std::size_t(a)].data();
      P.FQ = fq[std::size_t(a)].data();
      P.fc_changed = &fc_changed;
      P.area = area[std::size_t(a)];
      P.rho_dt = k_rho_dt;
      P.conv = k_conv;
      P.mu = k_mu;
      P.mu_aa = k_mu_aa;
      P.inv_ha = k_inv_ha;
      P.Ga = k_Ga;
      P.no_slip = k_no_slip;
      P.eo = eps_old.data();
      P.u_in = u_in;
      P.uin_new = uin_new;
      P.fin = u_in * area[std::size_t(a)];
      const auto run = [&]<int Kind>(const std::vector<FaceGroup>& groups) {
        if (groups.empty()) return;
        if (viscous && k_model_a)
          predict_groups8<a, B0, B1, true, true, Kind>(groups, P);
        else if (viscous)
          predict_groups8<a, B0, B1, true, false, Kind>(groups, P);
        else if (k_model_a)
          predict_groups8<a, B0, B1, false, true, Kind>(groups, P);
        else
          predict_groups8<a, B0, B1, false, false, Kind>(groups, P);
      };
      run.template operator()<0>(face_groups[std::size_t(a)]);
      run.template operator()<1>(outlet_groups[std::size_t(a)]);
      run.template operator()<2>(inlet_groups[std::size_t(a)]);
      fc_done[std::size_t(a)] = true;
    }
    const std::size_t n_scalar = vec ? rest_faces[std::size_t(a)].size() : faces.size();
    for (std::size_t fi = 0; fi < n_scalar; ++fi) {
      const FaceStencil& f = faces[vec ? std::size_t(rest_faces[std::size_t(a)][fi]) : fi];
      const int c = f.c, N = f.N, M = f.M;
      double kloc[6] = {0, 0, 0, 0, 0, 0};
      double* kn = lagged ? kloc : &knb[(std::size_t(c) * 3 + std::size_t(a)) * 6];
      if (!lagged) std::fill(kn, kn + 6, 0.0);
      const double uo = U[c][a];
      const double ef = FE[c];
      const double ec = e[c], eN = e[N];
      const double bf = 0.5 * (bt[c] + bt[N]);
      const double usf = 0.5 * (US[c][a] + US[N][a]);
      const double sf = src_zero ? 0.0 : 0.5 * (S[c][a] + S[N][a]);
      double diag = k_rho_dt * ef + bf;
      double r = k_rho_dt * ef * uo + bf * usf + sf + th(ef) * k_Ga;
      // the inlet behind (f.inlet): the boundary code's terms with its velocity U / eps
      const double ulo_bc = f.inlet ? uin_new / ec : 0.0;
      {  // convection, back face
        const double q = (f.inlet ? u_in * area[std::size_t(a)] : F[M][a]) + F[c][a];
        if (q > 0) {
          const double k = k_conv * q;
          diag += k;
          if (f.inlet)
            r += k * ulo_bc;
          else
            kn[2 * a] += k;
        }
      }
      if (!f.outlet) {  // front face (the outlet: zero gradient, none)
        const double q = F[c][a] + F[N][a];
        if (q < 0) {
          const double k = -k_conv * q;
          diag += k;
          kn[2 * a + 1] += k;
        }
      }
      for_other_axes<a>([&](auto b_) {
        constexpr int b = decltype(b_)::value;
        constexpr int j = b < a ? b : b - 1;
        if constexpr (j == 0 ? B0 : B1) {
          // (the domain's boundary: the boundary code's terms, as the vector kernel's boundary lanes)
          if (!(f.bnd[j] & 2)) {  // +b edge
            const double q = F[c][b] + F[N][b];
            if (q < 0) {
              const double k = -k_conv * q;
              diag += k;
              kn[2 * b + 1] += k;
            }
          }
          if (!(f.bnd[j] & 1)) {  // -b edge
            const double q = F[f.cm[j]][b] + F[f.nm[j]][b];
            if (q > 0) {
              const double k = k_conv * q;
              diag += k;
              kn[2 * b] += k;
            }
          } else if (f.km[j] == kInlet) {
            diag += k_cin[std::size_t(b)];
          }
        }
      });
      if (viscous) {
        const double kc = ec * k_mu_aa;
        diag += kc;
        if (f.inlet)
          r += kc * ulo_bc;
        else
          kn[2 * a] += kc;
        const double dudx_c = (uo - (f.inlet ? u_in / eps_old[std::size_t(c)] : U[M][a])) * k_inv_ha;
        const double tau_c = ec * k_mu * (dudx_c - (2.0 / 3.0) * dv[c]);
        if (f.outlet) {  // traction-free outlet, as the boundary code: (0 - 0) / h
          (void)tau_c;
          r += (0.0 - 0.0) * k_inv_ha;
        } else {
          const double uNN = U[N][a];
          const double kN = eN * k_mu_aa;
          diag += kN;
          kn[2 * a + 1] += kN;
          const double tau_N = eN * k_mu * ((uNN - uo) * k_inv_ha - (2.0 / 3.0) * dv[N]);
          r += (tau_N - tau_c) * k_inv_ha;
        }
        for_other_axes<a>([&](auto b_) {
          constexpr int b = decltype(b_)::value;
          constexpr int j = b < a ? b : b - 1;
          if constexpr (j == 0 ? B0 : B1) {
            // (the domain's boundary: the boundary code's terms, as the vector kernel's boundary lanes)
            {  // s = 0: the -b edge
              const int Q = f.cm[j], QN = f.nm[j];
              if (f.bnd[j] & 1) {
                if (f.km[j] == kInlet || (f.km[j] == kWall && k_no_slip)) diag += (ec + eN) * k_mu_bb[std::size_t(b)];
              } else {
                const double ee = 0.25 * (ec + eN + e[Q] + e[QN]);
                const double k = ee * k_mu_bb[std::size_t(b)];
                diag += k;
                kn[2 * b] += k;
                if (!f.outlet) r -= ee * k_mu_ab[std::size_t(b)] * (U[QN][b] - U[Q][b]);
              }
            }
            {  // s = 1: the +b edge
              const int Q = f.cp[j], QN = f.np[j];
              if (f.bnd[j] & 2) {
                if (f.kp[j] == kInlet || (f.kp[j] == kWall && k_no_slip)) diag += (ec + eN) * k_mu_bb[std::size_t(b)];
              } else {
                const double ee = 0.25 * (ec + eN + e[Q] + e[QN]);
                const double k = ee * k_mu_bb[std::size_t(b)];
                diag += k;
                kn[2 * b + 1] += k;
                if (!f.outlet) r += ee * k_mu_ab[std::size_t(b)] * (U[N][b] - U[c][b]);
              }
            }
          }
        });
      }
      const double inv_diag = 1.0 / diag;
      D[c][a] = th(ef) * inv_diag;
      if (!lagged) {
        adiag[std::size_t(c)][a] = diag;
        rfix[std::size_t(c)][a] = r;
      } else {  // the neighbours in the order d = 0..5, as above (k_d = 0 adds nothing)
        for_other_axes<a>([&](auto b_) {
          constexpr int b = decltype(b_)::value;
          constexpr int j = b < a ? b : b - 1;
          if constexpr (b < a && (j == 0 ? B0 : B1)) {
            r += kn[2 * b] * U[f.cm[j]][a];
            r += kn[2 * b + 1] * U[f.cp[j]][a];
          }
        });
        if (!f.inlet) r += kn[2 * a] * U[M][a];
        if (!f.outlet) r += kn[2 * a + 1] * U[N][a];
        for_other_axes<a>([&](auto b_) {
          constexpr int b = decltype(b_)::value;
          constexpr int j = b < a ? b : b - 1;
          if constexpr (b > a && (j == 0 ? B0 : B1)) {
            r += kn[2 * b] * U[f.cm[j]][a];
            r += kn[2 * b + 1] * U[f.cp[j]][a];
          }
        });
        UST[c][a] = r * inv_diag;
        if (SD) {
          SD[c] = D[c][a];
          SUS[c] = UST[c][a];
        }
      }
    }
  };
  constexpr int b0 = a == 0 ? 1 : 0, b1 = a == 2 ? 1 : 2;  // the other axes, increasing
  with_flags(active[std::size_t(b0)], active[std::size_t(b1)], interior);
}

// Momentum predictor on every owned high face: u** (velocity without the new pressure gradient)
// and d = theta / a_f, so that u^{n+1} = u** - d grad p^{n+1}. Each face equation reads
//   a_f u_f = r_f + sum_d k_d u_{nb(d)},
// with the neighbour faces (same component, 6 directions) lagged at time level n (default) or
// implicit (implicit_momentum: one linear solve per component, incremental in p).
void GasSolver::Impl::predict(double dt, double uin_new) {
  const double mu = prm.viscosity;
  if (soa_step) {  // (soa_step: set by step(), from the same conditions)
    // the vector kernel's fields component by component (the active components; u and the flux
    // already, if the last correct() wrote them so)
    const Vec3* src3[4] = {uf.data(), flux.data(), us.data(), src.data()};
    for (int f = soa_fresh ? 2 : 0; f < 4; ++f) {
      if (f == 3 && src_zero) continue;  // (the kernel reads no source)
      if (f == 2 && us_soa_done) continue;
      const auto o = soa_sized(f);
      deinterleave3(as_doubles(src3[f]), std::size_t(nl), o[0], o[1], o[2]);
    }
  }
  // div u of every local cell once (each face needs it at both of its cells)
  if (mu > 0) {
    divu.resize(std::size_t(nl));
    // lo_runs' cells: div_u's terms with the low face a cell's or a wall's (read from the cell
    // at the run's offset, whose high face there is a wall: u = +0, u_lo's value; the same
    // operations; u's SoA copy where the step keeps one); the rest as is
    std::vector<double>& D = divu;
    const double IH[3] = {inv_h[0], inv_h[1], inv_h[2]};
    const auto SU = soa_out(0);
    const double* const SUc[3] = {SU[0], SU[1], SU[2]};
    with_active_xy(active[0], active[1], [&]<bool X, bool Y>() {
      runs_div_u<X, Y>(lo_runs.data(), lo_runs.size(), uf.data(), SUc, IH, D.data());
    });
    for (const int c : lo_edge) D[std::size_t(c)] = div_u(c);
    for (int c = no; c < nl; ++c) D[std::size_t(c)] = div_u(c);
  }
  if (prm.implicit_momentum) {
    predict_faces<0, false>(dt, uin_new);
    predict_faces<1, false>(dt, uin_new);
    predict_faces<2, false>(dt, uin_new);
  } else {
    predict_faces<0, true>(dt, uin_new);
    predict_faces<1, true>(dt, uin_new);
    predict_faces<2, true>(dt, uin_new);
  }

  if (prm.implicit_momentum) {
    // SIMPLEC: d = theta / (a_f - sum k), the row sum of the implicit operator, so that the
    // incremental pressure correction is consistent with the implicit neighbours (with d =
    // theta / a_f the pressure would be amplified at steps beyond the viscous time h^2 rho / mu).
    for (int c = 0; c < no; ++c)
      for (int a = 0; a < 3; ++a) {
        if (dcoef[std::size_t(c)][a] == 0.0) continue;
        const double* kn = &knb[(std::size_t(c) * 3 + std::size_t(a)) * 6];
        double ks = 0;
        for (int d = 0; d < 6; ++d) {
          const int q = nbr(d, c);
          if (q >= 0 && nbr(2 * a + 1, q) != kWall) ks += kn[d];
        }
        dcoef[std::size_t(c)][a] *= adiag[std::size_t(c)][a] / (adiag[std::size_t(c)][a] - ks);
      }
    // a_f u* - sum k u*_nb = r_f - theta_f grad p^n, then u** = u* + d grad p^n.
    for (int a = 0; a < 3; ++a) {
      if (!active[std::size_t(a)]) continue;
      auto& rw = mrows;
      std::fill(rw.val.begin(), rw.val.end(), 0.0);
      for (int c = 0; c < no; ++c) {
        const double* kn = &knb[(std::size_t(c) * 3 + std::size_t(a)) * 6];
        rw.val[std::size_t(diag_slot[std::size_t(c)])] = adiag[std::size_t(c)][a];
        for (int d = 0; d < 6; ++d)
          if (kn[d] != 0.0) rw.val[std::size_t(slot[std::size_t(c) * 6 + std::size_t(d)])] -= kn[d];
        const int N = nbr(2 * a + 1, c);
        const double gp = N >= 0 ? (p[std::size_t(N)] - p[std::size_t(c)]) / h[std::size_t(a)]
                                 : (N == kOutlet ? -2.0 * p[std::size_t(c)] / h[std::size_t(a)] : 0.0);
        const double th = dcoef[std::size_t(c)][a] == 0.0 ? 0.0 : theta(feps[std::size_t(a)][std::size_t(c)]);
        mrhs[std::size_t(c)] = rfix[std::size_t(c)][a] - th * gp;
        xbuf[std::size_t(c)] = uf[std::size_t(c)][a];
      }
      msolver[std::size_t(a)]->set_matrix(rw);
      const auto res = msolver[std::size_t(a)]->solve(mrhs.data(), xbuf.data());
      if (res.reason < 0 || !std::isfinite(res.residual_norm)) {
        const std::int64_t g = first_bad_global(halo.n_owned() > 0, halo.n_owned() > 0 ? halo.global_of_local(0) : 0);
        fail_cell(g < 0 ? 0 : g, "implicit momentum solve (component " + std::to_string(a) + ") diverged (KSP reason " +
                                     std::to_string(res.reason) + ", residual norm " + sci(res.residual_norm) + ")");
      }
      for (int c = 0; c < no; ++c) {
        const int N = nbr(2 * a + 1, c);
        const double gp = N >= 0 ? (p[std::size_t(N)] - p[std::size_t(c)]) / h[std::size_t(a)]
                                 : (N == kOutlet ? -2.0 * p[std::size_t(c)] / h[std::size_t(a)] : 0.0);
        ustar[std::size_t(c)][a] = xbuf[std::size_t(c)] + dcoef[std::size_t(c)][a] * gp;
      }
    }
  }
  // Ghost copies of u** and d for the rows of the pressure equation (from the Vec3 arrays: the
  // vector kernel's faces put there first).
  if (soa_step && !prm.implicit_momentum && !no_ghosts())
    for (int a = 0; a < 3; ++a) {
      if (!active[std::size_t(a)] || dsoa[std::size_t(a)].size() != std::size_t(nl)) continue;
      for (int c = 0; c < no; ++c) {
        dcoef[std::size_t(c)][a] = dsoa[std::size_t(a)][std::size_t(c)];
        ustar[std::size_t(c)][a] = usoa[std::size_t(a)][std::size_t(c)];
      }
    }
  update_ghost_pair(ustar, dcoef);
}

// Runs of consecutive owned cells at fixed neighbour offsets for a kernel reading the high (hi)
// or the low side of each cell along the active axes: each such neighbour a local cell at the
// run's offset, or a wall; a wall lane reads the cell at the run's offset instead (a local
// cell; on the low side one whose high face on that axis is a wall: its stored u and flux are
// +0, what the boundary code takes for a low wall). The
// run's offsets come from its first cells' neighbours (a run of high walls only: offset 0).
void GasSolver::Impl::make_side_runs(bool hi, std::vector<CellRun>& runs, std::vector<int>& rest) {
  runs.clear();
  rest.clear();
  // 1: a cell at offset o; 0: a wall; -1: neither (an inlet, an outlet, a cell not in the halo)
  const auto side = [&](int c, int a, int& o) {
    const int q = nbr(hi ? 2 * a + 1 : 2 * a, c);
    if (q >= 0) {
      o = q - c;
      return 1;
    }
    return q == kWall ? 0 : -1;
  };
  const auto fits = [&](int c, const int* off) {
    for (int a = 0; a < 3; ++a) {
      if (!active[std::size_t(a)]) continue;
      int o = 0;
      const int k = side(c, a, o);
      if (k < 0 || (k == 1 && o != off[a])) return false;
      if (k == 0) {
        const int t = c + off[a];
        if (t < 0 || t >= nl || (!hi && nbr(2 * a + 1, t) != kWall)) return false;
      }
    }
    return true;
  };
  for (int c = 0; c < no;) {
    int off[3] = {0, 0, 0};
    bool ok = true;
    for (int a = 0; a < 3 && ok; ++a) {
      if (!active[std::size_t(a)]) continue;
      bool found = false;
      for (int t = c; t < std::min(no, c + 64) && !found; ++t) {
        int o = 0;
        if (side(t, a, o) == 1) {
          off[a] = o;
          found = true;
        }
      }
      ok = found || hi;
    }
    if (!ok || !fits(c, off)) {
      rest.push_back(c++);
      continue;
    }
    int e = c + 1;
    while (e < no && fits(e, off)) ++e;
    CellRun r{c, e - c, {0, 0, 0}, {0, 0, 0}};
    for (int a = 0; a < 3; ++a) (hi ? r.hi : r.lo)[a] = off[a];
    runs.push_back(r);
    c = e;
  }
}

bool GasSolver::Impl::lanes8(int c0, RowCells8& g) const {
  g.c0 = c0;
  // lane l's neighbour q on one side, as the boundary code takes it: a cell (at the group's
  // offset off; bit l of cell), that side's open boundary kind (the inlet below, the outlet
  // above; bit l of bnd) or a wall; false for anything else
  const auto side = [](int q, int c, int l, int open, bool& has, int& off, unsigned char& cell, unsigned char& bnd) {
    if (q >= 0) {
      if (has && c + off != q) return false;
      has = true;
      off = q - c;
      cell = static_cast<unsigned char>(cell | (1u << l));
    } else if (q == open) {
      bnd = static_cast<unsigned char>(bnd | (1u << l));
    } else if (q != kWall) {
      return false;
    }
    return true;
  };
  for (int a = 0; a < 3; ++a) {
    if (!active[std::size_t(a)]) continue;
    bool has_lo = false, has_hi = false;
    for (int l = 0; l < 8; ++l) {
      const int c = c0 + l;
      const int M = nb[std::size_t(2 * a)][std::size_t(c)], N = nb[std::size_t(2 * a + 1)][std::size_t(c)];
      if (!side(M, c, l, kInlet, has_lo, g.lo[a], g.lo_cell[a], g.lo_inlet[a]) ||
          !side(N, c, l, kOutlet, has_hi, g.hi[a], g.hi_cell[a], g.hi_out[a]))
        return false;
    }
  }
  return true;
}

void GasSolver::Impl::find_field_groups() {
  field_groups.clear();
  field_rest.clear();
  for (int c0 = 0; c0 + 8 <= no; c0 += 8) {
    RowCells8 g{};
    if (lanes8(c0, g))
      field_groups.push_back(g);
    else
      for (int c = c0; c < c0 + 8; ++c) field_rest.push_back(c);
  }
  for (int c = no - no % 8; c < no; ++c) field_rest.push_back(c);
}

// The owned cells in groups of eight consecutive ones (c0 = 0, 8, ..) whose neighbours are, lane
// by lane, a boundary or the cell at one offset per axis and side (a grid numbered x fastest on
// one rank, a rank's slab of it where its local numbering keeps that order), their rows packed
// in RowOrder; the interleave of each distinct pattern of entries in row_shapes. Every other
// owned cell (a neighbour elsewhere, the last no % 8) in rows_rest, in increasing order.
void GasSolver::Impl::find_row_cells() {
  row_cells.clear();
  row_shapes.clear();
  rows_rest.clear();
  if (slots_unique)
    with_active_xy(active[0], active[1], [&]<bool X, bool Y>() {
      using O = RowOrder<X, Y>;
      const auto same = [](const RowShape& x, const RowShape& y) {
        return std::memcmp(x.idx, y.idx, sizeof x.idx) == 0 && std::memcmp(x.msk, y.msk, sizeof x.msk) == 0 &&
               x.nout == y.nout && x.last == y.last;
      };
      const auto group_at = [&](int c0) {
        RowCells8 g{};
        if (!lanes8(c0, g)) return false;
        g.k0 = rows.ptr[std::size_t(c0)];
        bool present[8][7] = {};  // lane l has entry j of RowOrder
        for (int l = 0; l < 8; ++l) {
          const int c = c0 + l;
          for (int a = 0; a < 3; ++a) {
            if (!O::on[a]) continue;
            present[l][O::pos_lo(a)] = (g.lo_cell[a] >> l) & 1u;
            present[l][O::pos_hi(a)] = (g.hi_cell[a] >> l) & 1u;
          }
          present[l][O::pos_diag] = true;
          // the row's entries at consecutive slots from its start, in RowOrder
          int k = rows.ptr[std::size_t(c)];
          for (int j = 0; j < O::K; ++j) {
            if (!present[l][j]) continue;
            int want = -1;
            if (j == O::pos_diag) want = diag_slot[std::size_t(c)];
            for (int a = 0; a < 3; ++a) {
              if (!O::on[a]) continue;
              if (j == O::pos_lo(a)) want = slot[std::size_t(c) * 6 + std::size_t(2 * a)];
              if (j == O::pos_hi(a)) want = slot[std::size_t(c) * 6 + std::size_t(2 * a + 1)];
            }
            if (want != k++) return false;
          }
          if (rows.ptr[std::size_t(c) + 1] != k) return false;
        }
        // the interleave: stream position s = 8 o + q takes the next entry in row order
        RowShape sh{};
        int s = 0;
        for (int l = 0; l < 8; ++l)
          for (int j = 0; j < O::K; ++j) {
            if (!present[l][j]) continue;
            const int o = s / 8, q = s % 8, pr = j / 2;
            sh.idx[o][pr][q] = l + 8 * (j % 2);
            if (pr > 0) sh.msk[o][pr] = static_cast<unsigned char>(sh.msk[o][pr] | (1u << q));
            ++s;
          }
        sh.nout = (s + 7) / 8;
        sh.last = static_cast<unsigned char>(s % 8 == 0 ? 0xff : (1u << (s % 8)) - 1);
        std::size_t id = 0;
        while (id < row_shapes.size() && !same(row_shapes[id], sh)) ++id;
        if (id == row_shapes.size()) row_shapes.push_back(sh);
        g.shape = int(id);
        g.full = true;
        for (int a = 0; a < 3; ++a)
          if (O::on[a]) g.full = g.full && g.lo_cell[a] == 0xff && g.hi_cell[a] == 0xff;
        row_cells.push_back(g);
        return true;
      };
      for (int c0 = 0; c0 + 8 <= no; c0 += 8)
        if (!group_at(c0))
          for (int c = c0; c < c0 + 8; ++c) rows_rest.push_back(c);
      for (int c = no - no % 8; c < no; ++c) rows_rest.push_back(c);
    });
  else
    for (int c = 0; c < no; ++c) rows_rest.push_back(c);
}

// Continuity of every owned cell: sum_f c_f (p_P - p_nb) + c_out p_P = b_P. Returns whether any
// matrix value changed (collective).
bool GasSolver::Impl::build_rows(double dt, double uin_new) {
  // Each face once (its two cells read the same numbers): the coefficient ef A d / h and the
  // volume flux ef A u** of the high faces of every local cell (active axes only: no other
  // entry is read); the predictor's vector kernel wrote those of its faces (fc_done).
  for (int a = 0; a < 3; ++a) {
    if (!active[std::size_t(a)]) continue;
    fcoef[std::size_t(a)].resize(std::size_t(nl));
    fq[std::size_t(a)].resize(std::size_t(nl));
  }
  const bool in_place = slots_unique;
  if (!in_place) next_vals.assign(rows.val.size(), 0.0);
  if (in_place && !vals_direct) vals_direct = psolver->values_in_place();
  if (vals_direct && !op_tried) {  // the stencil as the operator from the second matrix on
    op_tried = true;
    op_mode = setup_operator();
  }
  double gross2 = 0, b2 = 0;
  bool changed = !rows_given;
  bool fch = false;  // (a face coefficient build_rows writes changed)
  // The axes' activity compile-time (X, Y, Z; InPlace: slots_unique; Op: op_mode, the diagonal
  // into dg and no matrix values), the arrays as local pointers.
  const auto assemble = [&]<bool X, bool Y, bool Z, bool InPlace, bool Op>() {
    constexpr bool act[3] = {X, Y, Z};
    const double* FE[3] = {feps[0].data(), feps[1].data(), feps[2].data()};
    const Vec3* D = dcoef.data();
    const Vec3* UST = ustar.data();
    double* FC[3] = {fcoef[0].data(), fcoef[1].data(), fcoef[2].data()};
    double* FQ[3] = {fq[0].data(), fq[1].data(), fq[2].data()};
    const double A3[3] = {area[0], area[1], area[2]}, IH3[3] = {inv_h[0], inv_h[1], inv_h[2]};
    const double k_vol = vol;
    if (fc_done[0] || fc_done[1] || fc_done[2]) {
      // the faces the predictor's kernel did not take, axis by axis (the same IEEE operations)
      const auto face = [&](int c, int a) {
        const double efA = FE[a][c] * A3[a];
        const double num = efA * D[c][a];
        FQ[a][c] = efA * UST[c][a];
        const double fc = num * IH3[a];
        fch |= FC[a][c] != fc;
        FC[a][c] = fc;
      };
      for (int a = 0; a < 3; ++a) {
        if (!act[a]) continue;
        if (fc_done[std::size_t(a)]) {
          for (const int c : fc_rest[std::size_t(a)]) face(c, a);
          for (int c = no; c < nl; ++c) face(c, a);
        } else {
          for (int c = 0; c < nl; ++c) face(c, a);
        }
      }
    } else {
      for (int c = 0; c < nl; ++c) {
        double num[3];
        for (int a = 0; a < 3; ++a) {
          if (!act[a]) continue;
          const double efA = FE[a][c] * A3[a];
          num[a] = efA * D[c][a];
          FQ[a][c] = efA * UST[c][a];
        }
        for (int a = 0; a < 3; ++a)
          if (act[a]) {
            const double fc = num[a] * IH3[a];
            fch |= FC[a][c] != fc;
            FC[a][c] = fc;
          }
      }
    }
    fc_done = {};
    const int* NB[6] = {nb[0].data(), nb[1].data(), nb[2].data(), nb[3].data(), nb[4].data(), nb[5].data()};
    const int* SL = slot.data();
    const int* DS = diag_slot.data();
    const double* E = eps.data();
    const double* EO = eps_old.data();
    // in place: into the solver's own array where it has one (rows.val then lags: sync_rows)
    double* const V = InPlace ? (vals_direct ? vals_direct : rows.val.data()) : next_vals.data();
    double* const DG = dg.data();
    bool ch = false;
    // entry s of the row takes -cf: into zeros (0 - cf, the value of next_vals' -=), or in place
    const auto put_off = [&](int sl, double cf) {
      if constexpr (Op) {
        (void)sl;
        (void)cf;
      } else if constexpr (InPlace) {
        const double v = 0.0 - cf;
        ch |= V[sl] != v;
        V[sl] = v;
      } else {
        V[sl] -= cf;
      }
    };
    double* RHS = rhs.data();
    const double* P = p.data();
    const bool delta = delta_form;
    const double nvol_dt = -k_vol / dt;  // the voidage term's factor (one division per step)
    double g2 = 0, bb = 0;
    const auto row = [&](int c) {
      const int* sl = SL + std::size_t(c) * 6;
      double b = (E[c] - EO[c]) * nvol_dt;
      double gross = std::abs(b);  // sum of the absolute volume fluxes of the cell
      double dsum = 0;
      double ap = 0;  // sum of cf p over the neighbour cells (the row's product with p^n)
      for (int a = 0; a < 3; ++a) {
        if (!act[a]) continue;
        const double Aa = A3[a];
        const int N = NB[2 * a + 1][c];
        if (N >= 0 || N == kOutlet) {
          const double cf = FC[a][c];
          const double q = FQ[a][c];
          b -= q;
          gross += std::abs(q);
          if (N >= 0) {
            dsum += cf;
            put_off(sl[2 * a + 1], cf);
            ap += cf * P[N];
          } else {
            dsum += 2.0 * cf;
          }
        }
        const int M = NB[2 * a][c];
        if (M >= 0) {
          const double cf = FC[a][M];
          const double q = FQ[a][M];
          b += q;
          gross += std::abs(q);
          dsum += cf;
          put_off(sl[2 * a], cf);
          ap += cf * P[M];
        } else if (M == kInlet) {
          b += uin_new * Aa;
          gross += std::abs(uin_new * Aa);
        }
      }
      if constexpr (Op) {
        ch |= DG[c] != dsum;
        DG[c] = dsum;
      } else {
        if constexpr (InPlace) ch |= V[DS[c]] != dsum;
        V[DS[c]] = dsum;
      }
      RHS[c] = delta ? b - (dsum * P[c] - ap) : b;
      g2 += gross * gross;
      bb += b * b;
    };
#if defined(__x86_64__) && defined(__GNUC__)
    if (InPlace && predict_avx512 && !row_cells.empty()) {
      // the groups in lanes, then the other cells in order; the sums of squares add the lanes'
      // partial sums to the other cells' (the norms move at round-off against the scalar loop)
      alignas(64) double g2l[8], bbl[8];
      bool chv = false;
      const double uA[3] = {uin_new * A3[0], uin_new * A3[1], uin_new * A3[2]};
      rows_groups_avx512<X, Y, Op>(row_cells.data(), row_cells.size(), row_shapes.data(), FC, FQ, E, EO, P, uA, nvol_dt,
                                   delta, V, DG, RHS, g2l, bbl, &chv);
      ch |= chv;
      for (const int c : rows_rest) row(c);
      for (int k = 0; k < 8; ++k) {
        g2 += g2l[k];
        bb += bbl[k];
      }
    } else
#endif
    {
      for (int c = 0; c < no; ++c) row(c);
    }
    gross2 = g2;
    b2 = bb;
    changed |= ch;
    if constexpr (Op) changed |= fch || fc_changed;  // the off-diagonal values are the coefficients
  };
  // z is always active (setup: the inlet axis has more than one cell)
  with_active_xy(active[0], active[1], [&]<bool X, bool Y>() {
    if (in_place && op_mode)
      assemble.template operator()<X, Y, true, true, true>();
    else if (in_place)
      assemble.template operator()<X, Y, true, true, false>();
    else
      assemble.template operator()<X, Y, true, false, false>();
  });
  fc_changed = false;
  if (!in_place) changed |= next_vals != rows.val;
  double loc[3] = {changed ? 1.0 : 0.0, gross2, b2}, glob[3];
  MPI_Allreduce(loc, glob, 3, MPI_DOUBLE, MPI_SUM, comm);
  gross_norm = std::sqrt(glob[1]);
  rhs_norm = std::sqrt(glob[2]);
  const bool any = glob[0] > 0;
  if (any && !in_place) rows.val.swap(next_vals);
  if (any) rows_given = true;
  return any;
}

// op_mode's set-up (see op_ent): every entry's source from the slots, each group's rows checked to
// be those op_groups_avx512 forms (its lanes' entries in RowOrder, the columns at the group's
// offsets), then the pressure solver asked to take the operator. The diagonal starts as the one
// last written (the change test of the next rows against it).
bool GasSolver::Impl::setup_operator() {
  if (!allow_op || !slots_unique || !vals_direct || halo.size() != 1) return false;
  const std::int64_t lo = halo.packed_offset(halo.rank());
  const std::size_t nnz = rows.col.size();
  std::vector<OpEntry> ent(nnz, OpEntry{-2, 0, 0});
  for (int c = 0; c < no; ++c) {
    ent[std::size_t(diag_slot[std::size_t(c)])] = OpEntry{-1, c, 0};
    for (int d = 0; d < 6; ++d) {
      const int sl = slot[std::size_t(c) * 6 + std::size_t(d)];
      if (sl < 0) continue;
      // the high face: the cell's own coefficient; the low one: its low neighbour's
      const int i = d % 2 ? c : nb[std::size_t(d)][std::size_t(c)];
      if (i < 0) return false;
      ent[std::size_t(sl)] = OpEntry{d / 2, i, 0};
    }
  }
  for (std::size_t k = 0; k < nnz; ++k) {
    const std::int64_t col = rows.col[k] - lo;
    if (ent[k].a == -2 || col < 0 || col >= no) return false;
    ent[k].col = int(col);
  }
  bool lanes_ok = true;
  with_active_xy(active[0], active[1], [&]<bool X, bool Y>() {
    using O = RowOrder<X, Y>;
    for (const RowCells8& g : row_cells)
      for (int l = 0; l < 8 && lanes_ok; ++l) {
        const int c = g.c0 + l;
        int k = rows.ptr[std::size_t(c)];
        const int end = rows.ptr[std::size_t(c) + 1];
        const auto next = [&](int a, int i, int col) {
          if (k >= end) return false;
          const OpEntry& e = ent[std::size_t(k++)];
          return e.a == a && e.i == i && e.col == col;
        };
        for (int a = 2; a >= 0 && lanes_ok; --a)
          if (O::on[a] && (g.full || ((g.lo_cell[a] >> l) & 1u))) lanes_ok = next(a, c + g.lo[a], c + g.lo[a]);
        lanes_ok = lanes_ok && next(-1, c, c);
        for (int a = 0; a < 3 && lanes_ok; ++a)
          if (O::on[a] && (g.full || ((g.hi_cell[a] >> l) & 1u))) lanes_ok = next(a, c, c + g.hi[a]);
        lanes_ok = lanes_ok && k == end;
      }
  });
  if (!lanes_ok) return false;
  op_ent = std::move(ent);
  dg.resize(std::size_t(no));
  for (int c = 0; c < no; ++c) dg[std::size_t(c)] = vals_direct[diag_slot[std::size_t(c)]];
  detail::PressureSolver::MatrixOperator op;
  op.ctx = this;
  op.product = [](void* ctx, const double* x, double* y) { static_cast<const Impl*>(ctx)->op_product(x, y); };
  op.fill = [](void* ctx, double* v) { static_cast<const Impl*>(ctx)->op_fill(v); };
  if (psolver->use_operator(op)) return true;
  op_ent.clear();
  dg.clear();
  return false;
}

// y = A x from the stencil (op_mode): row_cells' groups in lanes where build_rows takes them so,
// every other row by its entries (the same doubles either way: those of the AIJ product).
void GasSolver::Impl::op_product(const double* x, double* y) const {
  const double* const FC[3] = {fcoef[0].data(), fcoef[1].data(), fcoef[2].data()};
  const double* const DG = dg.data();
  const OpEntry* const E = op_ent.data();
  const int* const ptr = rows.ptr.data();
  const auto row = [&](int c) {
    double sum = 0.0;
    for (int k = ptr[c]; k < ptr[c + 1]; ++k) {
      const OpEntry& e = E[k];
      const double v = e.a < 0 ? DG[e.i] : 0.0 - FC[e.a][e.i];
      sum += v * x[e.col];
    }
    y[c] = sum;
  };
#if defined(__x86_64__) && defined(__GNUC__)
  if (predict_avx512 && !row_cells.empty()) {
    with_active_xy(active[0], active[1],
                   [&]<bool X, bool Y>() { op_groups_avx512<X, Y>(row_cells.data(), row_cells.size(), FC, DG, x, y); });
    for (const int c : rows_rest) row(c);
    return;
  }
#endif
  for (int c = 0; c < no; ++c) row(c);
}

// The matrix values build_rows would have written (op_mode), in the order of rows.val.
void GasSolver::Impl::op_fill(double* v) const {
  for (std::size_t k = 0; k < op_ent.size(); ++k) {
    const OpEntry& e = op_ent[k];
    v[k] = e.a < 0 ? dg[std::size_t(e.i)] : 0.0 - fcoef[std::size_t(e.a)][std::size_t(e.i)];
  }
}

void GasSolver::Impl::correct(double dt, double uin_new) {
  // p^{n+1} on ghosts, then u^{n+1} = u** - d grad p on the owned faces, then their ghosts.
  // (The step's checks of u and of the mass residual come with their values: u_check, mr_check.)
  u_check = mr_check = MaxProbe{};
  halo.update_ghosts(p.data(), 1);
  const int* NB[6] = {nb[0].data(), nb[1].data(), nb[2].data(), nb[3].data(), nb[4].data(), nb[5].data()};
  const bool act[3] = {active[0], active[1], active[2]};
  const double IH[3] = {inv_h[0], inv_h[1], inv_h[2]};
  {
    const double* P = p.data();
    const Vec3* UST = ustar.data();
    const Vec3* D = dcoef.data();
    Vec3* U = uf.data();
    const auto SO = soa_out(0);  // the SoA copy of u for the next predictor, when it takes one
    // d and u** by component where this step's predictor kept them (every owned face)
    const double* SD[3] = {nullptr, nullptr, nullptr};
    const double* SUS[3] = {nullptr, nullptr, nullptr};
    if (soa_step && !prm.implicit_momentum)
      for (int a = 0; a < 3; ++a)
        if (act[a] && dsoa[std::size_t(a)].size() == std::size_t(nl)) {
          SD[a] = dsoa[std::size_t(a)].data();
          SUS[a] = usoa[std::size_t(a)].data();
        }
    // the fluxes of hi_runs' cells at once (update_flux takes hi_edge)
    const double A3[3] = {area[0], area[1], area[2]};
    const auto SOF = soa_out(1);
    const double* const FE[3] = {feps[0].data(), feps[1].data(), feps[2].data()};
    with_active_xy(act[0], act[1], [&]<bool X, bool Y>() {  // a cell or a wall on every high side
      runs_correct_u<X, Y>(hi_runs.data(), hi_runs.size(), P, UST, D, SUS, SD, IH, U, SO.data(), FE, A3, flux.data(),
                           SOF.data(), &u_check);
    });
    for (const int c : hi_edge) {
      for (int a = 0; a < 3; ++a) {
        const int N = NB[2 * a + 1][c];
        if (!act[a] || N == kWall) {
          U[c][a] = 0;
          continue;
        }
        const double pN = N >= 0 ? P[N] : -P[c];
        const double ua = SUS[a] ? SUS[a][c] : UST[c][a], da = SD[a] ? SD[a][c] : D[c][a];
        U[c][a] = ua - da * (pN - P[c]) * IH[a];
        u_check.add(U[c][a], A3[a]);
      }
      put1_soa(SO.data(), c, U[c]);
    }
  }
  update_flux();
  update_ghost_pair(uf, flux);  // u and flux in one exchange
  {                             // their ghosts' SoA copies; then both are current for the next predictor
    const auto SU = soa_out(0), SF = soa_out(1);
    for (int c = no; c < nl; ++c) {
      put1_soa(SU.data(), c, uf[std::size_t(c)]);
      put1_soa(SF.data(), c, flux[std::size_t(c)]);
    }
    soa_fresh = soa_step;
  }
  // Discrete continuity residual of every owned cell with the new volume fluxes (eps_f u A of
  // each face, the fluxes the next step's convection takes; 0 through a wall).
  const double* E = eps.data();
  const double* EO = eps_old.data();
  const Vec3* FL = flux.data();
  double* MR = mass_res.data();
  const double vol_dt = vol / dt;  // the voidage term's factor (build_rows' with the other sign)
  const auto SF = soa_out(1);      // (this step's: written above)
  const double* const SFc[3] = {SF[0], SF[1], SF[2]};
  with_active_xy(act[0], act[1], [&]<bool X, bool Y>() {  // the same terms in the same order as below
    runs_mass_res<X, Y>(lo_runs.data(), lo_runs.size(), E, EO, FL, SFc, vol_dt, MR, &mr_check);
  });
  for (const int c : lo_edge) {
    double r = (E[c] - EO[c]) * vol_dt;
    for (int a = 0; a < 3; ++a) {
      if (!act[a]) continue;
      const int N = NB[2 * a + 1][c];
      if (N >= 0 || N == kOutlet) r += FL[c][a];
      const int M = NB[2 * a][c];
      if (M >= 0)
        r -= FL[M][a];
      else if (M == kInlet)
        r -= uin_new * area[std::size_t(a)];
    }
    MR[c] = r;
    mr_check.add(r, 1.0);
  }
}

// Volume fluxes eps^{n+1} u^{n+1} A of the owned high faces (with the step's face eps): the mass
// fluxes of the next step's convection. Here those of hi_edge; correct()'s kernel wrote
// hi_runs' with their velocities.
void GasSolver::Impl::update_flux() {
  const int* NB[3] = {nb[1].data(), nb[3].data(), nb[5].data()};
  const bool act[3] = {active[0], active[1], active[2]};
  const double A3[3] = {area[0], area[1], area[2]};
  const double* const FE[3] = {feps[0].data(), feps[1].data(), feps[2].data()};
  const Vec3* U = uf.data();
  Vec3* FL = flux.data();
  soa_fresh = false;           // (correct() makes it true again)
  const auto SO = soa_out(1);  // the SoA copy of the flux for the next predictor
  for (const int c : hi_edge) {
    for (int a = 0; a < 3; ++a) {
      const int N = NB[a][c];
      FL[c][a] = (act[a] && (N >= 0 || N == kOutlet)) ? FE[a][c] * U[c][a] * A3[a] : 0.0;
    }
    put1_soa(SO.data(), c, FL[c]);
  }
}

void GasSolver::Impl::outputs(double uin_new) {
  const Vec3 G = prm.driving_pressure_gradient;
  const int* NB[6] = {nb[0].data(), nb[1].data(), nb[2].data(), nb[3].data(), nb[4].data(), nb[5].data()};
  const bool act[3] = {active[0], active[1], active[2]};
  const double IH[3] = {inv_h[0], inv_h[1], inv_h[2]};
  const double* P = p.data();
  const double* E = eps.data();
  const Vec3* U = uf.data();
  Vec3* UC = ucell.data();
  Vec3* GP = gradp.data();
  // u's SoA copy where the last correct() wrote one (ghosts included)
  const auto SU = soa_fresh ? soa_out(0) : std::array<double*, 3>{nullptr, nullptr, nullptr};
  const double* const SUc[3] = {SU[0], SU[1], SU[2]};
  bool have_soa = true;  // every active component's SoA copy (none unless soa_fresh)
  for (int a = 0; a < 3; ++a) have_soa = have_soa && (!act[a] || SUc[a]);
  const std::vector<int>* rest = &edge_cells;
#if defined(__x86_64__) && defined(__GNUC__)
  if (predict_avx512 && have_soa && !field_groups.empty()) {  // every owned cell in lanes
    with_active_xy(act[0], act[1], [&]<bool X, bool Y>() {
      fields_groups_avx512<X, Y>(field_groups.data(), field_groups.size(), SUc, P, E, IH, uin_new, G, UC, GP);
    });
    rest = &field_rest;
  } else
#endif
  {
    with_active_xy(act[0], act[1], [&]<bool X, bool Y>() {  // both neighbours cells along every active axis: as below
      runs_cell_fields<X, Y>(inner_runs.data(), inner_runs.size(), U, SUc, P, IH, G, UC, GP);
    });
  }
  for (const int c : *rest) {
    Vec3 u{}, g{};
    for (int a = 0; a < 3; ++a) {
      if (!act[a]) continue;
      const int N = NB[2 * a + 1][c], M = NB[2 * a][c];
      const double uh = (N >= 0 || N == kOutlet) ? U[c][a] : 0.0;
      // velocity on the low face (wall 0; inlet U / eps_c along z), as u_lo()
      const double ul = M >= 0 ? U[M][a] : (M == kInlet ? uin_new / E[c] : 0.0);
      u[a] = 0.5 * (uh + ul);
      // mean of the one-sided differences that exist (the outlet: p = 0 half a cell out)
      double sum = 0;
      int cnt = 0;
      if (N >= 0) {
        sum += P[N] - P[c];
        ++cnt;
      } else if (N == kOutlet) {
        sum += -2.0 * P[c];
        ++cnt;
      }
      if (M >= 0) {
        sum += P[c] - P[M];
        ++cnt;
      }
      g[a] = sum * (cnt == 2 ? 0.5 * IH[a] : IH[a]);
    }
    UC[c] = u;
    GP[c] = g - G;
  }
  update_ghost_pair(ucell, gradp);
}

// ---------------------------------------------------------------------------------------------

GasSolver::GasSolver(const GasParams& params, const parallel::CellHalo& halo, MPI_Comm comm)
    : impl_(std::make_unique<Impl>(params, halo, comm)) {
  int cmp = MPI_UNEQUAL;
  MPI_Comm_compare(comm, halo.comm(), &cmp);
  CCDM_CHECK(cmp == MPI_IDENT || cmp == MPI_CONGRUENT, "GasSolver: comm must be the halo's communicator");
  impl_->setup();
}

GasSolver::~GasSolver() = default;

const GasParams& GasSolver::params() const { return impl_->prm; }
const parallel::CellHalo& GasSolver::halo() const { return impl_->halo; }
std::vector<double>& GasSolver::voidage() { return impl_->eps; }
std::vector<double>& GasSolver::beta() { return impl_->beta; }
std::vector<Vec3>& GasSolver::particle_velocity() { return impl_->us; }
std::vector<Vec3>& GasSolver::source() {
  if (!impl_->prm.source) throw Error(ExitCode::other, "GasSolver::source: this solver was made without a source");
  return impl_->src;
}
const std::vector<Vec3>& GasSolver::cell_velocity() const { return impl_->ucell; }
const std::vector<double>& GasSolver::pressure() const { return impl_->p; }
const std::vector<Vec3>& GasSolver::pressure_gradient() const { return impl_->gradp; }
const std::vector<Vec3>& GasSolver::face_velocity() const { return impl_->uf; }
double GasSolver::inlet_velocity() const { return impl_->u_in; }
double GasSolver::time() const { return impl_->time; }
const std::vector<double>& GasSolver::mass_residual() const { return impl_->mass_res; }

GasStepStats GasSolver::step(double dt, double inlet_velocity, double ramp_time) {
  auto& m = *impl_;
  CCDM_PHASE_START(m);
  CCDM_CHECK(dt > 0 && std::isfinite(dt), "GasSolver::step: dt must be > 0");
  CCDM_CHECK(std::isfinite(inlet_velocity), "GasSolver::step: inlet velocity must be finite");
  m.soa_step = !m.prm.implicit_momentum && predict_avx512 &&
               (!m.face_groups[0].empty() || !m.face_groups[1].empty() || !m.face_groups[2].empty());
  m.exchange_inputs();
  m.check_inputs();
  if (m.first_step) {
    // Start from rest with the current voidage (no spurious d(eps)/dt source).
    std::copy(m.eps.begin(), m.eps.end(), m.eps_old.begin());
    m.first_step = false;
  }
  // Inlet ramp.
  if (inlet_velocity != m.ramp_to) {
    m.ramp_from = m.u_in;
    m.ramp_to = inlet_velocity;
    m.ramp_t0 = m.time;
    m.ramp_time = ramp_time;
  }
  const double ramp = m.ramp_time >= 0 ? m.ramp_time : m.prm.inlet_ramp_time;
  const double t_new = m.time + dt;
  double uin_new = m.ramp_to;
  if (m.prm.periodic[2])
    uin_new = 0;
  else if (ramp > 0)
    uin_new = m.ramp_from + (m.ramp_to - m.ramp_from) * std::min(1.0, (t_new - m.ramp_t0) / ramp);

  // The face voidage of the step (every equation below uses the same values; the outlet takes
  // the sign of the velocity at the start of the step).
  CCDM_PHASE(m, 0);
  {
    const int* NB[3] = {m.nb[1].data(), m.nb[3].data(), m.nb[5].data()};
    const double* E = m.eps.data();
    const Vec3* U = m.uf.data();
    double* FE[3] = {nullptr, nullptr, nullptr};  // by component, the active ones
    for (int a = 0; a < 3; ++a) {
      auto& v = m.feps[std::size_t(a)];
      if (m.active[std::size_t(a)]) {
        v.resize(std::size_t(m.nl));
        FE[a] = v.data();
      } else {
        v.clear();
      }
    }
    // the mean of the two cells; outlet backflow takes eps = 1
    const auto face = [&](int c) {
      for (int a = 0; a < 3; ++a) {
        if (!FE[a]) continue;
        const int N = NB[a][c];
        FE[a][c] = N >= 0 ? 0.5 * (E[c] + E[N]) : (N == kOutlet && U[c][a] < 0 ? 1.0 : E[c]);
      }
    };
    // hi_runs' cells eight at a time: a wall face's lane takes the mean with the cell at the
    // run's offset instead of E[c] (a value read nowhere but in products with the wall face's +0
    // u, u** and d: its flux and the rows' coefficients stay +0)
    with_active_xy(m.active[0], m.active[1],
                   [&]<bool X, bool Y>() { runs_feps<X, Y>(m.hi_runs.data(), m.hi_runs.size(), E, FE); });
    for (const int c : m.hi_edge) face(c);
    for (int c = m.no; c < m.nl; ++c) face(c);
  }
  CCDM_PHASE(m, 1);
  m.predict(dt, uin_new);
  CCDM_PHASE(m, 2);
  GasStepStats st;
  st.matrix_rebuilt = m.build_rows(dt, uin_new);
  CCDM_PHASE(m, 3);
  if (st.matrix_rebuilt || m.force_matrix) {
    if (m.op_mode)
      m.psolver->operator_changed();
    else if (m.vals_direct)
      m.psolver->values_written();
    else
      m.psolver->set_matrix(m.rows);
  }
  m.force_matrix = false;
  CCDM_PHASE(m, 4);
  // The change of the pressure over the step (delta form: A dp = b - A p^n, from dp = 0), or the
  // pressure itself from p^n. Mass-balance tolerance relative to the throughput:
  // ||r|| <= rtol max(||b||, ||gross flux||), r the residual of A p = b either way.
  // (the delta form solves from zero: the KSP sets x = 0 itself, and does not read xbuf)
  if (!m.delta_form) std::copy(m.p.begin(), m.p.begin() + m.no, m.xbuf.begin());
  const auto res = m.psolver->solve(m.rhs.data(), m.xbuf.data(), m.prm.rtol * m.gross_norm,
                                    m.prm.periodic[2] ? -1.0 : m.rhs_norm, m.delta_form);
  CCDM_PHASE(m, 5);
  st.ksp_iterations = res.iterations;
  st.ksp_reason = res.reason;
  st.residual_norm = res.residual_norm;
  st.rhs_norm = res.rhs_norm;
  st.tolerance = res.tolerance;
  st.converged = res.reason > 0;
  if (!st.converged || !std::isfinite(res.residual_norm)) {
    // Name the cell with the largest residual (the owner of that packed row reports it).
    const auto& halo = m.halo;
    std::int64_t g = -1;
    const std::int64_t lo = halo.packed_offset(halo.rank());
    if (res.worst_packed_row >= lo && res.worst_packed_row < halo.packed_offset(halo.rank() + 1))
      g = halo.global_of_local(int(res.worst_packed_row - lo));
    g = m.first_bad_global(g >= 0, g);
    m.fail_cell(g < 0 ? 0 : g, "pressure solve diverged (KSP reason " + std::to_string(res.reason) + " after " +
                                   std::to_string(res.iterations) + " iterations, residual norm " +
                                   sci(res.residual_norm) + ", largest cell residual " + sci(res.worst_residual) +
                                   " m^3/s)");
  }
  // p += dp with the new p's probe for the checks below (the delta form), or p itself
  const double p_probe = m.delta_form ? add_probe(m.xbuf.data(), m.p.data(), std::size_t(m.no)) : 0.0;
  if (!m.delta_form) std::copy(m.xbuf.begin(), m.xbuf.end(), m.p.begin());
  CCDM_PHASE(m, 6);
  m.correct(dt, uin_new);
  CCDM_PHASE(m, 7);
  // NaN guard on the new state and the mass-balance diagnostics, in one reduction; the first
  // bad cell is carried as -(global index) under MPI_MAX.
  double loc[3] = {0, 0, -std::numeric_limits<double>::infinity()};
  {
    // A branch-free pass first (x - x is 0 for every finite x, NaN otherwise; the maxima of
    // finite values do not depend on the order); a rank with a non-finite value looks again.
    // correct() took u's and the mass residual's maxima and probes as it wrote them, the delta
    // form's p += dp the new p's probe.
    const double* P = m.p.data();
    const double* MR = m.mass_res.data();
    const Vec3* U = m.uf.data();
    const std::size_t n = std::size_t(m.no);
    loc[0] = m.mr_check.max;
    loc[1] = m.u_check.max;
    const double probe = (m.delta_form ? p_probe : nonfinite_probe(P, n)) + m.mr_check.probe + m.u_check.probe;
    if (!(probe == 0)) {
      loc[0] = loc[1] = 0;
      for (int c = 0; c < m.no; ++c) {
        const Vec3& u = U[c];
        if (loc[2] == -std::numeric_limits<double>::infinity() &&
            (!std::isfinite(P[c]) || !std::isfinite(u.x) || !std::isfinite(u.y) || !std::isfinite(u.z) ||
             !std::isfinite(MR[c])))
          loc[2] = -double(m.halo.global_of_local(c));
        loc[0] = std::max(loc[0], std::abs(MR[c]));
        for (int a = 0; a < 3; ++a) loc[1] = std::max(loc[1], std::abs(u[a]) * m.area[std::size_t(a)]);
      }
    }
  }
  double glob[3];
  MPI_Allreduce(loc, glob, 3, MPI_DOUBLE, MPI_MAX, m.comm);
  if (glob[2] > -std::numeric_limits<double>::infinity())
    m.fail_cell(std::int64_t(-glob[2]), "non-finite gas velocity or pressure");
  m.time = t_new;
  m.u_in = uin_new;
  CCDM_PHASE(m, 8);
  m.outputs(uin_new);
  st.max_mass_residual = glob[0];
  const double ref = std::max(std::abs(uin_new) * m.area[2], glob[1]);
  st.relative_mass_residual = ref > 0 ? glob[0] / ref : glob[0];
  st.inlet_velocity = uin_new;
  std::copy(m.eps.begin(), m.eps.end(), m.eps_old.begin());
  CCDM_PHASE(m, 9);
  return st;
}

std::vector<std::pair<const char*, double>> detail::phase_ticks(const GasSolver& g) {
  std::vector<std::pair<const char*, double>> t;
#ifdef CCDM_GAS_PHASE_TIMERS
  static constexpr const char* names[GasSolver::Impl::kPhases] = {
      "inputs", "face voidage", "predictor",  "matrix rows", "set_matrix",
      "KSP",    "p update",     "correction", "checks",      "cell fields"};
  for (int k = 0; k < GasSolver::Impl::kPhases; ++k) t.emplace_back(names[k], g.impl_->phase_sum[std::size_t(k)]);
#else
  (void)g;
#endif
  return t;
}

bool detail::set_matrix_operator(bool enabled) {
  matrix_operator_enabled = enabled;
  return matrix_operator_enabled;
}

bool detail::matrix_operator_used(const GasSolver& g) { return g.impl_->op_mode; }

bool detail::set_side_runs(bool enabled) {
  side_runs_enabled = enabled;
  return side_runs_enabled;
}

bool detail::set_predict_lanes(bool vector) {
  predict_avx512 = vector && cpu_avx512;
  return predict_avx512;
}

double GasSolver::pressure_drop() const {
  const auto& m = *impl_;
  double loc[4] = {0, 0, 0, 0};
  for (int c = 0; c < m.no; ++c) {
    const int k = m.prm.grid.ijk(m.halo.global_of_local(c))[2];
    if (k == 0) {
      loc[0] += m.p[std::size_t(c)];
      loc[1] += 1;
    }
    if (k == m.n[2] - 1) {
      loc[2] += m.p[std::size_t(c)];
      loc[3] += 1;
    }
  }
  double glob[4];
  MPI_Allreduce(loc, glob, 4, MPI_DOUBLE, MPI_SUM, m.comm);
  return glob[0] / std::max(glob[1], 1.0) - glob[2] / std::max(glob[3], 1.0);
}

GasState GasSolver::state() const {
  const auto& m = *impl_;
  GasState s;
  auto field = [&](const std::string& name, auto get) {
    StateField f{name, std::vector<double>(std::size_t(m.no))};
    for (int c = 0; c < m.no; ++c) f.values[std::size_t(c)] = get(c);
    s.cell_fields.push_back(std::move(f));
  };
  field("gas_face_velocity_x", [&](int c) { return m.uf[std::size_t(c)].x; });
  field("gas_face_velocity_y", [&](int c) { return m.uf[std::size_t(c)].y; });
  field("gas_face_velocity_z", [&](int c) { return m.uf[std::size_t(c)].z; });
  field("gas_face_flux_x", [&](int c) { return m.flux[std::size_t(c)].x; });
  field("gas_face_flux_y", [&](int c) { return m.flux[std::size_t(c)].y; });
  field("gas_face_flux_z", [&](int c) { return m.flux[std::size_t(c)].z; });
  field("gas_pressure", [&](int c) { return m.p[std::size_t(c)]; });
  field("gas_voidage_old", [&](int c) { return m.eps_old[std::size_t(c)]; });
  // the current voidage: the cell velocities (outputs) are computed with it
  field("gas_voidage", [&](int c) { return m.eps[std::size_t(c)]; });
  s.scalars = {{"gas_time", m.time},
               {"gas_inlet_velocity", m.u_in},
               {"gas_ramp_from", m.ramp_from},
               {"gas_ramp_to", m.ramp_to},
               {"gas_ramp_t0", m.ramp_t0},
               {"gas_ramp_time", m.ramp_time},
               {"gas_started", m.first_step ? 0.0 : 1.0}};
  return s;
}

void GasSolver::reset_linear_solvers() {
  auto& m = *impl_;
  // Destroy first: a pressure solver takes its case options out of the database when it goes,
  // and the new one puts them back, exactly as at construction.
  m.sync_rows();
  m.psolver.reset();
  m.psolver = std::make_unique<detail::PressureSolver>(m.halo, m.pcfg, m.prm.petsc_options);
  for (int a = 0; a < 3; ++a)
    if (m.msolver[std::size_t(a)]) {
      m.msolver[std::size_t(a)].reset();
      m.msolver[std::size_t(a)] = std::make_unique<detail::PressureSolver>(m.halo, m.mcfg, "");
    }
  m.force_matrix = true;
}

void GasSolver::set_state(const GasState& s) {
  auto& m = *impl_;
  m.soa_fresh = false;  // u and the flux come from the state, not from correct()
  auto field = [&](const std::string& name) -> const std::vector<double>& {
    for (const auto& f : s.cell_fields)
      if (f.name == name) {
        CCDM_CHECK(f.values.size() == std::size_t(m.no), "gas state field " + name + " has the wrong size");
        return f.values;
      }
    throw Error(ExitCode::other, "gas state misses the field " + name);
  };
  auto scalar = [&](const std::string& name) {
    for (const auto& [k, v] : s.scalars)
      if (k == name) return v;
    throw Error(ExitCode::other, "gas state misses the scalar " + name);
  };
  const auto& ux = field("gas_face_velocity_x");
  const auto& uy = field("gas_face_velocity_y");
  const auto& uz = field("gas_face_velocity_z");
  const auto& fx = field("gas_face_flux_x");
  const auto& fy = field("gas_face_flux_y");
  const auto& fz = field("gas_face_flux_z");
  const auto& pp = field("gas_pressure");
  const auto& eo = field("gas_voidage_old");
  const auto& ev = field("gas_voidage");
  for (int c = 0; c < m.no; ++c) {
    m.uf[std::size_t(c)] = {ux[std::size_t(c)], uy[std::size_t(c)], uz[std::size_t(c)]};
    m.flux[std::size_t(c)] = {fx[std::size_t(c)], fy[std::size_t(c)], fz[std::size_t(c)]};
    for (int a = 0; a < 3; ++a)  // a wall face carries nothing (+0: the side runs read it so)
      if (m.nbr(2 * a + 1, c) == kWall) m.uf[std::size_t(c)][a] = m.flux[std::size_t(c)][a] = 0.0;
    m.p[std::size_t(c)] = pp[std::size_t(c)];
    m.eps_old[std::size_t(c)] = eo[std::size_t(c)];
    m.eps[std::size_t(c)] = ev[std::size_t(c)];
  }
  m.time = scalar("gas_time");
  m.u_in = scalar("gas_inlet_velocity");
  m.ramp_from = scalar("gas_ramp_from");
  m.ramp_to = scalar("gas_ramp_to");
  m.ramp_t0 = scalar("gas_ramp_t0");
  m.ramp_time = -1;  // checkpoints before the inlet_ramp key: the solver's ramp time
  for (const auto& [k, v] : s.scalars)
    if (k == "gas_ramp_time") m.ramp_time = v;
  m.first_step = scalar("gas_started") == 0.0;
  m.halo.update_ghosts(&m.uf.data()->x, 3);
  m.halo.update_ghosts(m.p.data(), 1);
  m.halo.update_ghosts(m.eps_old.data(), 1);
  m.halo.update_ghosts(m.eps.data(), 1);
  m.halo.update_ghosts(&m.flux.data()->x, 3);
  m.outputs(m.u_in);
}

}  // namespace ccdm::gas
