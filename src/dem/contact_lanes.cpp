// The contact sweep's lane kernels (AVX-512, and the AVX2 collect pass): see contact_lanes.hpp.
// Every function that uses the lanes carries a target attribute (no file-wide -mavx512f: inline
// functions of shared headers must stay generic code), and the scalar sweep's expressions are
// written in the same order, operation by operation (comments name the scalar line they mirror).
#include "ccdm/dem/contact_lanes.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdlib>
#include <cstring>

#if defined(__x86_64__) && defined(__GNUC__)
// GCC 12's intrinsics pass _mm512_undefined_pd() as the unused source of unmasked
// operations (sqrt, min), which -Wmaybe-uninitialized reports at every use.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>
#define CCDM_PAIR_LANES_BUILD 1
#endif

namespace ccdm::dem::detail {

#ifdef CCDM_PAIR_LANES_BUILD
bool cpu_has_pair_lanes() {
  static const bool v = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
           __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512bw");
  }();
  return v;
}
bool cpu_has_avx2_collect() {
  static const bool v = [] {
    __builtin_cpu_init();
    return bool(__builtin_cpu_supports("avx2"));
  }();
  return v;
}
#else
bool cpu_has_pair_lanes() { return false; }
bool cpu_has_avx2_collect() { return false; }
#endif

namespace {
LaneMode best_mode() {
  return cpu_has_pair_lanes() ? LaneMode::avx512 : cpu_has_avx2_collect() ? LaneMode::avx2 : LaneMode::scalar;
}
LaneMode clamp_mode(LaneMode m) {
  if (m == LaneMode::avx512 && !cpu_has_pair_lanes()) m = LaneMode::avx2;
  if (m == LaneMode::avx2 && !cpu_has_avx2_collect()) m = LaneMode::scalar;
  return m;
}
LaneMode& mode_flag() {
  static LaneMode mode = [] {
    const char* e = std::getenv("CCDM_PAIR_LANES");
    if (e && std::strcmp(e, "0") == 0) return LaneMode::scalar;
    if (e && std::strcmp(e, "avx2") == 0) return clamp_mode(LaneMode::avx2);
    return best_mode();
  }();
  return mode;
}
}  // namespace

LaneMode lane_mode() { return mode_flag(); }
void set_lane_mode(LaneMode m) { mode_flag() = clamp_mode(m); }
bool pair_lanes_enabled() { return mode_flag() == LaneMode::avx512; }
void set_pair_lanes(bool on) { mode_flag() = on ? best_mode() : LaneMode::scalar; }

