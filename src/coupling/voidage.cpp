// Particle-to-cell weights: centroid and exact divided (see include/ccdm/coupling/voidage.hpp).
#include "ccdm/coupling/voidage.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>

#if defined(__x86_64__) && defined(__GNUC__)
// GCC 12's intrinsics pass _mm512_undefined_pd() as the unused source of unmasked
// operations (min, max, roundscale), which -Wmaybe-uninitialized reports at every use.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>
#endif

#include "ccdm/core/error.hpp"
#include "ccdm/coupling/sphere_box.hpp"
#include "vector_math.hpp"

namespace ccdm::coupling {
namespace {

constexpr int max_span = 4;  // cells per axis a sphere may overlap

struct AxisSpan {
  int first = 0;                          // index of the first cell (unwrapped)
  int m = 1;                              // number of cells
  std::array<double, max_span + 1> edge;  // cell edges relative to the centre, edge[0] = -inf
};

// The grid constants of a sweep, computed once (the same expressions as CellGrid::spacing,
// so every derived index and edge is bit-identical to the per-call computation).
struct Axes {
  double lo[3], h[3], inv_h[3];
  int n[3];
  bool periodic[3];
  bool any_periodic;
  const int* local_of_global;
  int drop_pref = 1;  // the axis fast_row leaves out when it may: a one-cell axis if there is one
  explicit Axes(const CellMap& map)
      : any_periodic(map.periodic[0] || map.periodic[1] || map.periodic[2]), local_of_global(map.local_of_global) {
    const CellGrid& g = map.grid;
    const Vec3 sp = g.spacing();
    for (int a = 0; a < 3; ++a) {
      lo[a] = g.lo[a];
      h[a] = sp[a];
      inv_h[a] = 1.0 / sp[a];
      n[a] = g.n[a];
      periodic[a] = map.periodic[a];
    }
    for (int a = 2; a >= 0; --a)
      if (n[a] == 1) drop_pref = a;
  }
  // CellMap::local(i, j, k) (periodic wrap; indices are at most a few cells out of range).
  int local(int i, int j, int k) const {
    if (!any_periodic) {
      if (i < 0 || i >= n[0] || j < 0 || j >= n[1] || k < 0 || k >= n[2]) return -1;
      const std::int64_t gi = i + std::int64_t(n[0]) * (j + std::int64_t(n[1]) * k);
      return local_of_global ? local_of_global[gi] : int(gi);
    }
    int c[3] = {i, j, k};
    for (int a = 0; a < 3; ++a) {
      if (periodic[a]) {
        while (c[a] < 0) c[a] += n[a];
        while (c[a] >= n[a]) c[a] -= n[a];
      }
      if (c[a] < 0 || c[a] >= n[a]) return -1;
    }
    const std::int64_t gi = c[0] + std::int64_t(n[0]) * (c[1] + std::int64_t(n[1]) * c[2]);
    return local_of_global ? local_of_global[gi] : int(gi);
  }
  // CellGrid::ijk_of (clamped into the grid).
  int home_index(int a, double x) const { return std::clamp(int((x - lo[a]) / h[a]), 0, n[a] - 1); }
};

// int(std::floor(q)) for |q| < 2^31 (std::floor is a library call without SSE4.1).
// Appends weight v of cell c to the row starting at row0, or adds it to an entry of the same
// cell when `may_repeat` (a periodic wrap or a fold can map two cuts onto one cell; distinct
// cells otherwise have distinct local indices, so the search would find nothing).
inline void add_weight(ParticleWeights& out, std::size_t row0, int c, double v, bool may_repeat) {
  if (may_repeat)
    for (std::size_t e = row0; e < out.cell.size(); ++e)
      if (out.cell[e] == c) {
        out.w[e] += v;
        return;
      }
  out.cell.push_back(c);
  out.w.push_back(v);
}

inline int floor_int(double q) {
  const int i = int(q);
  return i - int(q < double(i));  // branch-free
}

// The cells a sphere overlaps along axis a: [first, first + m). Along a non-periodic axis with
// one cell (the quasi-2D bed's thickness) that is the cell, without arithmetic. The index uses
// the reciprocal spacing (a multiplication instead of a division); at an exact edge it may
// name one cell more or less than the division would, which only adds or drops a cell of
// zero (round-off) volume: the volumes themselves come from the edges below.
inline void axis_range(const Axes& g, int a, double xc, double r, int& first, int& m) {
  if (g.n[a] == 1 && !g.periodic[a]) {
    first = 0;
    m = 1;
    return;
  }
  int i0 = floor_int((xc - r - g.lo[a]) * g.inv_h[a]);
  int i1 = floor_int((xc + r - g.lo[a]) * g.inv_h[a]);
  if (!g.periodic[a]) {
    i0 = std::clamp(i0, 0, g.n[a] - 1);
    i1 = std::clamp(i1, 0, g.n[a] - 1);
  }
  first = i0;
  m = i1 - i0 + 1;
  CCDM_CHECK(m <= max_span, "voidage: a particle of diameter " + std::to_string(2 * r) +
                                " m spans more than 4 CFD cells along an axis; use coarser gas.cells");
}

// Cell edges of the range relative to the centre, edge[0] = -inf, edge[m] = +inf.
inline AxisSpan axis_edges(const Axes& g, int a, double xc, int first, int m) {
  AxisSpan s;
  s.first = first;
  s.m = m;
  s.edge[0] = -inf;
  for (int k = 1; k < m; ++k) s.edge[k] = g.lo[a] + (first + k) * g.h[a] - xc;
  s.edge[m] = inf;
  return s;
}

// lattice_only: every divided sphere through the general 3D lattice (the reference the
// closed-form paths are tested against).
void sphere_weights_impl(const Axes& map, VoidageMethod method, const Vec3& x, double r, ParticleWeights& out,
                         bool lattice_only = false) {
  const std::size_t row0 = out.cell.size();
  auto finish = [&] { out.offset.push_back(std::uint32_t(out.cell.size())); };
  if (method == VoidageMethod::centroid) {
    const int home = map.local(map.home_index(0, x.x), map.home_index(1, x.y), map.home_index(2, x.z));
    CCDM_CHECK(home >= 0, "coupling: a particle's own cell is not a local cell of this rank");
    out.home.push_back(home);
    out.cell.push_back(home);
    out.w.push_back(1.0);
    return finish();
  }
  int first[3], m[3];
  for (int a = 0; a < 3; ++a) axis_range(map, a, x[a], r, first[a], m[a]);
  // The home cell (CellGrid::ijk_of): along an axis the sphere does not cut, with its one
  // cell index in range, that index IS the centre's (x - r <= x <= x + r and the rounded
  // (. - lo) / h is monotone), which spares the division.
  int hi3[3];
  for (int a = 0; a < 3; ++a)
    hi3[a] = (m[a] == 1 && first[a] >= 0 && first[a] < map.n[a]) ? first[a] : map.home_index(a, x[a]);
  const int home = map.local(hi3[0], hi3[1], hi3[2]);
  CCDM_CHECK(home >= 0, "coupling: a particle's own cell is not a local cell of this rank");
  out.home.push_back(home);
  if (m[0] * m[1] * m[2] == 1 && !lattice_only) {
    // The fast path (a sphere inside one cell: no overlap geometry). hi3 == the span's cell
    // unless a periodic index is out of range (then wrap it).
    const bool same = hi3[0] == first[0] && hi3[1] == first[1] && hi3[2] == first[2];
    const int c = same ? home : map.local(first[0], first[1], first[2]);
    out.cell.push_back(c >= 0 ? c : home);
    out.w.push_back(1.0);
    return finish();
  }
  AxisSpan s[3];
  for (int a = 0; a < 3; ++a) {
    if (m[a] > 1) {
      s[a] = axis_edges(map, a, x[a], first[a], m[a]);
    } else {
      s[a].first = first[a];
      s[a].m = 1;
      s[a].edge[0] = -inf;
      s[a].edge[1] = inf;
    }
  }
  // At most two axes cut (always on a grid with one cell through an axis, and for most
  // particles smaller than a cell): closed forms only, on the 2D (or 1D) lattice of the cut
  // axes' edges. The same G values, inclusion-exclusion terms and summation order as the
  // general 3D lattice below (its terms on an uncut axis are exact zeros), so the weights
  // are bit-identical (the unit test CouplingVoidage.FastPathsEqualTheLattice checks it).
  int cut[3], ncut = 0;
  for (int a = 0; a < 3; ++a)
    if (s[a].m > 1) cut[ncut++] = a;
  int idx[3] = {s[0].first, s[1].first, s[2].first};
  double total = 0.0;
  bool folded = false;
  // Appends volume v of cell idx (folded into the home cell when not local); `repeat`: the
  // cell may already be in the row (the 3D lattice always checks).
  auto emit = [&](double v, bool repeat) {
    int c = map.local(idx[0], idx[1], idx[2]);
    if (c < 0) {
      c = home;
      ++out.n_folded;
      folded = true;
    }
    add_weight(out, row0, c, v, repeat || map.any_periodic || folded);
    total += v;
  };
  auto normalise = [&] {
    for (std::size_t e = row0; e < out.w.size(); ++e) out.w[e] /= total;
    finish();
  };
  if (!lattice_only && ncut == 1) {
    // One cut axis: G is the cap below each edge, a cell the difference of two caps.
    const int a0 = cut[0], m0 = s[a0].m;
    const double* edge = s[a0].edge.data();
    const double vball = sphere_cap_volume_below(r, inf);
    double g_lo = 0.0;
    for (int i = 0; i < m0; ++i) {
      const double g_hi = i + 1 < m0 ? sphere_cap_volume_below(r, edge[i + 1]) : vball;
      const double v = g_hi - g_lo;
      g_lo = g_hi;
      if (!(v > 0.0)) continue;
      idx[a0] = s[a0].first + i;
      emit(v, false);
    }
    return normalise();
  }
  if (!lattice_only && ncut == 2) {
    const int a0 = cut[0], a1 = cut[1];
    const int m0 = s[a0].m, m1 = s[a1].m;
    double G[max_span + 1][max_span + 1];  // G[i][k]: edges i of a0, k of a1 (0: -inf)
    for (int i = 0; i <= m0; ++i) G[i][0] = 0.0;
    for (int k = 1; k <= m1; ++k) G[0][k] = 0.0;
    for (int i = 1; i <= m0; ++i)
      for (int k = 1; k <= m1; ++k) G[i][k] = sphere_corner_volume_2(r, s[a0].edge[i], s[a1].edge[k]);
    for (int i = 0; i < m0; ++i) {
      idx[a0] = s[a0].first + i;
      for (int k = 0; k < m1; ++k) {
        const double v = G[i + 1][k + 1] - G[i][k + 1] - G[i + 1][k] + G[i][k];
        if (!(v > 0.0)) continue;
        idx[a1] = s[a1].first + k;
        emit(v, false);
      }
    }
    return normalise();
  }
  // G on the lattice of edges, then cell volumes by inclusion-exclusion.
  constexpr int ne = max_span + 1;
  double G[ne][ne][ne];
  for (int i = 0; i <= s[0].m; ++i)
    for (int j = 0; j <= s[1].m; ++j)
      for (int k = 0; k <= s[2].m; ++k)
        G[i][j][k] =
            (i == 0 || j == 0 || k == 0) ? 0.0 : sphere_corner_volume(r, s[0].edge[i], s[1].edge[j], s[2].edge[k]);
  for (int i = 0; i < s[0].m; ++i)
    for (int j = 0; j < s[1].m; ++j)
      for (int k = 0; k < s[2].m; ++k) {
        double v = G[i + 1][j + 1][k + 1] - G[i][j + 1][k + 1] - G[i + 1][j][k + 1] - G[i + 1][j + 1][k] +
                   G[i][j][k + 1] + G[i][j + 1][k] + G[i + 1][j][k] - G[i][j][k];
        if (!(v > 0.0)) continue;  // empty corner cells (and round-off negatives)
        idx[0] = s[0].first + i;
        idx[1] = s[1].first + j;
        idx[2] = s[2].first + k;
        emit(v, true);  // duplicates come from a periodic wrap onto the same cell, or from folding
      }
  normalise();
}

}  // namespace

void sphere_weights(const CellMap& map, VoidageMethod method, const Vec3& x, double r, ParticleWeights& out) {
  sphere_weights_impl(Axes(map), method, x, r, out);
}

void sphere_weights_lattice(const CellMap& map, const Vec3& x, double r, ParticleWeights& out) {
  sphere_weights_impl(Axes(map), VoidageMethod::divided, x, r, out, true);
}

namespace {

// Particle p through the general path (sphere_weights_impl into the scratch table `one`), its
// row copied to entry e of `out` (which has room for it); returns the entry after the row.
std::size_t general_row(const Axes& g, VoidageMethod method, const ParticleStore& store, std::size_t p,
                        ParticleWeights& one, ParticleWeights& out, std::size_t e) {
  one.clear();
  sphere_weights_impl(g, method, store.x[p], store.radius[p], one);
  out.home[p] = one.home[0];
  out.n_folded += one.n_folded;
  std::copy(one.cell.begin(), one.cell.end(), out.cell.begin() + std::ptrdiff_t(e));
  std::copy(one.w.begin(), one.w.end(), out.w.begin() + std::ptrdiff_t(e));
  return e + one.cell.size();
}

// The row of one sphere written straight into the CSR arrays (no push_back) for the spheres
// that are most of a bed: a non-periodic grid, at most two cells along every axis, at most two
// cut axes, every cell of the row local (else -1: the general path, sphere_weights_impl).
// Branch-light: the weights are unit-ball fractions in closed form,
//   F_a = (1 + t_a)^2 (2 - t_a) / 4   (the cap below the cut t_a = (edge - x_a) / r; 1 if uncut)
//   G   = the wedge fraction below both cuts (sphere_wedge_fraction), F_0 F_1 if fewer than two
// and the four candidate cells (lo/hi along the two axes) get G, F_0 - G, F_1 - G and
// (1 - F_0) - (F_1 - G) (exact zeros for the cells an uncut axis does not reach); entries of
// zero (or round-off negative) weight are compacted away without a branch. The weights equal
// the lattice's (cell volumes by inclusion-exclusion of G) to round-off, not bit for bit; the
// unit test CouplingVoidage.BatchEqualsSphereBySphere bounds the difference. `cell` and `w`
// must have room for 4 entries.
inline int fast_row(const Axes& g, VoidageMethod method, const Vec3& x, double r, int* cell, double* w, int& home) {
  if (method == VoidageMethod::centroid) {
    home = g.local(g.home_index(0, x.x), g.home_index(1, x.y), g.home_index(2, x.z));
    if (home < 0) return -1;
    cell[0] = home;
    w[0] = 1.0;
    return 1;
  }
  const double inv_r = 1.0 / r;
  int i0[3], hi3[3];
  bool cut[3];
  double t[3];
  for (int a = 0; a < 3; ++a) {
    if (g.n[a] == 1) {  // non-periodic axis of one cell: the whole extent
      i0[a] = hi3[a] = 0;
      cut[a] = false;
      t[a] = 1.0;
      continue;
    }
    const int lo = std::clamp(floor_int((x[a] - r - g.lo[a]) * g.inv_h[a]), 0, g.n[a] - 1);
    const int hi = std::clamp(floor_int((x[a] + r - g.lo[a]) * g.inv_h[a]), 0, g.n[a] - 1);
    if (hi - lo > 1) return -1;
    i0[a] = lo;
    cut[a] = hi != lo;
    // the centre's cell: along an uncut axis the one index (see sphere_weights_impl)
    hi3[a] = cut[a] ? g.home_index(a, x[a]) : lo;
    t[a] = cut[a] ? std::clamp((g.lo[a] + hi * g.h[a] - x[a]) * inv_r, -1.0, 1.0) : 1.0;
  }
  home = g.local(hi3[0], hi3[1], hi3[2]);
  if (home < 0) return -1;
  if (cut[0] && cut[1] && cut[2]) return -1;
  // the two axes (a0 < a1) that carry the cuts; the third is uncut
  const int drop = !cut[g.drop_pref] ? g.drop_pref : (!cut[2] ? 2 : (!cut[1] ? 1 : 0));
  const int a0 = drop == 0 ? 1 : 0, a1 = drop == 2 ? 1 : 2;
  const double f0 = 0.25 * (1.0 + t[a0]) * (1.0 + t[a0]) * (2.0 - t[a0]);
  const double f1 = 0.25 * (1.0 + t[a1]) * (1.0 + t[a1]) * (2.0 - t[a1]);
  const double gw = cut[a0] && cut[a1] ? sphere_wedge_fraction(t[a0], t[a1]) : f0 * f1;
  const double w_hl = f1 - gw;
  const double wv[4] = {gw, f0 - gw, w_hl, (1.0 - f0) - w_hl};
  // global indices of the candidates: (lo, lo), (lo, hi), (hi, lo), (hi, hi) along (a0, a1)
  const std::int64_t stride[3] = {1, std::int64_t(g.n[0]), std::int64_t(g.n[0]) * g.n[1]};
  const std::int64_t base = i0[0] + stride[1] * i0[1] + stride[2] * i0[2];
  const std::int64_t s0 = cut[a0] ? stride[a0] : 0, s1 = cut[a1] ? stride[a1] : 0;
  const std::int64_t gi[4] = {base, base + s1, base + s0, base + s0 + s1};
  int ne = 0;
  bool missing = false;
  for (int k = 0; k < 4; ++k) {
    const int c = g.local_of_global ? g.local_of_global[gi[k]] : int(gi[k]);
    const bool keep = wv[k] > 0.0;
    missing |= keep && c < 0;
    cell[ne] = c;
    w[ne] = wv[k];
    ne += keep ? 1 : 0;
  }
  return missing ? -1 : ne;
}

// The rows end at entry e: kRowPad zero entries after them (ParticleWeights::kRowPad).
void pad_rows(ParticleWeights& out, std::size_t e) {
  out.cell.resize(e + ParticleWeights::kRowPad);
  out.w.resize(e + ParticleWeights::kRowPad);
  std::fill(out.cell.begin() + std::ptrdiff_t(e), out.cell.end(), 0);
  std::fill(out.w.begin() + std::ptrdiff_t(e), out.w.end(), 0.0);
}

// --- Quasi-2D grids: the divided rows of a block of spheres in vector-friendly passes ---
// On a non-periodic grid with one axis of a single cell (the paper's bed) every sphere is cut
// along the same two axes at most, so the arithmetic of fast_row runs over a block of spheres
// as straight-line loops (indices as doubles; no calls, no branches) that the compiler
// vectorizes, in an AVX2 clone when the CPU has it (the same IEEE operations without FMA, so
// the same doubles as the scalar clone and as fast_row). Then the wedges of the spheres cut
// twice (sphere_wedge_fractions: four at a time with AVX2, libmvec's acos / atan, equal to the
// scalar form to round-off) and the CSR rows (scalar compaction). A sphere the block cannot take (more
// than two cells along an axis, a cell off the rank) goes through sphere_weights_impl.
constexpr std::size_t kWBlock = 256;

// Arrays of the block kWStride doubles apart: with a power-of-two stride (2 KB) the loads and
// stores of one sphere would alias modulo 4 KB and stall the vector loops.
constexpr std::size_t kWStride = kWBlock + 8;
struct WeightBlock {
  double xa[kWStride], xb[kWStride], r[kWStride];                 // the two cut axes' coordinates, radius
  double la[kWStride], ha[kWStride], lb[kWStride], hb[kWStride];  // first / last cell (clamped)
  double ca[kWStride], cb[kWStride];                              // the centre's cell
  double ta[kWStride], tb[kWStride];                              // cut offsets / r (1: no cut)
  double fa[kWStride], fb[kWStride], g[kWStride];                 // cap fractions below the cuts, corner
  // the row: weights and global indices of the candidate cells (lo, lo), (lo, hi), (hi, lo),
  // (hi, hi) along the two axes, the centre's cell, the span beyond two cells (> 0: general path)
  double w[4][kWStride], gi[4][kWStride], home[kWStride], over[kWStride];
};

// The rows of a block from its cuts and corners: arithmetic only (vectorized by the compiler).
// ha - la is 0 or 1 when the span fits (else `over` > 0 and the row is not used).
__attribute__((always_inline)) inline void block_rows_body(WeightBlock& b, std::size_t nb, double sa, double sb) {
  for (std::size_t i = 0; i < nb; ++i) {
    const double da = b.ha[i] - b.la[i], db = b.hb[i] - b.lb[i];
    const double g = b.g[i], w_hl = b.fb[i] - g;
    b.w[0][i] = g;
    b.w[1][i] = b.fa[i] - g;
    b.w[2][i] = w_hl;
    b.w[3][i] = (1.0 - b.fa[i]) - w_hl;
    const double base = b.la[i] * sa + b.lb[i] * sb, s0 = da * sa, s1 = db * sb;
    b.gi[0][i] = base;
    b.gi[1][i] = base + s1;
    b.gi[2][i] = base + s0;
    b.gi[3][i] = base + s0 + s1;
    b.home[i] = b.ca[i] * sa + b.cb[i] * sb;
    b.over[i] = std::max(da, db) - 1.0;
  }
}
void block_rows_base(WeightBlock& b, std::size_t nb, double sa, double sb) { block_rows_body(b, nb, sa, sb); }
#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx512f"))) void block_rows_avx512(WeightBlock& b, std::size_t nb, double sa, double sb) {
  block_rows_body(b, nb, sa, sb);
}
#else
void block_rows_avx512(WeightBlock& b, std::size_t nb, double sa, double sb) { block_rows_body(b, nb, sa, sb); }
#endif

struct BlockAxes {
  double lo[2], h[2], inv_h[2], nm1[2];
};

// Spheres [i0, nb) of the block, one at a time.
void block_cuts_scalar(const BlockAxes& A, WeightBlock& b, std::size_t i0, std::size_t nb) {
  for (std::size_t i = i0; i < nb; ++i) {
    const double r = b.r[i], inv_r = 1.0 / r;
    const double xa = b.xa[i], xb = b.xb[i];
    // clamped into the grid (std::max(0.0, NaN) is 0: a NaN position names cell 0)
    const double la = std::min(std::max(0.0, std::floor((xa - r - A.lo[0]) * A.inv_h[0])), A.nm1[0]);
    const double ha = std::min(std::max(0.0, std::floor((xa + r - A.lo[0]) * A.inv_h[0])), A.nm1[0]);
    const double lb = std::min(std::max(0.0, std::floor((xb - r - A.lo[1]) * A.inv_h[1])), A.nm1[1]);
    const double hb = std::min(std::max(0.0, std::floor((xb + r - A.lo[1]) * A.inv_h[1])), A.nm1[1]);
    const double ca = std::min(std::max(0.0, std::trunc((xa - A.lo[0]) / A.h[0])), A.nm1[0]);
    const double cb = std::min(std::max(0.0, std::trunc((xb - A.lo[1]) / A.h[1])), A.nm1[1]);
    const bool cut_a = ha > la, cut_b = hb > lb;
    const double ta = cut_a ? std::min(std::max(-1.0, (A.lo[0] + ha * A.h[0] - xa) * inv_r), 1.0) : 1.0;
    const double tb = cut_b ? std::min(std::max(-1.0, (A.lo[1] + hb * A.h[1] - xb) * inv_r), 1.0) : 1.0;
    const double fa = 0.25 * (1.0 + ta) * (1.0 + ta) * (2.0 - ta);
    const double fb = 0.25 * (1.0 + tb) * (1.0 + tb) * (2.0 - tb);
    b.la[i] = la;
    b.ha[i] = ha;
    b.lb[i] = lb;
    b.hb[i] = hb;
    b.ca[i] = cut_a ? ca : la;
    b.cb[i] = cut_b ? cb : lb;
    b.ta[i] = ta;
    b.tb[i] = tb;
    b.fa[i] = fa;
    b.fb[i] = fb;
    b.g[i] = fa * fb;
  }
}

#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx2"))) inline __m256d clamp_cell(__m256d q, __m256d zero, __m256d nm1) {
  return _mm256_min_pd(_mm256_max_pd(q, zero), nm1);
}
// The same operations four spheres at a time (max_pd(v, 0) is 0 for a NaN v, as std::max(0.0, v)).
__attribute__((target("avx2"))) void block_cuts_avx2(const BlockAxes& A, WeightBlock& b, std::size_t nb) {
  const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0), mone = _mm256_set1_pd(-1.0);
  const __m256d two = _mm256_set1_pd(2.0), quarter = _mm256_set1_pd(0.25);
  __m256d lo[2], h[2], ih[2], nm1[2];
  for (int k = 0; k < 2; ++k) {
    lo[k] = _mm256_set1_pd(A.lo[k]);
    h[k] = _mm256_set1_pd(A.h[k]);
    ih[k] = _mm256_set1_pd(A.inv_h[k]);
    nm1[k] = _mm256_set1_pd(A.nm1[k]);
  }
  std::size_t i = 0;
  for (; i + 4 <= nb; i += 4) {
    const __m256d r = _mm256_loadu_pd(b.r + i), inv_r = _mm256_div_pd(one, r);
    const __m256d x[2] = {_mm256_loadu_pd(b.xa + i), _mm256_loadu_pd(b.xb + i)};
    __m256d l[2], hi[2], c[2], t[2], f[2];
    for (int k = 0; k < 2; ++k) {
      l[k] =
          clamp_cell(_mm256_floor_pd(_mm256_mul_pd(_mm256_sub_pd(_mm256_sub_pd(x[k], r), lo[k]), ih[k])), zero, nm1[k]);
      hi[k] =
          clamp_cell(_mm256_floor_pd(_mm256_mul_pd(_mm256_sub_pd(_mm256_add_pd(x[k], r), lo[k]), ih[k])), zero, nm1[k]);
      const __m256d cc = clamp_cell(
          _mm256_round_pd(_mm256_div_pd(_mm256_sub_pd(x[k], lo[k]), h[k]), _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC),
          zero, nm1[k]);
      const __m256d cut = _mm256_cmp_pd(hi[k], l[k], _CMP_GT_OQ);
      const __m256d tt = _mm256_min_pd(
          _mm256_max_pd(_mm256_mul_pd(_mm256_sub_pd(_mm256_add_pd(lo[k], _mm256_mul_pd(hi[k], h[k])), x[k]), inv_r),
                        mone),
          one);
      c[k] = _mm256_blendv_pd(l[k], cc, cut);
      t[k] = _mm256_blendv_pd(one, tt, cut);
      const __m256d t1 = _mm256_add_pd(one, t[k]);
      f[k] = _mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(quarter, t1), t1), _mm256_sub_pd(two, t[k]));
    }
    _mm256_storeu_pd(b.la + i, l[0]);
    _mm256_storeu_pd(b.ha + i, hi[0]);
    _mm256_storeu_pd(b.lb + i, l[1]);
    _mm256_storeu_pd(b.hb + i, hi[1]);
    _mm256_storeu_pd(b.ca + i, c[0]);
    _mm256_storeu_pd(b.cb + i, c[1]);
    _mm256_storeu_pd(b.ta + i, t[0]);
    _mm256_storeu_pd(b.tb + i, t[1]);
    _mm256_storeu_pd(b.fa + i, f[0]);
    _mm256_storeu_pd(b.fb + i, f[1]);
    _mm256_storeu_pd(b.g + i, _mm256_mul_pd(f[0], f[1]));
  }
  block_cuts_scalar(A, b, i, nb);
}

