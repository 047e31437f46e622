// Particle-to-cell weights (voidage.hpp): conservation and exactness.
#include "ccdm/coupling/voidage.hpp"

#include <gtest/gtest.h>
#include <bit>

#include <map>
#include <numbers>
#include <random>

#include "ccdm/coupling/sphere_box.hpp"

using namespace ccdm;
using namespace ccdm::coupling;

namespace {
constexpr double pi = std::numbers::pi;
double vol(double r) { return 4.0 / 3.0 * pi * r * r * r; }

ParticleStore make_store(const std::vector<Vec3>& x, const std::vector<double>& r) {
  ParticleStore s;
  s.resize(x.size());
  s.n_owned = x.size();
  for (std::size_t p = 0; p < x.size(); ++p) {
    s.x[p] = x[p];
    s.radius[p] = r[p];
    s.id[p] = std::int64_t(p);
  }
  return s;
}

// Every weight positive, every row summing to 1 to round-off.
void expect_rows_normalised(const ParticleWeights& w) {
  for (std::size_t p = 0; p < w.size(); ++p) {
    double sum = 0.0;
    for (auto e = w.offset[p]; e < w.offset[p + 1]; ++e) {
      EXPECT_GT(w.w[e], 0.0);
      sum += w.w[e];
    }
    EXPECT_NEAR(sum, 1.0, 1e-15);
  }
}

std::vector<double> deposit_volume(const ParticleStore& s, const CellMap& map, const ParticleWeights& w) {
  std::vector<double> v(map.n_local, 0.0);
  for (std::size_t p = 0; p < w.size(); ++p)
    for (auto e = w.offset[p]; e < w.offset[p + 1]; ++e) v[w.cell[e]] += w.w[e] * vol(s.radius[p]);
  return v;
}
// A test grid: periodic axes, and `half`: the rank holds only the cells with i < 5 (the
// others fold into the home cell).
struct TestGrid {
  CellGrid g;
  std::array<bool, 3> periodic;
  bool half;
};

// The cell map of a test grid; lg keeps the local-of-global table of a half grid alive.
CellMap test_map(const TestGrid& gr, std::vector<int>& lg) {
  CellMap map = CellMap::serial(gr.g, gr.periodic);
  lg.clear();
  if (gr.half) {  // cells with i < 5 local (indices 0..), the others not on this rank
    int next = 0;
    for (std::int64_t c = 0; c < gr.g.count(); ++c) lg.push_back(gr.g.ijk(c)[0] < 5 ? next++ : -1);
    map.local_of_global = lg.data();
    map.n_local = map.n_owned = std::size_t(next);
  }
  return map;
}
}  // namespace

TEST(CouplingVoidage, TotalVolumeConserved) {
  // 3D grid of 3.25 mm cells; random particles plus ones at corners, on faces and at walls.
  const CellGrid g{{0, 0, 0}, {0.013, 0.00975, 0.013}, {4, 3, 4}};
  const CellMap map = CellMap::serial(g);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> ux(0.0, 0.013), uy(0.0, 0.00975);
  std::vector<Vec3> x;
  std::vector<double> r;
  for (int p = 0; p < 400; ++p) {
    x.push_back({ux(rng), uy(rng), ux(rng)});
    r.push_back(p % 2 ? 0.5e-3 : 1e-3);
  }
  const double h = 0.00325;
  x.push_back({h, h, h}), r.push_back(1e-3);                      // on a cell corner
  x.push_back({h + 1e-4, 2 * h - 2e-4, h}), r.push_back(1e-3);    // near a corner
  x.push_back({2 * h, 0.5 * h, 0.5 * h}), r.push_back(1e-3);      // on a face
  x.push_back({0.0, 0.0, 0.0}), r.push_back(1e-3);                // at the domain corner
  x.push_back({0.013 - 1e-4, 0.00975, 2e-4}), r.push_back(1e-3);  // beyond walls
  const ParticleStore s = make_store(x, r);
  double vtot = 0.0;
  for (double rr : r) vtot += vol(rr);
  for (VoidageMethod m : {VoidageMethod::divided, VoidageMethod::centroid}) {
    ParticleWeights w;
    compute_weights(s, map, m, w);
    double sum = 0.0;
    for (double v : deposit_volume(s, map, w)) sum += v;
    EXPECT_NEAR(sum, vtot, 1e-14 * vtot);
    expect_rows_normalised(w);
  }
}