namespace {

static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 arrays are gathered as doubles");
constexpr std::uint32_t kBatchPairs = 512;
// fl(dn / d) > M implies dn > M d exactly (as in contact_forces.cpp).
constexpr double kRatioFilter = 1.0 - 1e-15;

// Per-contact results of a batch, structure of arrays of `cap` doubles each.
// F: the force on the row's particle i; Ti, Tj: the torques on i and on j.
enum Out : std::size_t { oFx, oFy, oFz, oTix, oTiy, oTiz, oTjx, oTjy, oTjz, oDn, oDmin, kOutFields };
// cj's top bit: the row's particle i is a (the lower global id) of the pair.
constexpr std::uint32_t kLoBit = 0x80000000u, kIndexBits = 0x7FFFFFFFu;

// The row of every pair, (r_i + r_j)^2 of every pair, the lane scratch sized for this build.
void prepare(const ParticleStore& s, NeighborList& nl) {
  const std::size_t no = s.n_owned;
  NeighborList::LaneScratch& ls = nl.lane_scratch();
  if (ls.build == nl.builds()) return;
  ls.build = nl.builds();
  ls.touch_valid = false;
  const std::uint32_t* off = nl.offsets().data();
  const std::size_t np = nl.n_pairs();
  const std::uint32_t* nbr = nl.neighbors().data();
  const double* r = s.radius.data();
  const std::int64_t* id = s.id.data();
  ls.row_of.resize(np + 8);
  ls.rs2.resize(np + 8);
  ls.i_lo.resize(np + 8);
  for (std::size_t i = 0; i < no; ++i)
    for (std::uint32_t k = off[i]; k < off[i + 1]; ++k) {
      ls.row_of[k] = std::uint32_t(i);
      const double rs = r[i] + r[nbr[k]];
      ls.rs2[k] = rs * rs;
      ls.i_lo[k] = id[i] < id[nbr[k]] ? 1 : 0;
    }
  ls.touching.assign(np + 64, 0);
}

// The batch of rows [i0, i1) that starts at i0 (about kBatchPairs listed pairs, at least one
// row), its pairs [kb, ke), the contact buffers sized for it; returns their capacity.
std::size_t next_batch(const ParticleStore& s, NeighborList& nl, std::size_t i0, std::size_t& i1, std::uint32_t& kb,
                       std::uint32_t& ke) {
  const std::size_t no = s.n_owned;
  NeighborList::LaneScratch& ls = nl.lane_scratch();
  const std::uint32_t* off = nl.offsets().data();
  i1 = std::min(no, std::size_t(std::lower_bound(off + i0 + 1, off + no + 1, off[i0] + kBatchPairs) - off));
  kb = off[i0];
  ke = off[i1];
  const std::size_t cap = std::size_t(ke - kb) + 8;
  if (ls.ck.size() < cap) {
    ls.ck.resize(cap);
    ls.ci.resize(cap);
    ls.cj.resize(cap);
  }
  return cap;
}

// Apply pass: the scalar sweep's sums from the batch's contacts, which the law pass stored
// oriented to their row's particle i: F_i = +-F (the force on i), T_i, T_j. The scalar
// sweep's `fi -= F` is `fi += (-F)` and its `f[j] += F` is `f[j] -= (-F)`, the same IEEE
// results, so no branch on the orientation. A row's sum goes to f[i] after its last contact;
// rows without contacts are skipped (adding their zero sum changes no bit: f starts at +0
// and sums of such values are never -0).
void apply(ParticleStore& s, NeighborList::LaneScratch& ls, std::size_t nc, std::size_t cap, PairSweep& ps) {
  const std::size_t no = s.n_owned;
  Vec3* __restrict f = s.f.data();
  Vec3* __restrict t = s.torque.data();
  const double* o = ls.out.data();
  std::uint32_t* ci = ls.ci.data();
  const std::uint32_t* cj = ls.cj.data();
  ci[nc] = ~std::uint32_t(0);  // sentinel: the last contact ends its row
  Vec3 fi, ti;
  for (std::size_t q = 0; q < nc; ++q) {
    const std::size_t i = ci[q], j = cj[q] & kIndexBits;
    const bool i_lo = cj[q] & kLoBit;
    const Vec3 F{o[oFx * cap + q], o[oFy * cap + q], o[oFz * cap + q]};
    const Vec3 Ti{o[oTix * cap + q], o[oTiy * cap + q], o[oTiz * cap + q]};
    fi += F;
    ti += Ti;
    if (j < no) {
      f[j] -= F;
      t[j] += Vec3{o[oTjx * cap + q], o[oTjy * cap + q], o[oTjz * cap + q]};
    }
    ++ps.n_contacts;
    const double dn = o[oDn * cap + q], dmin = o[oDmin * cap + q];
    if (dn > ps.max_ratio * dmin * kRatioFilter) {
      const double ratio = dn / dmin;
      if (ratio > ps.max_ratio) {
        ps.max_ratio = ratio;
        ps.max_a = i_lo ? i : j;
        ps.max_b = i_lo ? j : i;
      }
    }
    if (ci[q + 1] != i) {
      f[i] += fi;
      t[i] += ti;
      fi = Vec3{};
      ti = Vec3{};
    }
  }
}

#ifdef CCDM_PAIR_LANES_BUILD
#define LANES __attribute__((target("avx512f,avx512dq,avx512vl,avx512bw")))
#define LANES_INLINE __attribute__((target("avx512f,avx512dq,avx512vl,avx512bw"), always_inline)) inline

using V = __m512d;
using M = __mmask8;
struct V3 {
  V x, y, z;
};

LANES_INLINE V splat(double a) { return _mm512_set1_pd(a); }
LANES_INLINE V vsqrt(V a) { return _mm512_sqrt_pd(a); }
LANES_INLINE V sel(M m, V if_false, V if_true) { return _mm512_mask_blend_pd(m, if_false, if_true); }
LANES_INLINE M lt(V a, V b) { return _mm512_cmp_pd_mask(a, b, _CMP_LT_OQ); }
LANES_INLINE M gt(V a, V b) { return _mm512_cmp_pd_mask(a, b, _CMP_GT_OQ); }
LANES_INLINE M ge(V a, V b) { return _mm512_cmp_pd_mask(a, b, _CMP_GE_OQ); }
LANES_INLINE M eq(V a, V b) { return _mm512_cmp_pd_mask(a, b, _CMP_EQ_OQ); }
LANES_INLINE V3 add(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
LANES_INLINE V3 sub(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
LANES_INLINE V3 mul(V3 a, V s) { return {a.x * s, a.y * s, a.z * s}; }  // Vec3 * double
LANES_INLINE V dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
LANES_INLINE V3 cross(V3 a, V3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
LANES_INLINE V3 sel3(M m, V3 f, V3 t) { return {sel(m, f.x, t.x), sel(m, f.y, t.y), sel(m, f.z, t.z)}; }
LANES_INLINE V3 zero3() { return {_mm512_setzero_pd(), _mm512_setzero_pd(), _mm512_setzero_pd()}; }
// Gathers: base[idx] (doubles), and a Vec3 array's components at 3 idx.
LANES_INLINE V gather(M m, __m256i idx, const double* base) {
  return _mm512_mask_i32gather_pd(_mm512_setzero_pd(), m, idx, base, 8);
}
LANES_INLINE V3 gather3(M m, __m256i idx3, const double* base) {
  return {gather(m, idx3, base), gather(m, idx3, base + 1), gather(m, idx3, base + 2)};
}
// A Vec3 array's components at 3 idx := v (the lanes of m).
LANES_INLINE void scatter3(double* base, M m, __m256i idx3, V3 v) {
  _mm512_mask_i32scatter_pd(base, m, idx3, v.x, 8);
  _mm512_mask_i32scatter_pd(base + 1, m, idx3, v.y, 8);
  _mm512_mask_i32scatter_pd(base + 2, m, idx3, v.z, 8);
}
LANES_INLINE __m256i times3(__m256i a) { return _mm256_add_epi32(_mm256_add_epi32(a, a), a); }
// Eight Vec3 of an array, by index, as loads of three doubles transposed into lanes (the
// same doubles as gather3 at 3 idx; cheaper than three gathers of eight).
LANES_INLINE V3 load3(const double* base, const std::uint32_t* idx) {
  __m512d z[4];
  for (int q = 0; q < 4; ++q) {
    const __m256d lo = _mm256_maskz_loadu_pd(0x7, base + 3 * std::size_t(idx[2 * q]));
    const __m256d hi = _mm256_maskz_loadu_pd(0x7, base + 3 * std::size_t(idx[2 * q + 1]));
    z[q] = _mm512_insertf64x4(_mm512_castpd256_pd512(lo), hi, 1);  // x y z 0 | x y z 0
  }
  const __m512i xy = _mm512_setr_epi64(0, 4, 8, 12, 1, 5, 9, 13), zz = _mm512_setr_epi64(2, 6, 10, 14, 2, 6, 10, 14);
  const V a = _mm512_permutex2var_pd(z[0], xy, z[1]), b = _mm512_permutex2var_pd(z[0], zz, z[1]);
  const V c = _mm512_permutex2var_pd(z[2], xy, z[3]), d = _mm512_permutex2var_pd(z[2], zz, z[3]);
  const __m512i lo4 = _mm512_setr_epi64(0, 1, 2, 3, 8, 9, 10, 11), hi4 = _mm512_setr_epi64(4, 5, 6, 7, 12, 13, 14, 15);
  return {_mm512_permutex2var_pd(a, lo4, c), _mm512_permutex2var_pd(a, hi4, c), _mm512_permutex2var_pd(b, lo4, d)};
}
LANES_INLINE M tail_mask(std::size_t n) { return n >= 8 ? M(0xFF) : M((1u << n) - 1u); }

// The touched-at-the-last-lane-sweep bytes of eight entries (lanes m): returns the lanes of
// `apart` whose history needs zeroing (those that touched last time; all of them when the bytes
// are not valid) and stores `touch` as the new bytes.
LANES_INLINE unsigned swap_touch_flags(std::uint8_t* flags, M m, M touch, unsigned apart, bool valid) {
  if (valid) {
    const __m128i fl = _mm_maskz_loadu_epi8(m, flags);
    apart &= unsigned(_mm_test_epi8_mask(fl, fl));
  }
  _mm_mask_storeu_epi8(flags, m, _mm_movm_epi8(touch));
  return apart;
}

// project_history (contact_common.hpp) in lanes.
LANES_INLINE V3 project_history(V3 h, V3 n) {
  const V l2 = dot(h, h);
  const V3 hp = sub(h, mul(n, dot(h, n)));  // h -= dot(h, n) * n
  const V p2 = dot(hp, hp);
  const V3 hq = sel3(gt(p2, _mm512_setzero_pd()), zero3(), mul(hp, vsqrt(l2 / p2)));
  return sel3(eq(l2, _mm512_setzero_pd()), hq, h);
}

// rolling_torque (contact_common.hpp) in lanes: M_r = -mu_r |F_n| w_rel / |w_rel|.
LANES_INLINE V3 rolling_torque(V mu_r, V fn_abs, V3 om) {
  const V zero = _mm512_setzero_pd();
  const V w2 = dot(om, om);
  const M none = M(eq(w2, zero) | eq(mu_r, zero));
  return sel3(none, mul(om, -mu_r * fn_abs / vsqrt(w2)), zero3());
}
// The coefficient mu_r of eight contacts (their species-pair or wall coefficients).
template <class Model>
LANES_INLINE V gather_mu_r(M m, const double* coeff, __m256i cidx) {
  using C = typename Model::Coeff;
  const __m256i ci = _mm256_mullo_epi32(cidx, _mm256_set1_epi32(int(sizeof(C) / sizeof(double))));
  return gather(m, ci, coeff + offsetof(C, mu_r) / sizeof(double));
}

// The law's inputs for eight contacts (ContactState and the gathered coefficient index).
struct LaneState {
  V3 n;
  V dn, r_star, m_star;
  V3 v_rel;
  __m256i cidx;
};

// HertzRestitution::force<true, false> in lanes; h in/out; returns F_n (vector) and F_t.
LANES_INLINE void law(const HertzRestitution& md, const double* coeff, M m, const LaneState& s, V3& h, V dt, V3& Fn,
                      V3& ft, V& fn_out) {
  constexpr int stride = int(sizeof(HertzRestitution::Coeff) / sizeof(double));
  static_assert(sizeof(HertzRestitution::Coeff) == 4 * sizeof(double));
  const __m256i ci = _mm256_mullo_epi32(s.cidx, _mm256_set1_epi32(stride));
  const V e_star = gather(m, ci, coeff + offsetof(HertzRestitution::Coeff, e_star) / sizeof(double));
  const V g_star = gather(m, ci, coeff + offsetof(HertzRestitution::Coeff, g_star) / sizeof(double));
  const V mu = gather(m, ci, coeff + offsetof(HertzRestitution::Coeff, mu) / sizeof(double));
  const V gamma = splat(md.gamma_factor);
  const V zero = _mm512_setzero_pd();
  const V sq = vsqrt(s.r_star * s.dn);
  const V vn = dot(s.v_rel, s.n);
  const V gn = gamma * vsqrt(splat(2.0) * e_star * sq * s.m_star);
  V fn = splat(4.0 / 3.0) * e_star * sq * s.dn + gn * vn;
  if (md.clamp) fn = sel(lt(fn, zero), fn, zero);
  fn_out = fn;
  Fn = mul(s.n, -fn);  // s.n * (-fn)
  const V3 vt = sub(s.v_rel, mul(s.n, vn));
  h = project_history(h, s.n);
  h = add(h, mul(vt, dt));
  const V kt = splat(8.0) * g_star * sq;
  const V g_t = gamma * vsqrt(kt * s.m_star);
  const V f_max = mu * _mm512_abs_pd(fn);
  // cap_tangential
  const V3 ft0 = sub(mul(h, -kt), mul(vt, g_t));
  const V f2 = dot(ft0, ft0);
  const M slide = gt(f2, f_max * f_max);
  const V3 fts = mul(ft0, f_max / vsqrt(f2));
  const V3 hs = sel3(gt(kt, zero), zero3(), mul(fts, splat(-1.0) / kt));
  ft = sel3(slide, ft0, fts);
  h = sel3(slide, h, hs);
}

// HertzMindlin::force<true, false> in lanes.
LANES_INLINE void law(const HertzMindlin& md, const double* coeff, M m, const LaneState& s, V3& h, V dt, V3& Fn, V3& ft,
                      V& fn_out) {
  using C = HertzMindlin::Coeff;
  constexpr int stride = int(sizeof(C) / sizeof(double));
  static_assert(sizeof(C) == 6 * sizeof(double));
  const __m256i ci = _mm256_mullo_epi32(s.cidx, _mm256_set1_epi32(stride));
  const V e_star = gather(m, ci, coeff + offsetof(C, e_star) / sizeof(double));
  const V mu = gather(m, ci, coeff + offsetof(C, mu) / sizeof(double));
  const V c_n = gather(m, ci, coeff + offsetof(C, c_n) / sizeof(double));
  const V c_t = gather(m, ci, coeff + offsetof(C, c_t) / sizeof(double));
  const V dtmax_factor = gather(m, ci, coeff + offsetof(C, dtmax_factor) / sizeof(double));
  const V zero = _mm512_setzero_pd();
  const V sq = vsqrt(s.r_star * s.dn);
  const V fcn = splat(4.0 / 3.0) * e_star * sq * s.dn;
  const V vn = dot(s.v_rel, s.n);
  const V cdn = c_n * vsqrt(splat(md.damping_prefactor) * s.m_star * e_star * sq);
  V fn = fcn + cdn * vn;
  if (md.clamp) fn = sel(lt(fn, zero), fn, zero);
  fn_out = fn;
  Fn = mul(s.n, -fn);
  const V3 vt = sub(s.v_rel, mul(s.n, vn));
  h = project_history(h, s.n);
  h = add(h, mul(vt, dt));
  const V dtmax = dtmax_factor * s.dn;
  const M pos = gt(dtmax, zero);
  const V hl2 = dot(h, h);
  const V mu_fcn = mu * fcn;
  const V hl = vsqrt(hl2);
  const V inv_hl = sel(gt(hl, zero), zero, splat(1.0) / hl);
  const M slide = ge(hl, dtmax);
  // gross sliding
  const V3 ft_s = mul(h, -mu_fcn * inv_hl);
  const V3 h_s = mul(h, dtmax * inv_hl);
  // sticking
  const V inv_dtmax = splat(1.0) / dtmax;
  const V one_m_xi = splat(1.0) - hl * inv_dtmax;
  const V sq1 = vsqrt(one_m_xi);
  const V fel_over_hl = mu_fcn * (splat(1.0) - one_m_xi * sq1) * inv_hl;
  const V ct = c_t * vsqrt(splat(6.0) * mu * s.m_star * fcn * sq1 * inv_dtmax);
  const V3 ft_t = sub(mul(h, -fel_over_hl), mul(vt, ct));
  ft = sel3(pos, zero3(), sel3(slide, ft_t, ft_s));
  h = sel3(pos, zero3(), sel3(slide, h, h_s));
}

// Collect pass over pairs [kb, ke): touching pairs appended to ck/ci/cj; histories of pairs
// that stopped touching zeroed. Returns the number of contacts.
LANES std::size_t collect(const ParticleStore& s, NeighborList& nl, std::uint32_t kb, std::uint32_t ke) {
  NeighborList::LaneScratch& ls = nl.lane_scratch();
  const double* x = reinterpret_cast<const double*>(s.x.data());
  const std::uint32_t* row_of = ls.row_of.data();
  const std::uint32_t* nbr = nl.neighbors().data();
  std::uint8_t* touching = ls.touching.data();
  double* hist = reinterpret_cast<double*>(nl.history().data());
  const bool history = !nl.history().empty();
  std::uint32_t* ck = ls.ck.data();
  const std::uint8_t* i_lo = ls.i_lo.data();
  std::uint32_t* ci = ls.ci.data();
  std::uint32_t* cj = ls.cj.data();
  const bool valid = ls.touch_valid;
  const __m256i iota = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  std::size_t nc = 0;
  for (std::uint32_t k = kb; k < ke; k += 8) {
    const M m = tail_mask(ke - k);
    const __m256i vi = _mm256_maskz_loadu_epi32(m, row_of + k);
    const __m256i vj = _mm256_maskz_loadu_epi32(m, nbr + k);
    V3 xi, xj;
    if (ke - k >= 8) {
      xi = load3(x, row_of + k);
      xj = load3(x, nbr + k);
    } else {
      xi = gather3(m, times3(vi), x);
      xj = gather3(m, times3(vj), x);
    }
    const V3 d = sub(xj, xi);
    const V rs2 = _mm512_maskz_loadu_pd(m, ls.rs2.data() + k);               // (r[i] + r[j])^2
    const M apart = _mm512_mask_cmp_pd_mask(m, dot(d, d), rs2, _CMP_GE_OQ);  // d2 >= rs * rs
    const M touch = M(m & ~apart);
    unsigned clear = swap_touch_flags(touching + k, m, touch, history ? unsigned(apart) : 0u, valid);
    while (clear != 0) {
      const unsigned b = unsigned(__builtin_ctz(clear));
      double* hk = hist + 3 * (std::size_t(k) + b);
      hk[0] = 0.0;
      hk[1] = 0.0;
      hk[2] = 0.0;
      clear &= clear - 1;
    }
    _mm256_mask_compressstoreu_epi32(ck + nc, touch, _mm256_add_epi32(_mm256_set1_epi32(int(k)), iota));
    _mm256_mask_compressstoreu_epi32(ci + nc, touch, vi);
    const __m128i lo8 = _mm_maskz_loadu_epi8(touch, i_lo + k);
    const __m256i vj_lo = _mm256_mask_or_epi32(vj, _mm_test_epi8_mask(lo8, lo8), vj, _mm256_set1_epi32(int(kLoBit)));
    _mm256_mask_compressstoreu_epi32(cj + nc, touch, vj_lo);
    nc += unsigned(__builtin_popcount(unsigned(touch)));
  }
  return nc;
}

// The collect pass in AVX2 (four pairs at a time, for CPUs without AVX-512): the same tests,
// flags and history resets as collect(); the compression by a table of byte shuffles. cj
// without the orientation bit (the scalar law that follows finds it itself).
struct CompressTable {
  alignas(16) std::uint8_t shuf[16][16];
  std::uint32_t flags[16];  // the touching bytes of four pairs
  constexpr CompressTable() : shuf{}, flags{} {
    for (int m = 0; m < 16; ++m) {
      int o = 0;
      for (int l = 0; l < 4; ++l)
        if (m >> l & 1) {
          for (int b = 0; b < 4; ++b) shuf[m][4 * o + b] = std::uint8_t(4 * l + b);
          ++o;
        }
      for (; o < 4; ++o)
        for (int b = 0; b < 4; ++b) shuf[m][4 * o + b] = 0x80;
      std::uint32_t fl = 0;
      for (int l = 0; l < 4; ++l)
        if (m >> l & 1) fl |= 1u << (8 * l);
      flags[m] = fl;
    }
  }
};
constexpr CompressTable kCompress{};

#define AVX2_FN __attribute__((target("avx2")))
#define AVX2_INLINE __attribute__((target("avx2"), always_inline)) inline
// Four Vec3 of an array by index, transposed: x, y, z of the four in three vectors.
AVX2_INLINE void load3_avx2(const double* base, const std::uint32_t* idx, __m256d& X, __m256d& Y, __m256d& Z) {
  const __m256i m3 = _mm256_setr_epi64x(-1, -1, -1, 0);
  const __m256d p0 = _mm256_maskload_pd(base + 3 * std::size_t(idx[0]), m3);
  const __m256d p1 = _mm256_maskload_pd(base + 3 * std::size_t(idx[1]), m3);
  const __m256d p2 = _mm256_maskload_pd(base + 3 * std::size_t(idx[2]), m3);
  const __m256d p3 = _mm256_maskload_pd(base + 3 * std::size_t(idx[3]), m3);
  const __m256d t0 = _mm256_unpacklo_pd(p0, p1), t1 = _mm256_unpackhi_pd(p0, p1);
  const __m256d t2 = _mm256_unpacklo_pd(p2, p3), t3 = _mm256_unpackhi_pd(p2, p3);
  X = _mm256_permute2f128_pd(t0, t2, 0x20);
  Y = _mm256_permute2f128_pd(t1, t3, 0x20);
  Z = _mm256_permute2f128_pd(t0, t2, 0x31);
}

AVX2_FN std::size_t collect_avx2(const ParticleStore& s, NeighborList& nl, std::uint32_t kb, std::uint32_t ke) {
  NeighborList::LaneScratch& ls = nl.lane_scratch();
  const double* x = reinterpret_cast<const double*>(s.x.data());
  const Vec3* xv = s.x.data();
  const std::uint32_t* row_of = ls.row_of.data();
  const std::uint32_t* nbr = nl.neighbors().data();
  const double* rs2 = ls.rs2.data();
  std::uint8_t* touching = ls.touching.data();
  Vec3* hist = nl.history().data();
  const bool history = !nl.history().empty();
  std::uint32_t* ck = ls.ck.data();
  std::uint32_t* ci = ls.ci.data();
  std::uint32_t* cj = ls.cj.data();
  const bool valid = ls.touch_valid;
  std::size_t nc = 0;
  std::uint32_t k = kb;
  for (; k + 4 <= ke; k += 4) {
    __m256d xi, yi, zi, xj, yj, zj;
    load3_avx2(x, row_of + k, xi, yi, zi);
    load3_avx2(x, nbr + k, xj, yj, zj);
    const __m256d dx = _mm256_sub_pd(xj, xi), dy = _mm256_sub_pd(yj, yi), dz = _mm256_sub_pd(zj, zi);
    const __m256d d2 =
        _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz));
    const unsigned apart = unsigned(_mm256_movemask_pd(_mm256_cmp_pd(d2, _mm256_loadu_pd(rs2 + k), _CMP_GE_OQ)));
    const unsigned touch = ~apart & 0xFu;
    unsigned clear = history ? apart : 0u;
    std::uint32_t fl;
    std::memcpy(&fl, touching + k, 4);
    if (valid) {
      unsigned prev = 0;
      for (int l = 0; l < 4; ++l) prev |= unsigned((fl >> (8 * l)) & 0xFFu ? 1u : 0u) << l;
      clear &= prev;
    }
    for (; clear != 0; clear &= clear - 1) hist[k + unsigned(__builtin_ctz(clear))] = Vec3{};
    fl = kCompress.flags[touch];
    std::memcpy(touching + k, &fl, 4);
    const __m128i sh = _mm_load_si128(reinterpret_cast<const __m128i*>(kCompress.shuf[touch]));
    const __m128i kk = _mm_add_epi32(_mm_set1_epi32(int(k)), _mm_setr_epi32(0, 1, 2, 3));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(ck + nc), _mm_shuffle_epi8(kk, sh));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(ci + nc),
                     _mm_shuffle_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(row_of + k)), sh));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(cj + nc),
                     _mm_shuffle_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(nbr + k)), sh));
    nc += unsigned(__builtin_popcount(touch));
  }
  for (; k < ke; ++k) {  // the last pairs one by one, the same test
    const std::uint32_t i = row_of[k], j = nbr[k];
    const Vec3 d = xv[j] - xv[i];
    const bool t = !(norm2(d) >= rs2[k]);
    if (!t && history && (!valid || touching[k] != 0)) hist[k] = Vec3{};
    touching[k] = t ? 1 : 0;
    if (t) {
      ck[nc] = k;
      ci[nc] = i;
      cj[nc] = j;
      ++nc;
    }
  }
  return nc;
}