__attribute__((target("avx512f"))) inline __m512d clamp_cell8(__m512d q, __m512d nm1) {
  return _mm512_min_pd(_mm512_max_pd(q, _mm512_setzero_pd()), nm1);
}
// The same operations eight spheres at a time (AVX-512F; max_pd(v, 0) is 0 for a NaN v).
__attribute__((target("avx512f"))) void block_cuts_avx512(const BlockAxes& A, WeightBlock& b, std::size_t nb) {
  const __m512d one = _mm512_set1_pd(1.0), mone = _mm512_set1_pd(-1.0);
  const __m512d two = _mm512_set1_pd(2.0), quarter = _mm512_set1_pd(0.25);
  __m512d lo[2], h[2], ih[2], nm1[2];
  for (int k = 0; k < 2; ++k) {
    lo[k] = _mm512_set1_pd(A.lo[k]);
    h[k] = _mm512_set1_pd(A.h[k]);
    ih[k] = _mm512_set1_pd(A.inv_h[k]);
    nm1[k] = _mm512_set1_pd(A.nm1[k]);
  }
  constexpr int kFloor = _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC, kTrunc = _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC;
  std::size_t i = 0;
  for (; i + 8 <= nb; i += 8) {
    const __m512d r = _mm512_loadu_pd(b.r + i), inv_r = _mm512_div_pd(one, r);
    const __m512d x[2] = {_mm512_loadu_pd(b.xa + i), _mm512_loadu_pd(b.xb + i)};
    __m512d l[2], hi[2], c[2], t[2], f[2];
    for (int k = 0; k < 2; ++k) {
      l[k] = clamp_cell8(
          _mm512_roundscale_pd(_mm512_mul_pd(_mm512_sub_pd(_mm512_sub_pd(x[k], r), lo[k]), ih[k]), kFloor), nm1[k]);
      hi[k] = clamp_cell8(
          _mm512_roundscale_pd(_mm512_mul_pd(_mm512_sub_pd(_mm512_add_pd(x[k], r), lo[k]), ih[k]), kFloor), nm1[k]);
      const __m512d cc =
          clamp_cell8(_mm512_roundscale_pd(_mm512_div_pd(_mm512_sub_pd(x[k], lo[k]), h[k]), kTrunc), nm1[k]);
      const __mmask8 cut = _mm512_cmp_pd_mask(hi[k], l[k], _CMP_GT_OQ);
      const __m512d tt = _mm512_min_pd(
          _mm512_max_pd(_mm512_mul_pd(_mm512_sub_pd(_mm512_add_pd(lo[k], _mm512_mul_pd(hi[k], h[k])), x[k]), inv_r),
                        mone),
          one);
      c[k] = _mm512_mask_blend_pd(cut, l[k], cc);
      t[k] = _mm512_mask_blend_pd(cut, one, tt);
      const __m512d t1 = _mm512_add_pd(one, t[k]);
      f[k] = _mm512_mul_pd(_mm512_mul_pd(_mm512_mul_pd(quarter, t1), t1), _mm512_sub_pd(two, t[k]));
    }
    _mm512_storeu_pd(b.la + i, l[0]);
    _mm512_storeu_pd(b.ha + i, hi[0]);
    _mm512_storeu_pd(b.lb + i, l[1]);
    _mm512_storeu_pd(b.hb + i, hi[1]);
    _mm512_storeu_pd(b.ca + i, c[0]);
    _mm512_storeu_pd(b.cb + i, c[1]);
    _mm512_storeu_pd(b.ta + i, t[0]);
    _mm512_storeu_pd(b.tb + i, t[1]);
    _mm512_storeu_pd(b.fa + i, f[0]);
    _mm512_storeu_pd(b.fb + i, f[1]);
    _mm512_storeu_pd(b.g + i, _mm512_mul_pd(f[0], f[1]));
  }
  block_cuts_scalar(A, b, i, nb);
}

