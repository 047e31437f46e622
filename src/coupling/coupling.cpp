// Coupling step: deposit, cell fields, particle forces (see include/ccdm/coupling/coupling.hpp).
// The drag law is dispatched once per sweep (std::visit); the per-particle loops are templated
// on the law only. The explicit/semi-implicit treatment is decided here and only here: the gas
// gets beta and u_s (semi-implicit sink), the particles get k_i (u - v_i) with the same k_i.
#include "ccdm/coupling/coupling.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>

#include "ccdm/core/error.hpp"
#include "vector_math.hpp"

namespace ccdm::coupling {
namespace {

double diameter(const ParticleStore& s, std::size_t p) { return 2.0 * s.radius[p]; }

template <class Law>
double law_k(const Law& law, const DragInput& in, bool model_b) {
  return model_b ? law.k_b(in) : law.k_a(in);
}

// Four doubles as one value (GCC vector extension): lane-wise +, * are the scalar operations
// of each lane, so the sums below are the scalar code's doubles, in fewer instructions (two
// SSE2 operations per V4 in the base build, one AVX operation in the AVX2 clone).
typedef double V4 __attribute__((vector_size(32)));

// Per-cell moment accumulator, one 64-byte record (one cache line) per cell:
//   a = {solid_volume, count, sum_k, sum_kv.x},  b = {sum_kv.y, sum_kv.z, sum_d2, sum_d3};
// sum_vv (schemes 1, 2 only) in a second array of {x, y, z, 0}. Copied into CellMoments after
// the sweep.
struct alignas(64) MomentAcc {
  V4 a, b;
};
struct alignas(32) MomentVV {
  V4 v;
};
// The previous field at a cell, {eps, u.x, u.y, u.z}: one load per weight entry.
struct alignas(32) PrevCell {
  V4 e;
};

// Particles per block of the deposit sweep: gather (interpolation), drag coefficients of the
// block (batched: the transcendental functions of Di Felice vectorize), scatter.
constexpr std::size_t kBlock = 256;

// Weight rows of up to kFixedRow entries (every row of a quasi-2D grid) are swept without a
// branch on their length: kFixedRow entries read, those past the row's end masked.
constexpr std::uint32_t kFixedRow = 4;
static_assert(kFixedRow <= ParticleWeights::kRowPad, "the padding covers a fixed row");
// masked(w, j, n): w for an entry of the row (j < n), +0 past its end; pick(c, sink, j, n): c for
// an entry of the row, else sink. Bit masks, so that the compiler keeps them branch-free.
inline double masked(double w, std::uint32_t j, std::uint32_t n) {
  return std::bit_cast<double>(std::bit_cast<std::uint64_t>(w) & (std::uint64_t(0) - std::uint64_t(j < n)));
}
inline int pick(int c, int sink, std::uint32_t j, std::uint32_t n) {
  const int m = -int(j < n);
  return (c & m) | (sink & ~m);
}
// Spare accumulator records after the cells, for the masked updates (a power of two).
constexpr std::size_t kSinks = 16;

// Per-particle inputs of the drag law for one block.
// The arrays kBlockStride doubles apart (not a power-of-two 2 KB, whose loads and stores of one
// particle alias modulo 4 KB).
constexpr std::size_t kBlockStride = kBlock + 8;
struct DragBlock {
  double d[kBlockStride], eps[kBlockStride], w[kBlockStride], d_mean[kBlockStride], k[kBlockStride];
  double t0[kBlockStride], t1[kBlockStride], t2[kBlockStride], pos[kBlockStride];  // scratch of Di Felice
  double rx[kBlockStride], ry[kBlockStride], rz[kBlockStride];                     // u - v at the particle
  double vp[kBlockStride];                                                         // particle volume
  std::uint16_t list[4][kBlockStride];  // the scatter's lists of particles by row length
};

// Generic law: one scalar call per particle (the same DragInput as before the batching).
template <class Law, bool HasDMean>
void drag_block(const Law& law, bool model_b, DragBlock& b, std::size_t nb) {
  for (std::size_t i = 0; i < nb; ++i) {
    DragInput in{b.d[i], b.eps[i], b.w[i], 0.0};
    if constexpr (HasDMean) in.d_mean = b.d_mean[i];
    b.k[i] = law_k(law, in, model_b);
  }
}

// Di Felice, batched: DiFelice::k_printed term by term (the same expressions), with its two
// logs and two exps of the block through detail::batch_log / batch_exp (libmvec: round-off).
// The arithmetic loops vectorize; an AVX2 clone (no FMA: the same doubles) when the CPU has it.
__attribute__((always_inline)) inline void di_felice_block(const DiFelice& law, bool model_b, DragBlock& b,
                                                           std::size_t nb) {
  constexpr double inv_ln10 = 0.43429448190325182765;
  const double rho_g = law.rho_g, mu = law.mu;
  for (std::size_t i = 0; i < nb; ++i) {
    const double re_s = rho_g * b.d[i] * b.eps[i] * b.w[i] / mu;
    b.t0[i] = re_s > 0.0 ? re_s : 1.0;  // chi = 3.7 at re_s = 0 (selected below)
    b.pos[i] = re_s > 0.0 ? 1.0 : 0.0;
  }
  detail::batch_log(b.t0, b.t0, nb);   // ln re_s
  detail::batch_log(b.eps, b.t1, nb);  // ln eps
  for (std::size_t i = 0; i < nb; ++i) {
    const double l = 1.5 - b.t0[i] * inv_ln10;
    b.t2[i] = -0.5 * l * l;
  }
  detail::batch_exp(b.t2, b.t2, nb);
  for (std::size_t i = 0; i < nb; ++i) {
    const double chi = 3.7 - 0.65 * b.t2[i] * b.pos[i];  // 3.7 - 0 (exactly 3.7) at re_s = 0
    b.t0[i] = (2.0 - chi) * b.t1[i];
  }
  detail::batch_exp(b.t0, b.t0, nb);  // eps^(2 - chi)
  const bool original = law.form == DiFeliceForm::original;
  for (std::size_t i = 0; i < nb; ++i) {
    const double d = b.d[i], eps = b.eps[i];
    const double s = 0.63 * std::sqrt(b.w[i]) + 4.8 * std::sqrt(mu / (rho_g * d * eps));
    const double k = 0.125 * pi * d * d * rho_g * b.t0[i] * s * s;
    b.k[i] = model_b ? (original ? k / eps : k) : (original ? k : eps * k);
  }
}
#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx2"))) void di_felice_block_avx2(const DiFelice& law, bool model_b, DragBlock& b,
                                                          std::size_t nb) {
  di_felice_block(law, model_b, b, nb);
}
__attribute__((target("avx512f"))) void di_felice_block_avx512(const DiFelice& law, bool model_b, DragBlock& b,
                                                               std::size_t nb) {
  di_felice_block(law, model_b, b, nb);
}
const bool block_avx2 = detail::batch_math_is_vector();  // safe at static initialisation
const bool block_avx512 = detail::batch_lanes() == 8;
#else
void di_felice_block_avx512(const DiFelice& law, bool model_b, DragBlock& b, std::size_t nb) {
  di_felice_block(law, model_b, b, nb);
}
constexpr bool block_avx512 = false;
void di_felice_block_avx2(const DiFelice& law, bool model_b, DragBlock& b, std::size_t nb) {
  di_felice_block(law, model_b, b, nb);
}
constexpr bool block_avx2 = false;
#endif
void di_felice_block_base(const DiFelice& law, bool model_b, DragBlock& b, std::size_t nb) {
  di_felice_block(law, model_b, b, nb);
}
template <>
void drag_block<DiFelice, false>(const DiFelice& law, bool model_b, DragBlock& b, std::size_t nb) {
  if (block_avx512)
    di_felice_block_avx512(law, model_b, b, nb);
  else if (block_avx2)
    di_felice_block_avx2(law, model_b, b, nb);
  else
    di_felice_block_base(law, model_b, b, nb);
}

// The relative speed |u - v| and the volume of the block's particles (vectorized; norm() and
// sphere_volume() term by term).
__attribute__((always_inline)) inline void speed_volume_block(DragBlock& b, std::size_t nb) {
  for (std::size_t i = 0; i < nb; ++i) {
    b.w[i] = std::sqrt(b.rx[i] * b.rx[i] + b.ry[i] * b.ry[i] + b.rz[i] * b.rz[i]);
    b.vp[i] = pi * b.d[i] * b.d[i] * b.d[i] / 6.0;
  }
}
#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx2"))) void speed_volume_avx2(DragBlock& b, std::size_t nb) { speed_volume_block(b, nb); }
__attribute__((target("avx512f"))) void speed_volume_avx512(DragBlock& b, std::size_t nb) { speed_volume_block(b, nb); }
#else
void speed_volume_avx512(DragBlock& b, std::size_t nb) { speed_volume_block(b, nb); }
void speed_volume_avx2(DragBlock& b, std::size_t nb) { speed_volume_block(b, nb); }
#endif
void speed_volume_base(DragBlock& b, std::size_t nb) { speed_volume_block(b, nb); }
void speed_volume(DragBlock& b, std::size_t nb) {
  if (block_avx512)
    speed_volume_avx512(b, nb);
  else if (block_avx2)
    speed_volume_avx2(b, nb);
  else
    speed_volume_base(b, nb);
}
template <>
void drag_block<DiFelice, true>(const DiFelice& law, bool model_b, DragBlock& b, std::size_t nb) {
  drag_block<DiFelice, false>(law, model_b, b, nb);  // Di Felice has no polydisperse term
}

// Laws that read DragInput::d_mean (the cell Sauter mean of the previous field).
template <class Law>
inline constexpr bool uses_d_mean = std::is_same_v<Law, Beetstra>;

// D23: sum_d2 / sum_d3 wanted (A-surface, schemes 1/2, d_mean laws); VV: sum_vv wanted
// (schemes 1/2). Moments a scene does not need stay 0.
template <class Law, bool Tri, bool HasDMean, bool D23, bool VV>
__attribute__((always_inline)) inline void deposit_body(const Law& law, Coupling& c, const ParticleStore& store,
                                                        const CellMap& map, const PreviousField& prev,
                                                        const double* eps_f, const Vec3* u_f, const PrevCell* pf,
                                                        MomentAcc* acc, MomentVV* acc_vv) {
  const CouplingParams& P = c.params;
  const std::size_t n = store.n_owned;
  const bool model_b = c.model_b();
  const ParticleWeights& W = c.weights;
  const std::uint32_t* off = W.offset.data();
  const int* wcell = W.cell.data();
  const double* ww = W.w.data();
  double* kk = c.k.data();
  double* ee = c.eps_p.data();
  double* vpp = c.vp.data();
  Vec3* vv = c.v.data();
  const double eps_min = P.eps_min;
  const std::size_t nc = map.n_local;  // acc and acc_vv: nc cells, then kSinks spare records
  const bool single = c.single_rows();
  DragBlock b;  // ~27 KB on the stack, uninitialised
  for (std::size_t p0 = 0; p0 < n; p0 += kBlock) {
    const std::size_t nb = std::min(kBlock, n - p0);
    for (std::size_t i = 0; i < nb; ++i) {
      const std::size_t p = p0 + i;
      const double d = diameter(store, p);
      double eps, dm = 0.0;
      Vec3 u;
      if constexpr (Tri) {
        eps = interpolate_trilinear(map, eps_f, store.x[p], W.home[p]);
        u = interpolate_trilinear(map, u_f, store.x[p], W.home[p]);
      } else {
        // eps = sum_c eps_c w_ic, u = sum_c u_c w_ic, the four sums lane by lane
        const std::uint32_t e0 = off[p], e1 = off[p + 1];
        V4 g = pf[wcell[e0]].e * ww[e0];  // one cell (weight 1): the cell values themselves
        if (single) {                     // every row one entry: g as it is
        } else if (e1 - e0 <= kFixedRow) {
          // branch-free over kFixedRow entries (the row's length is random): those past the
          // row's end (the next rows' or the padding's, ParticleWeights::kRowPad) weigh 0 and
          // add +-0, which leaves the sum's double unchanged (it is never -0 once it holds a
          // product of a weight > 0)
          const std::uint32_t ne = e1 - e0;
#pragma GCC unroll 4
          for (std::uint32_t j = 1; j < kFixedRow; ++j) g += pf[wcell[e0 + j]].e * masked(ww[e0 + j], j, ne);
        } else {
          for (std::uint32_t e = e0 + 1; e < e1; ++e) g += pf[wcell[e]].e * ww[e];
        }
        eps = g[0];
        u = Vec3{g[1], g[2], g[3]};
      }
      if constexpr (HasDMean) {
        for (std::uint32_t e = off[p]; e < off[p + 1]; ++e) dm += prev.d_mean[wcell[e]] * ww[e];
      }
      eps = std::clamp(eps, eps_min, 1.0);
      const Vec3 vel = store.v[p];
      const Vec3 rel = u - vel;
      b.d[i] = d;
      b.eps[i] = eps;
      b.rx[i] = rel.x;
      b.ry[i] = rel.y;
      b.rz[i] = rel.z;
      if constexpr (HasDMean) b.d_mean[i] = dm > 0.0 ? dm : 0.0;
      ee[p] = eps;
      vv[p] = vel;
    }
    speed_volume(b, nb);
    drag_block<Law, HasDMean>(law, model_b, b, nb);
    for (std::size_t i = 0; i < nb; ++i) {
      kk[p0 + i] = b.k[i];
      vpp[p0 + i] = b.vp[i];
    }
    // The scatter by row length: the block's particles listed (without a branch) as rows of
    // 1, 2, 3-4 and more entries, each list swept with its own fixed number of updates (a
    // branch on a row's length would be random; masked updates of every row to 4 entries
    // would do twice the work of the bed's ~1.9 entries per row). A cell gets its particles'
    // terms in list order within a block. (The force sweep, with less work per entry, measured
    // slower with such lists than with its rows masked to 4: 6.3 against 4.3 ns per particle.)
    std::uint16_t* list[4] = {b.list[0], b.list[1], b.list[2], b.list[3]};
    std::size_t nl[4] = {0, 0, 0, 0};
    for (std::size_t i = 0; i < nb; ++i) {
      const std::uint32_t ne = off[p0 + i + 1] - off[p0 + i];
      list[0][nl[0]] = std::uint16_t(i);
      nl[0] += ne == 1;
      list[1][nl[1]] = std::uint16_t(i);
      nl[1] += ne == 2;
      list[2][nl[2]] = std::uint16_t(i);
      nl[2] += (ne == 3) | (ne == 4);
      list[3][nl[3]] = std::uint16_t(i);
      nl[3] += ne > 4;
    }
    // Per entry, the scalar sums' terms: solid_volume += w vp, count += w, sum_k += w k,
    // sum_kv += (w k) v, sum_d2 += (w d) d, sum_d3 += ((w d) d) d, sum_vv += (w vp) v.
    const auto scatter = [&]<int Fixed>(std::size_t i) __attribute__((always_inline)) {
      const std::size_t p = p0 + i;
      const double d = b.d[i];
      const double vp = b.vp[i];
      const double k = b.k[i];
      const Vec3 vel = vv[p];
      const V4 fa = {vp, 1.0, k, vel.x};
      const std::uint32_t e0 = off[p], ne = off[p + 1] - e0;
      // Fixed = 4 (rows of 3 or 4): the entries past the row's end add 0 into one of kSinks
      // spare records (rotating, so that they form no chain of dependent updates).
      const int sink = int(nc + (p & (kSinks - 1)));
      const auto entry = [&](std::uint32_t j) __attribute__((always_inline)) {
        const int cell_j = Fixed == 4 ? pick(wcell[e0 + j], sink, j, ne) : wcell[e0 + j];
        MomentAcc& a = acc[cell_j];
        const double w = Fixed == 4 ? masked(ww[e0 + j], j, ne) : ww[e0 + j];
        const double wk = w * k;
        a.a += V4{w, w, w, wk} * fa;
        if constexpr (D23) {
          const double wd2 = w * d * d;
          a.b += V4{wk * vel.y, wk * vel.z, wd2, wd2 * d};
        } else {
          a.b += V4{wk * vel.y, wk * vel.z, 0.0, 0.0};
        }
        if constexpr (VV) {
          const double wv = w * vp;
          acc_vv[cell_j].v += V4{wv * vel.x, wv * vel.y, wv * vel.z, 0.0};
        }
      };
      if constexpr (Fixed > 0) {
#pragma GCC unroll 4
        for (std::uint32_t j = 0; j < std::uint32_t(Fixed); ++j) entry(j);
      } else {
        for (std::uint32_t j = 0; j < ne; ++j) entry(j);
      }
    };
    for (std::size_t q = 0; q < nl[0]; ++q) scatter.template operator()<1>(list[0][q]);
    for (std::size_t q = 0; q < nl[1]; ++q) scatter.template operator()<2>(list[1][q]);
    for (std::size_t q = 0; q < nl[2]; ++q) scatter.template operator()<4>(list[2][q]);
    for (std::size_t q = 0; q < nl[3]; ++q) scatter.template operator()<0>(list[3][q]);
  }
}

// The sweep in a base and an AVX2 clone (no FMA: the same doubles), chosen once per call.
template <class Law, bool Tri, bool HasDMean, bool D23, bool VV>
void deposit_base(const Law& law, Coupling& c, const ParticleStore& store, const CellMap& map,
                  const PreviousField& prev, const double* eps_f, const Vec3* u_f, const PrevCell* pf, MomentAcc* acc,
                  MomentVV* acc_vv) {
  deposit_body<Law, Tri, HasDMean, D23, VV>(law, c, store, map, prev, eps_f, u_f, pf, acc, acc_vv);
}
#if defined(__x86_64__) && defined(__GNUC__)
template <class Law, bool Tri, bool HasDMean, bool D23, bool VV>
__attribute__((target("avx2"))) void deposit_avx2(const Law& law, Coupling& c, const ParticleStore& store,
                                                  const CellMap& map, const PreviousField& prev, const double* eps_f,
                                                  const Vec3* u_f, const PrevCell* pf, MomentAcc* acc,
                                                  MomentVV* acc_vv) {
  deposit_body<Law, Tri, HasDMean, D23, VV>(law, c, store, map, prev, eps_f, u_f, pf, acc, acc_vv);
}
#endif
template <class Law, bool Tri, bool HasDMean, bool D23, bool VV>
void deposit_impl(const Law& law, Coupling& c, const ParticleStore& store, const CellMap& map,
                  const PreviousField& prev, const double* eps_f, const Vec3* u_f, const PrevCell* pf, MomentAcc* acc,
                  MomentVV* acc_vv) {
#if defined(__x86_64__) && defined(__GNUC__)
  if (block_avx2) {
    deposit_avx2<Law, Tri, HasDMean, D23, VV>(law, c, store, map, prev, eps_f, u_f, pf, acc, acc_vv);
    return;
  }
#endif
  deposit_base<Law, Tri, HasDMean, D23, VV>(law, c, store, map, prev, eps_f, u_f, pf, acc, acc_vv);
}

template <class Law>
void cell_fields_impl(const Law& law, const Coupling& c, const CellMoments& m, const CellMap& map, const Vec3* u_prev,
                      CellFields& out) {
  const CouplingParams& P = c.params;
  const double dv = map.grid.cell_volume();
  const bool model_b = c.model_b();
  for (std::size_t i = 0; i < map.n_local; ++i) {
    double eps = 1.0 - m.solid_volume[i] / dv;
    if (eps < P.eps_min) {
      eps = P.eps_min;
      ++out.n_clipped;
      if (i < map.n_owned) ++out.n_clipped_owned;
    }
    out.eps[i] = eps;
    out.d_mean[i] = m.sum_d2[i] > 0.0 ? m.sum_d3[i] / m.sum_d2[i] : 0.0;
    out.solid_volume[i] = m.solid_volume[i];
    out.count[i] = m.count[i];
    out.sum_d2[i] = m.sum_d2[i];
    out.sum_k[i] = m.sum_k[i];
    out.sum_kv[i] = m.sum_kv[i];
    if (P.scheme == 3) {
      out.beta[i] = m.sum_k[i] / dv;
      out.u_s[i] = m.sum_k[i] > 0.0 ? m.sum_kv[i] / m.sum_k[i] : Vec3{};
    } else if (m.solid_volume[i] > 0.0) {
      // Schemes 1, 2: the cell-average drag of N* = V_s / V(d_32) mean particles.
      const double d32 = out.d_mean[i];
      const Vec3 vbar = m.sum_vv[i] / m.solid_volume[i];
      const Vec3 u = u_prev ? u_prev[i] : Vec3{};
      const DragInput in{d32, eps, norm(u - vbar), d32};
      out.beta[i] = m.solid_volume[i] / sphere_volume(d32) * law_k(law, in, model_b) / dv;
      out.u_s[i] = vbar;
    } else {
      out.beta[i] = 0.0;
      out.u_s[i] = Vec3{};
    }
  }
}

}  // namespace