TEST(CouplingVoidage, DividedWeightsAreExactVolumes) {
  const CellGrid g{{0, 0, 0}, {0.01, 0.01, 0.01}, {4, 4, 4}};  // 2.5 mm cells
  const CellMap map = CellMap::serial(g);
  const Vec3 c{0.0051, 0.0046, 0.0049};  // near the corner (2.5, 2.5, 2.5) mm * 2
  const double R = 1e-3;
  ParticleWeights w;
  sphere_weights(map, VoidageMethod::divided, c, R, w);
  EXPECT_EQ(w.offset[1] - w.offset[0], 8u);
  for (auto e = w.offset[0]; e < w.offset[1]; ++e) {
    const auto ijk = g.ijk(w.cell[e]);
    const Vec3 lo{ijk[0] * 0.0025, ijk[1] * 0.0025, ijk[2] * 0.0025};
    const Vec3 hi = lo + Vec3{0.0025, 0.0025, 0.0025};
    EXPECT_NEAR(w.w[e], sphere_box_volume(c, R, lo, hi) / vol(R), 1e-13);
  }
}

TEST(CouplingVoidage, CentredParticleHasWeightOne) {
  const CellGrid g{{0, 0, 0}, {0.013, 0.00325, 0.013}, {4, 1, 4}};
  const CellMap map = CellMap::serial(g);
  ParticleWeights w;
  sphere_weights(map, VoidageMethod::divided, g.centre(1, 0, 2), 1e-3, w);
  ASSERT_EQ(w.offset[1], 1u);
  EXPECT_EQ(w.w[0], 1.0);
  EXPECT_EQ(w.cell[0], int(g.index(1, 0, 2)));
}

TEST(CouplingVoidage, OneCellAxisTakesWholeExtent) {
  // The paper's quasi-2D bed: one cell through the thickness. A sphere sticking out of the
  // thin slab keeps its whole volume; only x and z cuts share it.
  const CellGrid g{{0, 0, 0}, {0.0065, 0.0081, 0.0065}, {2, 1, 2}};
  const CellMap map = CellMap::serial(g);
  const double R = 1e-3, h = 0.00325;
  ParticleWeights w;
  sphere_weights(map, VoidageMethod::divided, {h + 0.3e-3, 0.0002, h - 0.5e-3}, R, w);
  double sum = 0.0;
  for (auto e = w.offset[0]; e < w.offset[1]; ++e) sum += w.w[e];
  EXPECT_NEAR(sum, 1.0, 1e-15);
  EXPECT_EQ(w.offset[1], 4u);
  // cell (1, 0, 0) holds vol{x > h, z < h} = (relative to the centre) vol{x > -0.3, z < 0.5} mm,
  // i.e. by reflection G(0.3, inf, 0.5) mm, with no y cut
  for (auto e = w.offset[0]; e < w.offset[1]; ++e)
    if (w.cell[e] == int(g.index(1, 0, 0))) {
      EXPECT_NEAR(w.w[e], sphere_corner_volume(R, 0.3e-3, inf, 0.5e-3) / vol(R), 1e-13);
    }
}

TEST(CouplingVoidage, PeriodicWrapAndMissingCellsFold) {
  const CellGrid g{{0, 0, 0}, {0.01, 0.01, 0.01}, {4, 1, 1}};
  CellMap map = CellMap::serial(g, {true, false, false});
  ParticleWeights w;
  sphere_weights(map, VoidageMethod::divided, {0.0002, 0.005, 0.005}, 1e-3, w);
  double w_last = 0.0;
  for (auto e = w.offset[0]; e < w.offset[1]; ++e)
    if (w.cell[e] == 3) w_last = w.w[e];
  EXPECT_NEAR(w_last, sphere_corner_volume(1e-3, -0.2e-3, inf, inf) / vol(1e-3), 1e-14);
  // a rank holding only cells 0 and 1: the part in cell 3 folds into the home cell 0
  const std::vector<int> lg{0, 1, -1, -1};
  map.local_of_global = lg.data();
  map.n_local = map.n_owned = 2;
  ParticleWeights w2;
  sphere_weights(map, VoidageMethod::divided, {0.0002, 0.005, 0.005}, 1e-3, w2);
  EXPECT_EQ(w2.n_folded, 1u);
  double sum = 0.0;
  for (auto e = w2.offset[0]; e < w2.offset[1]; ++e) sum += w2.w[e];
  EXPECT_NEAR(sum, 1.0, 1e-15);
}