// The store's arrays the law passes read, as doubles (Vec3 arrays: 3 per particle).
struct Arrays {
  const double *x, *v, *w, *r, *im;
  const int* sp;
  explicit Arrays(const ParticleStore& s)
      : x(reinterpret_cast<const double*>(s.x.data())),
        v(reinterpret_cast<const double*>(s.v.data())),
        w(reinterpret_cast<const double*>(s.omega.data())),
        r(s.radius.data()),
        im(s.inv_mass.data()),
        sp(s.species.data()) {}
};

// Law pass over the batch's nc contacts: per-contact results into ls.out (cap per field).
template <class Model, bool Rolling>
LANES void laws(const ParticleStore& s, NeighborList& nl, const Model& md, double dt_step, std::size_t nc,
                std::size_t cap) {
  NeighborList::LaneScratch& ls = nl.lane_scratch();
  const Arrays A(s);
  const double *x = A.x, *v = A.v, *w = A.w, *r = A.r, *im = A.im;
  const int* sp = A.sp;
  const double* coeff = reinterpret_cast<const double*>(md.table.pair.data());
  const int ns = md.table.n_species;
  double* hist = reinterpret_cast<double*>(nl.history().data());
  double* o = ls.out.data();
  const V dt = splat(dt_step);
  for (std::size_t q = 0; q < nc; q += 8) {
    const M m = tail_mask(nc - q);
    const __m256i vk = _mm256_maskz_loadu_epi32(m, ls.ck.data() + q);
    const __m256i vi = _mm256_maskz_loadu_epi32(m, ls.ci.data() + q);
    const __m256i cjq = _mm256_maskz_loadu_epi32(m, ls.cj.data() + q);
    const __m256i vj = _mm256_and_si256(cjq, _mm256_set1_epi32(int(kIndexBits)));
    // canonical orientation: a = lower global id (kept per pair by prepare)
    const M i_lo = _mm256_test_epi32_mask(cjq, _mm256_set1_epi32(int(kLoBit)));
    const __m256i va = _mm256_mask_blend_epi32(i_lo, vj, vi);
    const __m256i vb = _mm256_mask_blend_epi32(i_lo, vi, vj);
    const __m256i a3 = times3(va), b3 = times3(vb);
    const bool full = nc - q >= 8;
    alignas(32) std::uint32_t ia[8], ib[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(ia), va);
    _mm256_store_si256(reinterpret_cast<__m256i*>(ib), vb);
    auto vec3 = [&](const double* base, __m256i idx3, const std::uint32_t* idx)
        __attribute__((always_inline, target("avx512f,avx512dq,avx512vl,avx512bw"))) {
      return full ? load3(base, idx) : gather3(m, idx3, base);
    };
    const V ra = gather(m, va, r), rb = gather(m, vb, r);
    const V rs = ra + rb;
    const V3 xab = sub(vec3(x, b3, ib), vec3(x, a3, ia));  // x[b] - x[a]
    const V dist = vsqrt(dot(xab, xab));
    const V inv_dist = splat(1.0) / dist;
    LaneState st;
    st.n = mul(xab, inv_dist);
    st.dn = rs - dist;
    const V ims = gather(m, va, im) + gather(m, vb, im);
    const V inv = splat(1.0) / (rs * ims);
    st.r_star = ra * rb * ims * inv;
    st.m_star = rs * inv;
    const V3 wa = vec3(w, a3, ia), wb = vec3(w, b3, ib);
    const V3 lever = add(mul(wa, ra), mul(wb, rb));  // r[a] * w[a] + r[b] * w[b]
    st.v_rel = add(sub(vec3(v, a3, ia), vec3(v, b3, ib)), cross(lever, st.n));
    const __m256i sa = _mm256_mmask_i32gather_epi32(_mm256_setzero_si256(), m, va, sp, 4);
    const __m256i sb = _mm256_mmask_i32gather_epi32(_mm256_setzero_si256(), m, vb, sp, 4);
    st.cidx = _mm256_add_epi32(_mm256_mullo_epi32(sa, _mm256_set1_epi32(ns)), sb);
    const __m256i k3 = times3(vk);
    V3 h = vec3(hist, k3, ls.ck.data() + q);
    V3 Fn, ft;
    V fn;
    law(md, coeff, m, st, h, dt, Fn, ft, fn);
    scatter3(hist, m, k3, h);
    const V3 F = add(Fn, ft);
    const V3 nxft = cross(st.n, ft);
    V3 ta = mul(nxft, ra), tb = mul(nxft, rb);
    if constexpr (Rolling) {
      const V3 mr = rolling_torque(gather_mu_r<Model>(m, coeff, st.cidx), _mm512_abs_pd(fn), sub(wa, wb));
      ta = add(ta, mr);
      tb = sub(tb, mr);
    }
    const V3 Fi = sel3(i_lo, V3{-F.x, -F.y, -F.z}, F), Ti = sel3(i_lo, tb, ta), Tj = sel3(i_lo, ta, tb);
    // clang-format off
    const V vals[kOutFields] = {Fi.x, Fi.y, Fi.z, Ti.x, Ti.y, Ti.z, Tj.x, Tj.y, Tj.z, st.dn,
                                splat(2.0) * _mm512_min_pd(ra, rb)};
    // clang-format on
    for (std::size_t fld = 0; fld < kOutFields; ++fld) _mm512_storeu_pd(o + fld * cap + q, vals[fld]);
  }
}