// The rows' compaction, four spheres at a time: the kept entries (w > 0) of each sphere's four
// candidates moved to the front with a permutation looked up by the keep mask, the cells'
// local indices converted (and gathered from local_of_global) in vector registers. Writes the
// rows of spheres [i, nb) of the block from entry e onwards, as the scalar loop would, and
// stops at the first sphere that needs the general path (a candidate or its home off this
// rank, or a span beyond two cells) or when fewer than four are left; returns where it
// stopped. Needs 4 free entries per sphere beyond e (the vector stores write 4).
struct CompactLut {
  alignas(32) std::int32_t d[16][8];  // _mm256_permutevar8x32_ps: the kept doubles first
  alignas(16) std::int8_t c[16][16];  // _mm_shuffle_epi8: the kept int32 cells first
  constexpr CompactLut() : d{}, c{} {
    for (int m = 0; m < 16; ++m) {
      int s = 0;
      for (int k = 0; k < 4; ++k) {
        if (!(m >> k & 1)) continue;
        d[m][2 * s] = 2 * k;
        d[m][2 * s + 1] = 2 * k + 1;
        for (int byte = 0; byte < 4; ++byte) c[m][4 * s + byte] = std::int8_t(4 * k + byte);
        ++s;
      }
      for (; s < 4; ++s)
        for (int byte = 0; byte < 4; ++byte) c[m][4 * s + byte] = std::int8_t(byte);
    }
  }
};
constexpr CompactLut kCompactLut{};