CouplingParams CouplingParams::from_case(const Case& cs) {
  CCDM_CHECK(cs.gas.has_value(), "coupling: the case has no gas block");
  const Gas& g = *cs.gas;
  CouplingParams p;
  p.rho_g = g.density;
  p.mu = g.viscosity;
  p.gravity = cs.domain.gravity;
  p.formulation = g.formulation;
  p.scheme = g.coupling_scheme;
  p.voidage = g.voidage;
  p.interpolation = g.interpolation == GasInterpolation::trilinear ? Interpolation::trilinear : Interpolation::cell;
  CCDM_CHECK(p.scheme >= 1 && p.scheme <= 3, "coupling: gas.coupling_scheme must be 1, 2 or 3");
  return p;
}

Coupling::Coupling(const Case& cs) : params(CouplingParams::from_case(cs)), law(make_drag_law(*cs.gas)) {}

void CellMoments::reset(std::size_t n) {
  solid_volume.assign(n, 0.0);
  count.assign(n, 0.0);
  sum_d2.assign(n, 0.0);
  sum_d3.assign(n, 0.0);
  sum_k.assign(n, 0.0);
  sum_kv.assign(n, Vec3{});
  sum_vv.assign(n, Vec3{});
}

void deposit(Coupling& c, const ParticleStore& store, const CellMap& map, const PreviousField& prev, CellMoments& out) {
  compute_weights(store, map, c.params.voidage, c.weights);
  const std::size_t n = store.n_owned;
  const std::size_t nc = map.n_local;
  c.k.resize(n);  // every entry is written by the sweep
  c.eps_p.resize(n);
  c.vp.resize(n);
  c.v.resize(n);
  // Missing previous fields: eps = 1, u = 0 (scratch arrays kept in c).
  const double* eps_f = prev.eps;
  const Vec3* u_f = prev.u;
  if (!eps_f) {
    c.scratch_ones.assign(nc, 1.0);
    eps_f = c.scratch_ones.data();
  }
  if (!u_f) {
    c.scratch_zeros.assign(nc, Vec3{});
    u_f = c.scratch_zeros.data();
  }
  // Scratch records, 64-byte aligned inside c.scratch_moments: nc + kSinks MomentAcc (8
  // doubles), nc + kSinks MomentVV and nc PrevCell (4 doubles each).
  static_assert(sizeof(MomentAcc) == 8 * sizeof(double) && sizeof(MomentVV) == 4 * sizeof(double) &&
                sizeof(PrevCell) == 4 * sizeof(double));
  const std::size_t na = nc + kSinks;
  c.scratch_moments.resize(na * 12 + nc * 4 + 8);
  double* base = c.scratch_moments.data();
  base += (64 - reinterpret_cast<std::uintptr_t>(base) % 64) % 64 / sizeof(double);
  const bool tri = c.params.interpolation == Interpolation::trilinear;
  const bool d23 =
      c.params.formulation == Formulation::A_surface || c.params.scheme != 3 || std::holds_alternative<Beetstra>(c.law);
  const bool vv = c.params.scheme != 3;
  std::fill_n(base, na * (vv ? 12 : 8), 0.0);  // the accumulators (sum_vv only when summed)
  auto* acc = reinterpret_cast<MomentAcc*>(base);
  auto* acc_vv = reinterpret_cast<MomentVV*>(base + na * 8);
  auto* pf = reinterpret_cast<PrevCell*>(base + na * 12);
  for (std::size_t i = 0; i < nc; ++i) pf[i].e = V4{eps_f[i], u_f[i].x, u_f[i].y, u_f[i].z};
  std::visit(
      [&](const auto& law) {
        using L = std::decay_t<decltype(law)>;
        // d_mean only for the laws that read it; a missing previous field: none
        const bool has_dm = uses_d_mean<L> && prev.d_mean != nullptr;
        auto run = [&]<bool Tri, bool HasDm>() {
          if (d23 && vv)
            deposit_impl<L, Tri, HasDm, true, true>(law, c, store, map, prev, eps_f, u_f, pf, acc, acc_vv);
          else if (d23)
            deposit_impl<L, Tri, HasDm, true, false>(law, c, store, map, prev, eps_f, u_f, pf, acc, acc_vv);
          else
            deposit_impl<L, Tri, HasDm, false, false>(law, c, store, map, prev, eps_f, u_f, pf, acc, acc_vv);
        };
        if (tri) {
          if (has_dm)
            run.template operator()<true, true>();
          else
            run.template operator()<true, false>();
        } else {
          if (has_dm)
            run.template operator()<false, true>();
          else
            run.template operator()<false, false>();
        }
      },
      c.law);
  out.solid_volume.resize(nc);
  out.count.resize(nc);
  out.sum_d2.resize(nc);
  out.sum_d3.resize(nc);
  out.sum_k.resize(nc);
  out.sum_kv.resize(nc);
  out.sum_vv.resize(nc);
  for (std::size_t i = 0; i < nc; ++i) {
    const MomentAcc& a = acc[i];
    out.solid_volume[i] = a.a[0];
    out.count[i] = a.a[1];
    out.sum_k[i] = a.a[2];
    out.sum_kv[i] = Vec3{a.a[3], a.b[0], a.b[1]};
    out.sum_d2[i] = a.b[2];
    out.sum_d3[i] = a.b[3];
    out.sum_vv[i] = vv ? Vec3{acc_vv[i].v[0], acc_vv[i].v[1], acc_vv[i].v[2]} : Vec3{};
  }
}