// A wall entry's lanes: particle, face, axis, overlap dn = r - wall_gap, touching (!(dn <= 0)).
struct WallLanes {
  __m256i vi, ax, hi6;  // hi6: the history slot 6 i + face
  M hi_face, touch;
  V ri, dn;
};
LANES_INLINE WallLanes wall_lanes(__m256i e, M m, const double* x, const double* r, const double* plane) {
  WallLanes L;
  L.vi = _mm256_srli_epi32(e, 3);
  const __m256i face = _mm256_and_si256(e, _mm256_set1_epi32(7));
  L.ax = _mm256_srli_epi32(face, 1);
  L.hi_face = _mm256_test_epi32_mask(face, _mm256_set1_epi32(1));
  const __m256i i3 = times3(L.vi);
  L.hi6 = _mm256_add_epi32(_mm256_slli_epi32(i3, 1), face);
  const V zero = _mm512_setzero_pd();
  const V xa = _mm512_mask_i32gather_pd(zero, m, _mm256_add_epi32(i3, L.ax), x, 8);  // x[i][ax]
  const V pl = _mm512_mask_i32gather_pd(zero, m, face, plane, 8);
  const V gap = sel(L.hi_face, xa - pl, pl - xa);  // wall_gap
  L.ri = gather(m, L.vi, r);
  L.dn = L.ri - gap;
  L.touch = _mm512_mask_cmp_pd_mask(m, L.dn, zero, _CMP_NLE_UQ);  // !(dn <= 0)
  return L;
}