__attribute__((target("avx2"))) std::size_t compact_rows_avx2(const WeightBlock& b, std::size_t i, std::size_t nb,
                                                              const int* l_of_g, int* cell, double* w, int* home_out,
                                                              std::uint32_t* offset_out, std::size_t& e) {
  const __m256d zero = _mm256_setzero_pd();
  for (; i + 4 <= nb; i += 4) {
    __m256d r[4];
    __m128i c[4];
    for (int k = 0; k < 4; ++k) {
      r[k] = _mm256_loadu_pd(b.w[k] + i);
      c[k] = _mm256_cvttpd_epi32(_mm256_loadu_pd(b.gi[k] + i));
      if (l_of_g) c[k] = _mm_i32gather_epi32(l_of_g, c[k], 4);
    }
    // transpose: P[j] = the four candidates' weights of sphere i + j, Q[j] their cells
    const __m256d t0 = _mm256_unpacklo_pd(r[0], r[1]), t1 = _mm256_unpackhi_pd(r[0], r[1]);
    const __m256d t2 = _mm256_unpacklo_pd(r[2], r[3]), t3 = _mm256_unpackhi_pd(r[2], r[3]);
    const __m256d P[4] = {_mm256_permute2f128_pd(t0, t2, 0x20), _mm256_permute2f128_pd(t1, t3, 0x20),
                          _mm256_permute2f128_pd(t0, t2, 0x31), _mm256_permute2f128_pd(t1, t3, 0x31)};
    const __m128i u0 = _mm_unpacklo_epi32(c[0], c[1]), u1 = _mm_unpackhi_epi32(c[0], c[1]);
    const __m128i u2 = _mm_unpacklo_epi32(c[2], c[3]), u3 = _mm_unpackhi_epi32(c[2], c[3]);
    const __m128i Q[4] = {_mm_unpacklo_epi64(u0, u2), _mm_unpackhi_epi64(u0, u2), _mm_unpacklo_epi64(u1, u3),
                          _mm_unpackhi_epi64(u1, u3)};
    for (int j = 0; j < 4; ++j) {
      const int m = _mm256_movemask_pd(_mm256_cmp_pd(P[j], zero, _CMP_GT_OQ));  // keep: w > 0
      const int neg = _mm_movemask_ps(_mm_castsi128_ps(Q[j]));                  // cell < 0: not local
      const std::int64_t hg = std::int64_t(b.home[i + j]);
      const int home = l_of_g ? l_of_g[hg] : int(hg);
      if (home < 0 || b.over[i + j] > 0.0 || (neg & m)) return i + std::size_t(j);
      const __m256 idx = _mm256_castsi256_ps(_mm256_load_si256(reinterpret_cast<const __m256i*>(kCompactLut.d[m])));
      _mm256_storeu_pd(w + e,
                       _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(P[j]), _mm256_castps_si256(idx))));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(cell + e),
                       _mm_shuffle_epi8(Q[j], _mm_load_si128(reinterpret_cast<const __m128i*>(kCompactLut.c[m]))));
      e += std::size_t(__builtin_popcount(unsigned(m)));
      home_out[i + j] = home;
      offset_out[i + j] = std::uint32_t(e);
    }
  }
  return i;
}
const bool cpu_has_avx2 = detail::batch_math_is_vector();
bool weights_have_avx2 = cpu_has_avx2;
const bool cpu_has_avx512 = detail::batch_lanes() == 8;
bool weights_have_avx512 = cpu_has_avx512;
#else
void block_cuts_avx512(const BlockAxes& A, WeightBlock& b, std::size_t nb) { block_cuts_scalar(A, b, 0, nb); }
constexpr bool cpu_has_avx512 = false;
bool weights_have_avx512 = false;
void block_cuts_avx2(const BlockAxes& A, WeightBlock& b, std::size_t nb) { block_cuts_scalar(A, b, 0, nb); }
std::size_t compact_rows_avx2(const WeightBlock&, std::size_t i, std::size_t, const int*, int*, double*, int*,
                              std::uint32_t*, std::size_t&) {
  return i;
}
constexpr bool cpu_has_avx2 = false;
bool weights_have_avx2 = false;
#endif