TEST(CouplingVoidage, FastPathsEqualTheLattice) {
  // The closed-form paths of sphere_weights (no cut, one cut, two cuts) must give, bit for
  // bit, the weights of the general 3D lattice of G values: same cells, same order, same
  // doubles, same fold count. Grids: the quasi-2D bed (one cell through y), a 3D grid
  // periodic in x and y (spheres across the periodic faces wrap), and a rank holding
  // half the cells (the rest fold into the home cell). Particles of 0.2-3 mm, random
  // positions plus ones on edges and beyond the walls.
  const std::vector<TestGrid> grids{
      {{{0, 0, 0}, {0.065, 0.0081, 0.026}, {20, 1, 8}}, {false, false, false}, false},
      {{{0, 0, 0}, {0.0195, 0.0065, 0.013}, {6, 2, 4}}, {true, true, false}, false},
      {{{0, 0, 0}, {0.026, 0.013, 0.026}, {8, 4, 8}}, {false, false, false}, true},
  };
  std::mt19937_64 rng(11);
  std::size_t n_cut[4] = {0, 0, 0, 0};
  for (const TestGrid& gr : grids) {
    std::vector<int> lg;
    const CellMap map = test_map(gr, lg);
    const Vec3 sp = gr.g.spacing();
    std::uniform_real_distribution<double> u(0.0, 1.0), ur(0.1e-3, 1.5e-3);
    for (int p = 0; p < 4000; ++p) {
      Vec3 x{u(rng) * gr.g.hi[0], u(rng) * gr.g.hi[1], u(rng) * gr.g.hi[2]};
      if (gr.half) x.x = u(rng) * 5 * sp.x;                                          // centres in the local cells
      if (p % 7 == 0) x.z = std::round(x.z / sp.z) * sp.z;                           // on an edge
      if (p % 11 == 0 && !gr.periodic[0]) x.x = gr.half ? 1e-4 : gr.g.hi[0] - 1e-4;  // at a wall
      const double r = ur(rng);
      ParticleWeights fast, ref;
      sphere_weights(map, VoidageMethod::divided, x, r, fast);
      sphere_weights_lattice(map, x, r, ref);
      ASSERT_EQ(fast.home, ref.home);
      ASSERT_EQ(fast.offset, ref.offset);
      ASSERT_EQ(fast.cell, ref.cell);
      ASSERT_EQ(fast.n_folded, ref.n_folded);
      for (std::size_t e = 0; e < ref.w.size(); ++e) ASSERT_EQ(fast.w[e], ref.w[e]) << "particle " << p;
      int cuts = 0;
      for (int a = 0; a < 3; ++a)
        if (gr.g.n[a] > 1 && std::floor((x[a] - r) / sp[a]) != std::floor((x[a] + r) / sp[a])) ++cuts;
      ++n_cut[cuts];
    }
  }
  // every path was exercised
  for (int c = 0; c < 3; ++c) EXPECT_GT(n_cut[c], 100u) << c << " cuts";
}

namespace {
// The largest difference between two weight tables row by row (a cell missing from a row
// has weight 0), and whether both have the same home cells and fold counts.
double max_row_difference(const ParticleWeights& a, const ParticleWeights& b) {
  EXPECT_EQ(a.home, b.home);
  EXPECT_EQ(a.n_folded, b.n_folded);
  double worst = 0.0;
  for (std::size_t p = 0; p < a.size(); ++p) {
    std::map<int, double> d;
    for (auto e = a.offset[p]; e < a.offset[p + 1]; ++e) d[a.cell[e]] += a.w[e];
    for (auto e = b.offset[p]; e < b.offset[p + 1]; ++e) d[b.cell[e]] -= b.w[e];
    for (const auto& [c, v] : d) worst = std::max(worst, std::abs(v));
  }
  return worst;
}
}  // namespace