// The wall faces `entries` (row << 3 | face, in the scalar pass's order), eight at a time:
// gap, overlap and the law in lanes (wall: infinite mass and radius; n along the face's
// axis), the history of a face not touched zeroed, the sums in the entries' order.
template <class Model, bool Rolling>
LANES WallSweep walls_lanes(ParticleStore& s, NeighborList::WallRows& wr, const Walls& walls, const Model& md,
                            double dt_step) {
  WallSweep ws;
  const std::vector<std::uint32_t>& entries = wr.entries;
  if (wr.touching.size() < entries.size() + 64) wr.touching.assign(entries.size() + 64, 0);
  std::uint8_t* touching = wr.touching.data();
  const bool valid = wr.touch_valid;
  const Arrays A(s);
  const double *x = A.x, *v = A.v, *w = A.w, *r = A.r, *im = A.im;
  const int* sp = A.sp;
  double* wh = reinterpret_cast<double*>(s.wall_history.data());
  Vec3* __restrict f = s.f.data();
  Vec3* __restrict t = s.torque.data();
  const double* coeff = reinterpret_cast<const double*>(md.table.wall.data());
  const double plane[6] = {walls.lo.x, walls.hi.x, walls.lo.y, walls.hi.y, walls.lo.z, walls.hi.z};
  const V dt = splat(dt_step), zero = _mm512_setzero_pd(), one = splat(1.0);
  const std::size_t ne = entries.size();
  // Pass 1: the gap tests; the touching entries compressed into wr.work (in order).
  if (wr.work.size() < ne + 8) wr.work.resize(ne + 8);
  std::uint32_t* te = wr.work.data();
  std::size_t nt = 0;
  for (std::size_t q = 0; q < ne; q += 8) {
    const M m = tail_mask(ne - q);
    const __m256i e = _mm256_maskz_loadu_epi32(m, entries.data() + q);
    WallLanes L = wall_lanes(e, m, x, r, plane);
    // a face apart: its history is zeroed, if it touched at the last lane sweep (else it is zero)
    unsigned clear = swap_touch_flags(touching + q, m, L.touch, unsigned(m & ~L.touch), valid);
    if (clear != 0) {
      alignas(32) std::uint32_t hi6[8];
      _mm256_store_si256(reinterpret_cast<__m256i*>(hi6), L.hi6);
      for (; clear != 0; clear &= clear - 1) {
        double* hk = wh + 3 * std::size_t(hi6[__builtin_ctz(clear)]);
        hk[0] = 0.0;
        hk[1] = 0.0;
        hk[2] = 0.0;
      }
    }
    _mm256_mask_compressstoreu_epi32(te + nt, L.touch, e);
    nt += unsigned(__builtin_popcount(unsigned(L.touch)));
  }
  // Pass 2: the law for the touching entries, eight at a time, and the sums in their order.
  alignas(64) double buf[11][8];  // per lane: F, T, dn, 2 r, M_r
  for (std::size_t q = 0; q < nt; q += 8) {
    const M m = tail_mask(nt - q);
    const __m256i e = _mm256_maskz_loadu_epi32(m, te + q);
    const WallLanes L = wall_lanes(e, m, x, r, plane);
    const M touch = m;
    const __m256i vi = L.vi, i3 = times3(vi), h3 = times3(L.hi6);
    alignas(32) std::uint32_t ei[8], hi6[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(ei), e);
    _mm256_store_si256(reinterpret_cast<__m256i*>(hi6), L.hi6);
    LaneState st;
    const V sgn = sel(L.hi_face, splat(-1.0), one);
    st.n = {sel(_mm256_cmpeq_epi32_mask(L.ax, _mm256_setzero_si256()), zero, sgn),
            sel(_mm256_cmpeq_epi32_mask(L.ax, _mm256_set1_epi32(1)), zero, sgn),
            sel(_mm256_cmpeq_epi32_mask(L.ax, _mm256_set1_epi32(2)), zero, sgn)};
    st.dn = L.dn;
    st.r_star = L.ri;
    st.m_star = one / gather(touch, vi, im);
    const V3 wi = gather3(touch, i3, w);
    st.v_rel = add(gather3(touch, i3, v), cross(mul(wi, L.ri), st.n));  // v + (r w) x n
    st.cidx = _mm256_mmask_i32gather_epi32(_mm256_setzero_si256(), touch, vi, sp, 4);
    V3 h = nt - q >= 8 ? load3(wh, hi6) : gather3(touch, h3, wh);
    V3 Fn, ft;
    V fn;
    law(md, coeff, touch, st, h, dt, Fn, ft, fn);
    scatter3(wh, touch, h3, h);
    const V3 F = add(Fn, ft);
    const V3 T = mul(cross(st.n, ft), L.ri);  // r[i] * cross(n, F_t)
    const V vals[8] = {F.x, F.y, F.z, T.x, T.y, T.z, L.dn, splat(2.0) * L.ri};
    for (int fld = 0; fld < 8; ++fld) _mm512_store_pd(buf[fld], vals[fld]);
    if constexpr (Rolling) {
      const V3 mr = rolling_torque(gather_mu_r<Model>(touch, coeff, st.cidx), _mm512_abs_pd(fn), wi);
      _mm512_store_pd(buf[8], mr.x);
      _mm512_store_pd(buf[9], mr.y);
      _mm512_store_pd(buf[10], mr.z);
    }
    for (unsigned bits = touch; bits != 0; bits &= bits - 1) {
      const unsigned l = unsigned(__builtin_ctz(bits));
      const std::size_t i = ei[l] >> 3;
      f[i] += Vec3{buf[0][l], buf[1][l], buf[2][l]};
      t[i] += Vec3{buf[3][l], buf[4][l], buf[5][l]};
      if constexpr (Rolling) t[i] += Vec3{buf[8][l], buf[9][l], buf[10][l]};
      ++ws.n;
      const double d = buf[6][l], d2r = buf[7][l];
      if (d > ws.max_ratio * d2r * kRatioFilter) {
        const double ratio = d / d2r;
        if (ratio > ws.max_ratio) {
          ws.max_ratio = ratio;
          ws.max_i = i;
          ws.max_face = int(ei[l] & 7u);
        }
      }
    }
  }
  wr.touch_valid = true;
  return ws;
}