// The rows of a quasi-2D grid (Axes::drop_pref has one cell, no axis periodic).
void compute_weights_quasi2d(const ParticleStore& store, const Axes& g, ParticleWeights& out) {
  const std::size_t n = store.n_owned;
  const int flat = g.drop_pref, a0 = flat == 0 ? 1 : 0, a1 = flat == 2 ? 1 : 2;
  BlockAxes A{};
  const int ax[2] = {a0, a1};
  for (int k = 0; k < 2; ++k) {
    A.lo[k] = g.lo[ax[k]];
    A.h[k] = g.h[ax[k]];
    A.inv_h[k] = g.inv_h[ax[k]];
    A.nm1[k] = double(g.n[ax[k]] - 1);
  }
  const std::int64_t stride[3] = {1, std::int64_t(g.n[0]), std::int64_t(g.n[0]) * g.n[1]};
  const std::int64_t sa = stride[a0], sb = stride[a1];
  const int* l_of_g = g.local_of_global;
  auto local = [l_of_g](double global) {
    const std::int64_t gi = std::int64_t(global);
    return l_of_g ? l_of_g[gi] : int(gi);
  };
  out.n_folded = 0;
  out.home.resize(n);
  out.offset.resize(n + 1);
  constexpr std::size_t row_max = std::size_t(max_span) * max_span * max_span;
  std::size_t cap = std::max<std::size_t>(out.cell.capacity(), 2 * n + row_max);
  out.cell.resize(cap);
  out.w.resize(cap);
  ParticleWeights one;  // a sphere of the general path
  WeightBlock b;        // ~60 KB on the stack, uninitialised
  std::uint16_t twice[kWBlock];
  double w2a[kWBlock], w2b[kWBlock], w2g[kWBlock];  // their cuts and wedges
  std::size_t e = 0;
  out.offset[0] = 0;
  for (std::size_t p0 = 0; p0 < n; p0 += kWBlock) {
    const std::size_t nb = std::min(kWBlock, n - p0);
    for (std::size_t i = 0; i < nb; ++i) {
      const Vec3& x = store.x[p0 + i];
      b.xa[i] = x[a0];
      b.xb[i] = x[a1];
      b.r[i] = store.radius[p0 + i];
    }
    if (weights_have_avx512)
      block_cuts_avx512(A, b, nb);
    else if (weights_have_avx2)
      block_cuts_avx2(A, b, nb);
    else
      block_cuts_scalar(A, b, 0, nb);
    // the spheres cut along both axes (listed without a branch: which they are is random)
    std::size_t n2 = 0;
    for (std::size_t i = 0; i < nb; ++i) {
      twice[n2] = std::uint16_t(i);
      n2 += (b.ha[i] > b.la[i]) & (b.hb[i] > b.lb[i]);
    }
    for (std::size_t k = 0; k < n2; ++k) {
      w2a[k] = b.ta[twice[k]];
      w2b[k] = b.tb[twice[k]];
    }
    sphere_wedge_fractions(w2a, w2b, w2g, n2);  // four at a time with AVX2
    for (std::size_t k = 0; k < n2; ++k) b.g[twice[k]] = w2g[k];
    if (weights_have_avx512)
      block_rows_avx512(b, nb, double(sa), double(sb));
    else
      block_rows_base(b, nb, double(sa), double(sb));
    for (std::size_t i = 0; i < nb; ++i) {
      if (weights_have_avx2) {  // as many spheres as it can, four at a time
        if (e + 4 * (nb - i) + row_max > cap) {
          cap = std::max(2 * cap, e + 4 * (nb - i) + row_max);
          out.cell.resize(cap);
          out.w.resize(cap);
        }
        i = compact_rows_avx2(b, i, nb, l_of_g, out.cell.data(), out.w.data(), out.home.data() + p0,
                              out.offset.data() + p0 + 1, e);
        if (i == nb) break;
      }
      // one sphere: the last few of the block, or one the vector loop stopped at
      const std::size_t p = p0 + i;
      if (e + row_max > cap) {
        cap = 2 * cap;
        out.cell.resize(cap);
        out.w.resize(cap);
      }
      int* cell = out.cell.data() + e;
      double* w = out.w.data() + e;
      const int home = local(b.home[i]);
      bool missing = home < 0 || b.over[i] > 0.0;
      int ne = 0;
      for (int k = 0; k < 4; ++k) {
        const int c = local(b.gi[k][i]);
        const double wk = b.w[k][i];
        const bool keep = wk > 0.0;
        missing |= keep && c < 0;
        cell[ne] = c;
        w[ne] = wk;
        ne += keep ? 1 : 0;
      }
      if (!missing) {
        out.home[p] = home;
        e += std::size_t(ne);
      } else {
        e = general_row(g, VoidageMethod::divided, store, p, one, out, e);
      }
      out.offset[p + 1] = std::uint32_t(e);
    }
  }
  pad_rows(out, e);
}