void cell_fields(const Coupling& c, const CellMoments& m, const CellMap& map, const Vec3* u_prev, CellFields& out) {
  const std::size_t n = map.n_local;
  CCDM_CHECK(m.solid_volume.size() == n, "coupling: moments and cell map disagree in size");
  // every entry of every field is written below (cell_fields_impl)
  out.eps.resize(n);
  out.beta.resize(n);
  out.u_s.resize(n);
  out.d_mean.resize(n);
  out.solid_volume.resize(n);
  out.count.resize(n);
  out.sum_d2.resize(n);
  out.sum_k.resize(n);
  out.sum_kv.resize(n);
  out.n_clipped = out.n_clipped_owned = 0;
  std::visit([&](const auto& law) { cell_fields_impl(law, c, m, map, u_prev, out); }, c.law);
}

namespace {

// One sweep over the owned particles, the formulation / scheme / interpolation options fixed at
// compile time (the same expressions as the generic loop, so bit-identical results).
template <bool Tri, bool ModelA, bool Surface, bool Scheme2, bool CellDrag>
void particle_forces_impl(const Coupling& c, ParticleStore& store, const CellMap& map, const CellFields& fields,
                          const Vec3* u, const Vec3* grad_p, CellForces& out, ForceReport& rep) {
  const CouplingParams& P = c.params;
  const ParticleWeights& W = c.weights;
  const std::size_t n = store.n_owned;
  const double dv = map.grid.cell_volume();
  const std::uint32_t* off = W.offset.data();
  const int* wcell = W.cell.data();
  const double* ww = W.w.data();
  Vec3* out_drag = out.drag.data();
  Vec3* out_total = out.total.data();
  const double* f_sv = fields.solid_volume.data();
  const double* f_d2 = fields.sum_d2.data();
  const double* f_count = fields.count.data();
  const double* f_beta = fields.beta.data();
  const Vec3* f_us = fields.u_s.data();
  const double rho_g = P.rho_g;
  const Vec3 gravity = P.gravity;
  Vec3 sum_drag{}, sum_total{};
  for (std::size_t p = 0; p < n; ++p) {
    const double d = diameter(store, p);
    const double vp = c.vp[p];  // sphere_volume(d), from the deposit
    const Vec3 vel = c.v[p];
    const double kp = c.k[p];
    const Vec3 buoy = (-rho_g * vp) * gravity;
    // Trilinear values are per particle; they are shared among the cells by the weights
    // only for the per-cell output.
    Vec3 press_tri{}, drag_tri{};
    if constexpr (Tri && ModelA)
      press_tri = -vp * interpolate_trilinear(map, grad_p, store.x[p], W.home[p], &rep.n_interp_missing);
    if constexpr (Tri && !Scheme2)
      drag_tri = kp * (interpolate_trilinear(map, u, store.x[p], W.home[p], &rep.n_interp_missing) - vel);
    Vec3 press{}, drag{};
    for (std::uint32_t e = off[p]; e < off[p + 1]; ++e) {
      const int cell = wcell[e];
      const double w = ww[e];
      Vec3 pc{};  // pressure force on the particle from cell `cell`
      if constexpr (Surface) {
        if (f_d2[cell] > 0.0) pc = (-w * f_sv[cell] * d * d / f_d2[cell]) * grad_p[cell];
      } else if constexpr (ModelA) {
        pc = Tri ? w * press_tri : (-w * vp) * grad_p[cell];
      }
      Vec3 dc{};  // drag on the particle from cell `cell`
      if constexpr (Scheme2) {
        if (f_count[cell] > 0.0) dc = (w * f_beta[cell] * dv / f_count[cell]) * (u[cell] - f_us[cell]);
      } else {
        dc = Tri ? w * drag_tri : (w * kp) * (u[cell] - vel);
      }
      if constexpr (Tri) {  // per-particle values: only the entries know each cell's share
        if constexpr (CellDrag) out_drag[cell] += dc;
        out_total[cell] += dc + pc + w * buoy;
      }
      press += pc;
      drag += dc;
    }
    if constexpr (Tri && ModelA) press = press_tri;  // exact, not re-summed
    if constexpr (Tri && !Scheme2) drag = drag_tri;
    const Vec3 f = buoy + press + drag;
    store.fluid_force[p] = f;
    sum_drag += drag;
    sum_total += f;
  }
  rep.particle_drag += sum_drag;
  rep.particle_total += sum_total;
}

// The sweep with cell values (Interpolation::cell): particle_forces_impl's expressions with the
// cell vectors as 4-double lanes {x, y, z, 0} (U4: u, G4: grad p, S4: u - u_s), the same
// doubles for models A and B with schemes 1 and 3; for A-surface and scheme 2 the cell's factor
// (V_s / S, beta dV / N) is folded into G4, S4 once per cell (the same terms to round-off). The
// per-cell totals are cell_totals'.
template <bool ModelA, bool Surface, bool Scheme2, bool Single>
__attribute__((always_inline)) inline void cell_sweep_body(const Coupling& c, ParticleStore& store, const V4* U4,
                                                           const V4* G4, const V4* S4, ForceReport& rep) {
  const CouplingParams& P = c.params;
  const ParticleWeights& W = c.weights;
  const std::size_t n = store.n_owned;
  const std::uint32_t* off = W.offset.data();
  const int* wcell = W.cell.data();
  const double* ww = W.w.data();
  const double rho_g = P.rho_g;
  const Vec3 gravity = P.gravity;
  Vec3 sum_drag{}, sum_total{};
  for (std::size_t p = 0; p < n; ++p) {
    const double d = diameter(store, p);
    const double vp = c.vp[p];
    const Vec3 vel = c.v[p];
    const double kp = c.k[p];
    const Vec3 buoy = (-rho_g * vp) * gravity;
    const V4 vel4 = {vel.x, vel.y, vel.z, 0.0};
    V4 press4 = {0.0, 0.0, 0.0, 0.0}, drag4 = {0.0, 0.0, 0.0, 0.0};
    // rows of up to kFixedRow entries without a branch on their length (as in the deposit:
    // the entries past the row's end weigh 0 and add +-0 to sums that start at +0)
    const std::uint32_t e0 = off[p], ne = off[p + 1] - e0;
    const auto entry = [&](std::uint32_t j) __attribute__((always_inline)) {
      const int cell = wcell[e0 + j];
      const double w = masked(ww[e0 + j], j, ne);
      if constexpr (Surface) {  // G4 = (V_s / S) grad p per cell (0 where S = 0)
        press4 += (-w * d * d) * G4[cell];
      } else if constexpr (ModelA) {
        press4 += (-w * vp) * G4[cell];
      }
      if constexpr (Scheme2) {  // S4 = (beta dV / N) (u - u_s) per cell (0 where N = 0)
        drag4 += w * S4[cell];
      } else {
        drag4 += (w * kp) * (U4[cell] - vel4);
      }
    };
    if (Single) {  // every row one entry (Coupling::single_rows): no masked entries
      entry(0);
    } else if (ne <= kFixedRow) {
      entry(0);
      entry(1);
      entry(2);
      entry(3);
    } else {
      for (std::uint32_t j = 0; j < ne; ++j) entry(j);
    }
    const Vec3 press{press4[0], press4[1], press4[2]}, drag{drag4[0], drag4[1], drag4[2]};
    const Vec3 f = buoy + press + drag;
    store.fluid_force[p] = f;
    sum_drag += drag;
    sum_total += f;
  }
  rep.particle_drag += sum_drag;
  rep.particle_total += sum_total;
}
template <bool ModelA, bool Surface, bool Scheme2>
void cell_sweep_base(const Coupling& c, ParticleStore& store, const V4* U4, const V4* G4, const V4* S4,
                     ForceReport& rep) {
  if (c.single_rows())
    cell_sweep_body<ModelA, Surface, Scheme2, true>(c, store, U4, G4, S4, rep);
  else
    cell_sweep_body<ModelA, Surface, Scheme2, false>(c, store, U4, G4, S4, rep);
}
#if defined(__x86_64__) && defined(__GNUC__)
template <bool ModelA, bool Surface, bool Scheme2>
__attribute__((target("avx2"))) void cell_sweep_avx2(const Coupling& c, ParticleStore& store, const V4* U4,
                                                     const V4* G4, const V4* S4, ForceReport& rep) {
  if (c.single_rows())
    cell_sweep_body<ModelA, Surface, Scheme2, true>(c, store, U4, G4, S4, rep);
  else
    cell_sweep_body<ModelA, Surface, Scheme2, false>(c, store, U4, G4, S4, rep);
}
#endif
template <bool ModelA, bool Surface, bool Scheme2>
void cell_sweep(const Coupling& c, ParticleStore& store, const CellMap& map, const CellFields& fields, const Vec3* u,
                const Vec3* grad_p, ForceReport& rep) {
  const std::size_t nl = map.n_local;
  // U4, G4, S4 side by side in one 32-byte-aligned scratch array
  c.scratch_forces.resize(nl * 12 + 4);  // each array read below is written in full first
  double* base = c.scratch_forces.data();
  base += (32 - reinterpret_cast<std::uintptr_t>(base) % 32) % 32 / sizeof(double);
  V4* U4 = reinterpret_cast<V4*>(base);
  V4* G4 = U4 + nl;
  V4* S4 = G4 + nl;
  for (std::size_t i = 0; i < nl; ++i) U4[i] = V4{u[i].x, u[i].y, u[i].z, 0.0};
  const double dv = map.grid.cell_volume();
  // The per-cell factors of the sweep's terms (the divisions once per cell, not per entry):
  // A-surface's share V_s,c / S_c of the dynamic pressure force, scheme 2's beta_c dV / N_c.
  if constexpr (Surface)
    for (std::size_t i = 0; i < nl; ++i) {
      const double f = fields.sum_d2[i] > 0.0 ? fields.solid_volume[i] / fields.sum_d2[i] : 0.0;
      G4[i] = f * V4{grad_p[i].x, grad_p[i].y, grad_p[i].z, 0.0};
    }
  else if constexpr (ModelA)
    for (std::size_t i = 0; i < nl; ++i) G4[i] = V4{grad_p[i].x, grad_p[i].y, grad_p[i].z, 0.0};
  if constexpr (Scheme2)
    for (std::size_t i = 0; i < nl; ++i) {
      const Vec3 s = u[i] - fields.u_s[i];
      const double f = fields.count[i] > 0.0 ? fields.beta[i] * dv / fields.count[i] : 0.0;
      S4[i] = f * V4{s.x, s.y, s.z, 0.0};
    }
#if defined(__x86_64__) && defined(__GNUC__)
  if (block_avx2) {
    cell_sweep_avx2<ModelA, Surface, Scheme2>(c, store, U4, G4, S4, rep);
    return;
  }
#endif
  cell_sweep_base<ModelA, Surface, Scheme2>(c, store, U4, G4, S4, rep);
}

// With cell values (Interpolation::cell) every term of a particle's force from cell c is the
// weight w_ic times a cell quantity times a per-particle factor, so the sum over a cell's
// particles is a moment the deposit has already summed (over all ranks, ghosts included):
//   buoyancy   sum_i w_ic (-rho_g V_i g)                        = -rho_g V_s,c g
//   pressure   A: sum_i w_ic (-V_i grad p_c)                    = -V_s,c grad p_c
//              A-surface: sum_i w_ic (-V_s,c d_i^2 / S_c) grad p_c = -V_s,c grad p_c (S_c > 0)
//   drag       schemes 1, 3: sum_i w_ic k_i (u_c - v_i)          = K_c u_c - (K v)_c
//              scheme 2: sum_i w_ic beta_c dV (u_c - u_s,c) / N_c  = beta_c dV (u_c - u_s,c)
// The owned cells get the whole cell's force from these (the ghosts 0: the owners' sums are
// complete), with no update per weight entry in the particle sweep. Equal to the sum of the
// per-entry terms to round-off.
void cell_totals(const Coupling& c, const CellMap& map, const CellFields& fields, const Vec3* u, const Vec3* grad_p,
                 CellForces& out, bool cell_drag) {
  const CouplingParams& P = c.params;
  const double dv = map.grid.cell_volume();
  const bool model_a = P.formulation == Formulation::A;
  const bool surface = P.formulation == Formulation::A_surface;
  for (std::size_t i = 0; i < map.n_owned; ++i) {
    const double sv = fields.solid_volume[i];
    const Vec3 buoy = (-P.rho_g * sv) * P.gravity;
    Vec3 press{};
    if (model_a || (surface && fields.sum_d2[i] > 0.0)) press = -sv * grad_p[i];
    Vec3 drag{};
    if (P.scheme == 2) {
      if (fields.count[i] > 0.0) drag = (fields.beta[i] * dv) * (u[i] - fields.u_s[i]);
    } else {
      drag = fields.sum_k[i] * u[i] - fields.sum_kv[i];
    }
    out.total[i] = buoy + press + drag;
    if (cell_drag) out.drag[i] = drag;
  }
}

}  // namespace