LANES std::size_t candidates(const Vec3* xv, const double* rad, const std::uint32_t* items, std::uint32_t q0,
                             std::uint32_t q1, std::uint32_t self, const Vec3& xi, double ri, std::uint32_t* out) {
  const double* x = reinterpret_cast<const double*>(xv);
  const V3 c{splat(xi.x), splat(xi.y), splat(xi.z)};
  const V vri = splat(ri);
  const __m256i vself = _mm256_set1_epi32(int(self));
  std::size_t n = 0;
  for (std::uint32_t q = q0; q < q1; q += 8) {
    const M m = tail_mask(q1 - q);
    const __m256i vj = _mm256_maskz_loadu_epi32(m, items + q);
    const M after = _mm256_mask_cmpgt_epu32_mask(m, vj, vself);  // j > self
    if (!after) continue;
    const V3 xj = load3(x, items + q);  // items has 8 valid indices past any segment's end
    const V3 d = sub(xj, c);
    const V cut = vri + gather(after, vj, rad);
    const M keep = _mm512_mask_cmp_pd_mask(after, dot(d, d), cut * cut, _CMP_LT_OQ);
    _mm256_mask_compressstoreu_epi32(out + n, keep, vj);
    n += unsigned(__builtin_popcount(unsigned(keep)));
  }
  return n;
}