// Centroid rows on a non-periodic grid: one entry (the home cell, weight 1) per sphere. The home
// indices of a block in a plain loop (Axes::home_index's expression: the division, the
// truncating conversion, the clamp), which the AVX-512F and AVX2 clones vectorize with the
// scalar code's results (cvttpd2dq gives INT_MIN for NaN or out of range as cvttsd2si does);
// a home off this rank goes through sphere_weights_impl (which reports it).
constexpr std::size_t kCBlock = 256;
__attribute__((always_inline)) inline void centroid_homes_body(const Axes& g, const Vec3* x, std::size_t nb,
                                                               std::int64_t* gi) {
  const double lo0 = g.lo[0], lo1 = g.lo[1], lo2 = g.lo[2], h0 = g.h[0], h1 = g.h[1], h2 = g.h[2];
  const int m0 = g.n[0] - 1, m1 = g.n[1] - 1, m2 = g.n[2] - 1;
  const std::int64_t s1 = g.n[0], s2 = std::int64_t(g.n[0]) * g.n[1];
  for (std::size_t i = 0; i < nb; ++i) {
    const int a = std::clamp(int((x[i].x - lo0) / h0), 0, m0);
    const int b = std::clamp(int((x[i].y - lo1) / h1), 0, m1);
    const int c = std::clamp(int((x[i].z - lo2) / h2), 0, m2);
    gi[i] = a + s1 * b + s2 * c;
  }
}
void centroid_homes_base(const Axes& g, const Vec3* x, std::size_t nb, std::int64_t* gi) {
  centroid_homes_body(g, x, nb, gi);
}
#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx2"))) void centroid_homes_avx2(const Axes& g, const Vec3* x, std::size_t nb,
                                                         std::int64_t* gi) {
  centroid_homes_body(g, x, nb, gi);
}
__attribute__((target("avx512f"))) void centroid_homes_avx512(const Axes& g, const Vec3* x, std::size_t nb,
                                                              std::int64_t* gi) {
  centroid_homes_body(g, x, nb, gi);
}
#endif