TEST(CouplingVoidage, BatchEqualsSphereBySphere) {
  // compute_weights writes the rows of a non-periodic grid in place (its own fast rows: unit-
  // ball fractions in closed form; the general path for three cuts and for rows with cells off
  // the rank): the table must equal the rows of sphere_weights one sphere at a time (cell
  // volumes by inclusion-exclusion on the lattice of G) to round-off, for both methods, on the
  // quasi-2D bed, a 3D grid (three cuts), a rank holding half the cells (folding) and a
  // periodic grid; called twice into the same table (the second call reuses its storage).
  // Same home cells and fold counts; a weight may differ by a few ulp of 1, and an entry of
  // round-off size (a sphere touching a cell face) may be present in one table only (seen:
  // at most 8e-16).
  const std::vector<TestGrid> grids{
      {{{0, 0, 0}, {0.065, 0.0081, 0.026}, {20, 1, 8}}, {false, false, false}, false},
      {{{0, 0, 0}, {0.013, 0.013, 0.013}, {4, 4, 4}}, {false, false, false}, false},
      {{{0, 0, 0}, {0.026, 0.013, 0.026}, {8, 4, 8}}, {false, false, false}, true},
      {{{0, 0, 0}, {0.0195, 0.0065, 0.013}, {6, 2, 4}}, {true, false, false}, false},
  };
  std::mt19937_64 rng(5);
  for (const TestGrid& gr : grids) {
    std::vector<int> lg;
    const CellMap map = test_map(gr, lg);
    const Vec3 sp = gr.g.spacing();
    std::uniform_real_distribution<double> u(0.0, 1.0), ur(0.1e-3, 1.5e-3);
    ParticleWeights batch;
    for (int round = 0; round < 2; ++round) {
      std::vector<Vec3> x;
      std::vector<double> r;
      for (int p = 0; p < 3000; ++p) {
        Vec3 c{u(rng) * gr.g.hi[0], u(rng) * gr.g.hi[1], u(rng) * gr.g.hi[2]};
        if (gr.half) c.x = u(rng) * 5 * sp.x;
        if (p % 7 == 0) c.z = std::round(c.z / sp.z) * sp.z;
        if (p % 11 == 0 && !gr.periodic[0]) c.x = gr.half ? 1e-4 : gr.g.hi[0] - 1e-4;
        x.push_back(c);
        r.push_back(round == 0 ? ur(rng) : 0.5 * ur(rng));  // fewer entries in the second round
      }
      const ParticleStore s = make_store(x, r);
      for (VoidageMethod m : {VoidageMethod::divided, VoidageMethod::centroid}) {
        compute_weights(s, map, m, batch);
        ParticleWeights ref;
        for (std::size_t p = 0; p < x.size(); ++p) sphere_weights(map, m, x[p], r[p], ref);
        ASSERT_EQ(batch.size(), ref.size());
        EXPECT_LE(max_row_difference(batch, ref), 2e-15);
        expect_rows_normalised(batch);
        // the rows, then ParticleWeights::kRowPad zero entries (cell 0, weight 0)
        const std::size_t ne = batch.offset.back();
        ASSERT_EQ(batch.cell.size(), ne + ParticleWeights::kRowPad);
        ASSERT_EQ(batch.w.size(), ne + ParticleWeights::kRowPad);
        for (std::size_t e = ne; e < batch.cell.size(); ++e) {
          EXPECT_EQ(batch.cell[e], 0);
          EXPECT_EQ(std::bit_cast<std::uint64_t>(batch.w[e]), 0u);  // +0
        }
        if (m == VoidageMethod::centroid) {  // one cell of weight 1: bit for bit
          EXPECT_EQ(std::vector<int>(batch.cell.begin(), batch.cell.begin() + std::ptrdiff_t(ne)), ref.cell);
          EXPECT_EQ(batch.offset, ref.offset);
          EXPECT_EQ(batch.home, ref.home);
        }
        if (gr.half && m == VoidageMethod::divided) {
          EXPECT_GT(ref.n_folded, 0u);
        }
      }
    }
  }
}

TEST(CouplingVoidage, VectorAndScalarBlocksAgree) {
  // The quasi-2D block path: its AVX-512F and AVX2 clones and its scalar clone must give the same table,
  // bit for bit (the same IEEE operations, no FMA), on a whole bed and a rank's half of it,
  // with block tails (n not a multiple of 4 or of the block), spheres on edges and at walls.
  const CellGrid g{{0, 0, 0}, {0.065, 0.0081, 0.026}, {20, 1, 8}};
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(0.0, 1.0), ur(0.1e-3, 1.5e-3);
  for (bool half : {false, true}) {
    std::vector<Vec3> x;
    std::vector<double> r;
    const double lx = half ? 5 * 0.00325 : 0.065;  // a half rank holds the cells with i < 5
    for (int p = 0; p < 1237; ++p) {
      Vec3 c{u(rng) * lx, u(rng) * 0.0081, u(rng) * 0.026};
      if (p % 7 == 0) c.z = std::round(c.z / 0.00325) * 0.00325;
      if (p % 11 == 0) c.x = p % 2 ? lx - 1e-4 : 1e-4;
      x.push_back(c);
      r.push_back(ur(rng));
    }
    const ParticleStore s = make_store(x, r);
    std::vector<int> lg;
    const CellMap map = test_map({g, {false, false, false}, half}, lg);
    int tested = 0;
    for (VoidageMethod m : {VoidageMethod::divided, VoidageMethod::centroid}) {
      ParticleWeights sca;
      set_weight_lanes(1);
      compute_weights(s, map, m, sca);
      for (int lanes : {8, 4}) {  // the AVX-512F and the AVX2 clones, where the CPU has them
        ParticleWeights vec;
        if (set_weight_lanes(lanes) != lanes) continue;
        compute_weights(s, map, m, vec);
        ++tested;
        EXPECT_EQ(vec.home, sca.home) << lanes << " lanes";
        EXPECT_EQ(vec.offset, sca.offset) << lanes << " lanes";
        EXPECT_EQ(vec.cell, sca.cell) << lanes << " lanes";
        EXPECT_EQ(vec.w, sca.w) << lanes << " lanes";
        EXPECT_EQ(vec.n_folded, sca.n_folded) << lanes << " lanes";
      }
      if (half && m == VoidageMethod::divided) {
        EXPECT_GT(sca.n_folded, 0u);
      }
    }
    set_weight_lanes(8);
    if (tested == 0) GTEST_SKIP() << "this CPU has neither AVX2 nor AVX-512F: only the scalar clone runs";
  }
}