template <class Model, bool Rolling>
LANES PairSweep rows(ParticleStore& s, NeighborList& nl, const Model& md, double dt) {
  const std::size_t no = s.n_owned;
  prepare(s, nl);
  NeighborList::LaneScratch& ls = nl.lane_scratch();
  PairSweep ps;
  std::size_t i0 = 0;
  while (i0 < no) {
    std::size_t i1;
    std::uint32_t kb, ke;
    const std::size_t cap = next_batch(s, nl, i0, i1, kb, ke);
    if (ls.out.size() < kOutFields * cap) ls.out.resize(kOutFields * cap);
    const std::size_t nc = collect(s, nl, kb, ke);
    laws<Model, Rolling>(s, nl, md, dt, nc, cap);
    apply(s, ls, nc, cap, ps);
    i0 = i1;
  }
  ls.touch_valid = true;
  return ps;
}
#else
std::size_t candidates(const Vec3*, const double*, const std::uint32_t*, std::uint32_t, std::uint32_t, std::uint32_t,
                       const Vec3&, double, std::uint32_t*) {
  CCDM_CHECK(false, "list_candidates_lanes: built without the AVX-512 kernel");
  return 0;
}
template <class Model, bool Rolling>
PairSweep rows(ParticleStore&, NeighborList&, const Model&, double) {
  CCDM_CHECK(false, "pair_rows_lanes: built without the AVX-512 kernel");
  return {};
}
template <class Model, bool Rolling>
WallSweep walls_lanes(ParticleStore&, NeighborList::WallRows&, const Walls&, const Model&, double) {
  CCDM_CHECK(false, "wall_rows_lanes: built without the AVX-512 kernel");
  return {};
}
#endif

}  // namespace