void compute_weights_centroid(const ParticleStore& store, const Axes& g, ParticleWeights& out) {
  const std::size_t n = store.n_owned;
  out.n_folded = 0;
  out.home.resize(n);
  out.offset.resize(n + 1);
  out.cell.resize(n + ParticleWeights::kRowPad);
  out.w.resize(n + ParticleWeights::kRowPad);
  out.offset[0] = 0;
  std::int64_t gi[kCBlock];
  for (std::size_t p0 = 0; p0 < n; p0 += kCBlock) {
    const std::size_t nb = std::min(kCBlock, n - p0);
#if defined(__x86_64__) && defined(__GNUC__)
    if (weights_have_avx512)
      centroid_homes_avx512(g, store.x.data() + p0, nb, gi);
    else if (weights_have_avx2)
      centroid_homes_avx2(g, store.x.data() + p0, nb, gi);
    else
#endif
      centroid_homes_base(g, store.x.data() + p0, nb, gi);
    for (std::size_t i = 0; i < nb; ++i) {
      const std::size_t p = p0 + i;
      const int home = g.local_of_global ? g.local_of_global[gi[i]] : int(gi[i]);
      if (home < 0) {  // not a cell of this rank: the general path says so
        ParticleWeights one;
        sphere_weights_impl(g, VoidageMethod::centroid, store.x[p], store.radius[p], one);
      }
      out.home[p] = home;
      out.cell[p] = home;
      out.w[p] = 1.0;
      out.offset[p + 1] = std::uint32_t(p + 1);
    }
  }
  pad_rows(out, n);
}

}  // namespace