ForceReport particle_forces(const Coupling& c, ParticleStore& store, const CellMap& map, const CellFields& fields,
                            const Vec3* u, const Vec3* grad_p, CellForces& out, bool cell_drag) {
  const CouplingParams& P = c.params;
  const ParticleWeights& W = c.weights;
  const std::size_t n = store.n_owned;
  CCDM_CHECK(W.size() == n && c.k.size() == n && c.vp.size() == n,
             "coupling: particles changed between deposit and particle_forces");
  const double dv = map.grid.cell_volume();
  if (cell_drag)
    out.drag.assign(map.n_local, Vec3{});
  else
    out.drag.clear();
  out.total.assign(map.n_local, Vec3{});
  ForceReport rep;
  const bool tri = P.interpolation == Interpolation::trilinear;
  const bool model_a = P.formulation == Formulation::A;
  const bool surface = P.formulation == Formulation::A_surface;
  const bool scheme2 = P.scheme == 2;
  // The one dispatch of the sweep: 2 x 3 x 2 instantiations.
  auto run = [&]<bool Tri, bool ModelA, bool Surface>() {
    auto go = [&]<bool Scheme2>() {
      if constexpr (!Tri)
        cell_sweep<ModelA, Surface, Scheme2>(c, store, map, fields, u, grad_p, rep);
      else if (cell_drag)
        particle_forces_impl<Tri, ModelA, Surface, Scheme2, true>(c, store, map, fields, u, grad_p, out, rep);
      else
        particle_forces_impl<Tri, ModelA, Surface, Scheme2, false>(c, store, map, fields, u, grad_p, out, rep);
    };
    if (scheme2)
      go.template operator()<true>();
    else
      go.template operator()<false>();
  };
  auto by_form = [&]<bool Tri>() {
    if (model_a)
      run.template operator()<Tri, true, false>();
    else if (surface)
      run.template operator()<Tri, false, true>();
    else
      run.template operator()<Tri, false, false>();
  };
  if (tri)
    by_form.template operator()<true>();
  else
    by_form.template operator()<false>();
  if (!tri) {
    CCDM_CHECK(fields.sum_k.size() >= map.n_owned && fields.sum_kv.size() >= map.n_owned,
               "coupling: particle_forces needs the cell fields of cell_fields (sum_k, sum_kv)");
    cell_totals(c, map, fields, u, grad_p, out, cell_drag);
  }
  for (std::size_t i = 0; i < map.n_owned; ++i) rep.gas_drag += (fields.beta[i] * dv) * (u[i] - fields.u_s[i]);
  return rep;
}

std::string describe(const Coupling& c) {
  const CouplingParams& P = c.params;
  const char* form = P.formulation == Formulation::A           ? "A"
                     : P.formulation == Formulation::A_surface ? "A-surface"
                                                               : "B";
  std::string s = "coupling: formulation ";
  s += form;
  s += ", scheme " + std::to_string(P.scheme) + ", drag " +
       std::string(std::visit(
           [](const auto& l) -> std::string_view {
             using L = std::decay_t<decltype(l)>;
             if constexpr (std::is_same_v<L, DiFelice>)
               return l.form == DiFeliceForm::original ? "di-felice (original)" : "di-felice (feng2004)";
             else if constexpr (std::is_same_v<L, ErgunWenYu>)
               return "ergun-wen-yu";
             else if constexpr (std::is_same_v<L, KochHill>)
               return "koch-hill";
             else if constexpr (std::is_same_v<L, Beetstra>)
               return "beetstra";
             else
               return "schiller-naumann";
           },
           c.law));
  s += P.voidage == VoidageMethod::divided ? ", voidage divided" : ", voidage centroid";
  s += P.interpolation == Interpolation::cell ? ", interpolation cell" : ", interpolation trilinear";
  return s;
}

}  // namespace ccdm::coupling