void collect_prepare(const ParticleStore& s, NeighborList& nl) { prepare(s, nl); }

std::size_t collect_next_batch(const ParticleStore& s, NeighborList& nl, std::size_t i0, std::size_t& i1) {
  NeighborList::LaneScratch& ls = nl.lane_scratch();
  std::uint32_t kb, ke;
  next_batch(s, nl, i0, i1, kb, ke);
  std::size_t nc = 0;
#ifdef CCDM_PAIR_LANES_BUILD
  nc = mode_flag() == LaneMode::avx512 ? collect(s, nl, kb, ke) : collect_avx2(s, nl, kb, ke);
#else
  CCDM_CHECK(false, "collect_next_batch: built without the lane kernels");
#endif
  ls.ci[nc] = ~std::uint32_t(0);  // sentinel: the last contact ends its row
  return nc;
}

void collect_done(NeighborList& nl) {
  nl.lane_scratch().touch_valid = true;
  nl.wall_rows().touch_valid = false;  // the scalar wall pass that follows keeps no flags
}

PairSweep pair_rows_lanes(ParticleStore& s, NeighborList& nl, const HertzRestitution& m, bool rolling, double dt) {
  return rolling ? rows<HertzRestitution, true>(s, nl, m, dt) : rows<HertzRestitution, false>(s, nl, m, dt);
}
PairSweep pair_rows_lanes(ParticleStore& s, NeighborList& nl, const HertzMindlin& m, bool rolling, double dt) {
  return rolling ? rows<HertzMindlin, true>(s, nl, m, dt) : rows<HertzMindlin, false>(s, nl, m, dt);
}
std::size_t list_candidates_lanes(const Vec3* x, const double* rad, const std::uint32_t* items, std::uint32_t q0,
                                  std::uint32_t q1, std::uint32_t self, const Vec3& xi, double ri, std::uint32_t* out) {
  return candidates(x, rad, items, q0, q1, self, xi, ri, out);
}
WallSweep wall_rows_lanes(ParticleStore& s, NeighborList::WallRows& wr, const Walls& walls, const HertzRestitution& m,
                          bool rolling, double dt) {
  return rolling ? walls_lanes<HertzRestitution, true>(s, wr, walls, m, dt)
                 : walls_lanes<HertzRestitution, false>(s, wr, walls, m, dt);
}
WallSweep wall_rows_lanes(ParticleStore& s, NeighborList::WallRows& wr, const Walls& walls, const HertzMindlin& m,
                          bool rolling, double dt) {
  return rolling ? walls_lanes<HertzMindlin, true>(s, wr, walls, m, dt)
                 : walls_lanes<HertzMindlin, false>(s, wr, walls, m, dt);
}

}  // namespace ccdm::dem::detail