int set_weight_lanes(int lanes) {
  weights_have_avx512 = lanes >= 8 && cpu_has_avx512;
  weights_have_avx2 = lanes >= 4 && cpu_has_avx2;
  return weights_have_avx512 ? 8 : weights_have_avx2 ? 4 : 1;
}

bool set_vector_weights(bool enabled) { return set_weight_lanes(enabled ? 8 : 1) > 1; }

void compute_weights(const ParticleStore& store, const CellMap& map, VoidageMethod method, ParticleWeights& out) {
  const std::size_t n = store.n_owned;
  const Axes axes(map);
  if (axes.any_periodic) {  // the general path, sphere by sphere
    out.clear();
    out.home.reserve(n);
    out.offset.reserve(n + 1);
    for (std::size_t p = 0; p < n; ++p) sphere_weights_impl(axes, method, store.x[p], store.radius[p], out);
    pad_rows(out, out.offset.back());
    return;
  }
  if (method == VoidageMethod::divided && axes.n[axes.drop_pref] == 1) return compute_weights_quasi2d(store, axes, out);
  if (method == VoidageMethod::centroid) return compute_weights_centroid(store, axes, out);
  // Rows written in place; the arrays grow when fewer than a whole row's worst case is left
  // (not cleared first: resizing from the previous step's size fills only the difference).
  constexpr std::size_t row_max = std::size_t(max_span) * max_span * max_span;
  out.n_folded = 0;
  out.home.resize(n);
  out.offset.resize(n + 1);
  std::size_t cap = std::max<std::size_t>(out.cell.capacity(), 2 * n + row_max);
  out.cell.resize(cap);
  out.w.resize(cap);
  ParticleWeights one;  // a sphere of the general path
  std::size_t e = 0;
  out.offset[0] = 0;
  for (std::size_t p = 0; p < n; ++p) {
    if (e + row_max > cap) {
      cap = 2 * cap;
      out.cell.resize(cap);
      out.w.resize(cap);
    }
    int home = -1;
    const int k = fast_row(axes, method, store.x[p], store.radius[p], out.cell.data() + e, out.w.data() + e, home);
    if (k >= 0) {
      out.home[p] = home;
      e += std::size_t(k);
    } else {
      e = general_row(axes, method, store, p, one, out, e);
    }
    out.offset[p + 1] = std::uint32_t(e);
  }
  pad_rows(out, e);
}

}  // namespace ccdm::coupling
