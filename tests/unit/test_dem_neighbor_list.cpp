// NeighborList: pairs against brute force (size ratio 2 and 10, with ghosts), the rebuild
// criterion, and tangential history preserved exactly across rebuilds and reordering.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <set>

#include "test_dem_common.hpp"

using namespace ccdm;
using namespace ccdm::dem;
using namespace ccdm::dem::test;

namespace {

ParticleStore random_cloud(std::size_t n, std::size_t n_owned, double r_small, double ratio, std::uint64_t seed) {
  ParticleStore s;
  s.resize(n);
  s.n_owned = n_owned;
  std::mt19937_64 rng(seed);
  for (std::size_t i = 0; i < n; ++i) {
    s.id[i] = std::int64_t(1000 + 7 * i);
    s.species[i] = 0;
    s.radius[i] = uniform01(rng()) < 0.1 ? ratio * r_small : r_small;
    s.x[i] = Vec3{uniform01(rng()), uniform01(rng()), uniform01(rng())} * 0.015;
  }
  return s;
}

using PairSet = std::set<std::pair<std::size_t, std::size_t>>;

PairSet list_pairs(const NeighborList& nl) {
  PairSet p;
  for (std::size_t i = 0; i < nl.n_rows(); ++i)
    for (std::uint32_t k = nl.offsets()[i]; k < nl.offsets()[i + 1]; ++k) {
      const std::size_t j = nl.neighbors()[k];
      EXPECT_TRUE(p.insert({std::min(i, j), std::max(i, j)}).second) << "pair listed twice";
    }
  return p;
}

PairSet brute_pairs(const ParticleStore& s, double skin) {
  PairSet p;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j) {
      if (i >= s.n_owned && j >= s.n_owned) continue;  // ghost-ghost
      const double cut = s.radius[i] + s.radius[j] + skin;
      if (norm2(s.x[j] - s.x[i]) < cut * cut) p.insert({i, j});
    }
  return p;
}

}  // namespace

TEST(DemNeighborList, MatchesBruteForceRatio2And10) {
  for (double ratio : {2.0, 10.0}) {
    SCOPED_TRACE("ratio " + std::to_string(ratio));
    const ParticleStore s = random_cloud(3000, 2400, 0.00025, ratio, 42);
    NeighborList nl(0.0001, false);
    nl.build(s);
    const PairSet a = list_pairs(nl), b = brute_pairs(s, 0.0001);
    EXPECT_GT(b.size(), 1000u);
    EXPECT_EQ(a, b);
    // rows sorted, owned neighbours before ghost_begin, ghosts after
    for (std::size_t i = 0; i < nl.n_rows(); ++i) {
      for (std::uint32_t k = nl.offsets()[i]; k < nl.offsets()[i + 1]; ++k) {
        const bool ghost = nl.neighbors()[k] >= s.n_owned;
        EXPECT_EQ(ghost, k >= nl.ghost_begin()[i]);
        if (k > nl.offsets()[i]) {
          EXPECT_LT(nl.neighbors()[k - 1], nl.neighbors()[k]);
        }
      }
    }
  }
}

// The search box of each particle (half-width r_i + r_max + skin over bins of half the largest
// cutoff) against brute force where it could go wrong: a thin slab (the quasi-2D bed: one
// axis only a few bins wide), a sparse cloud (the bin cap enlarges the bins), a lattice whose
// spacing is the cutoff (distances and bin edges tied), and particles on the bounding box.
TEST(DemNeighborList, MatchesBruteForceSlabSparseAndLattice) {
  const double skin = 0.0001;
  const auto expect_brute = [&](const ParticleStore& s, std::size_t min_pairs) {
    NeighborList nl(skin, false);
    nl.build(s);
    const PairSet b = brute_pairs(s, skin);
    EXPECT_GT(b.size(), min_pairs);
    EXPECT_EQ(list_pairs(nl), b);
  };
  {
    SCOPED_TRACE("thin slab");
    ParticleStore s = random_cloud(4000, 3500, 0.0005, 2.0, 7);
    for (std::size_t i = 0; i < s.size(); ++i) s.x[i].y *= 0.004 / 0.015;  // 4 mm deep
    expect_brute(s, 5000u);
  }
  {
    SCOPED_TRACE("sparse cloud");
    ParticleStore s = random_cloud(300, 250, 0.0005, 3.0, 9);
    for (std::size_t i = 0; i < s.size(); ++i) s.x[i] *= 0.2;  // 3 mm box, then a far outlier
    s.x[0] = Vec3{0.5, 0.5, 0.5};
    expect_brute(s, 100u);
  }
  {
    SCOPED_TRACE("lattice at the cutoff spacing");
    const double r = 0.0005, a = 2 * r + skin;
    ParticleStore s;
    const int m = 12;
    s.resize(std::size_t(m * m * m));
    s.n_owned = s.size() - 200;
    for (int k = 0; k < m; ++k)
      for (int j = 0; j < m; ++j)
        for (int i = 0; i < m; ++i) {
          const std::size_t q = std::size_t(i + m * (j + m * k));
          s.id[q] = std::int64_t(q);
          s.radius[q] = (q % 5 == 0) ? 2 * r : r;
          s.x[q] = Vec3{i * a, j * a, k * a} * (q % 3 == 0 ? 0.999 : 1.0);
        }
    expect_brute(s, 1000u);
  }
}

TEST(DemNeighborList, RebuildCriterionIsHalfSkin) {
  ParticleStore s = random_cloud(200, 200, 0.0005, 2, 1);
  NeighborList nl(0.0002, false);
  EXPECT_TRUE(nl.needs_rebuild(s));  // never built
  nl.build(s);
  EXPECT_FALSE(nl.needs_rebuild(s));
  s.x[17].y += 0.49 * 0.0002;
  EXPECT_FALSE(nl.needs_rebuild(s));
  s.x[17].y += 0.02 * 0.0002;
  EXPECT_TRUE(nl.needs_rebuild(s));
  // the list built with a skin stays complete while nothing moves more than skin/2:
  ParticleStore t = random_cloud(2000, 2000, 0.0005, 2, 9);
  NeighborList nl2(0.0002, false);
  nl2.build(t);
  std::mt19937_64 rng(4);
  for (std::size_t i = 0; i < t.size(); ++i) {
    Vec3 d{uniform01(rng()) - 0.5, uniform01(rng()) - 0.5, uniform01(rng()) - 0.5};
    t.x[i] += d * (0.499 * 0.0002 / norm(d));  // every particle moves just under skin/2
  }
  ASSERT_FALSE(nl2.needs_rebuild(t));
  const PairSet listed = list_pairs(nl2), touching = brute_pairs(t, 0.0);
  for (const auto& p : touching) EXPECT_TRUE(listed.count(p)) << p.first << " " << p.second;
}

namespace {

// A settling pile with friction (150 + 20 spheres of 1 and 2 mm): many contacts with non-zero
// history.
Sim settling_pile(std::uint64_t seed) {
  Case c = make_case({0.001, 0.002}, 0.3, 0.2, 0.004);
  c.domain.gravity = {0, 0, -9.81};
  c.species[0].count = 150;
  c.species[1].count = 20;
  const auto ins = random_insertion(c, c.domain.lo, c.domain.hi, seed);
  Sim sim(c, 2e-4);
  for (const auto& p : ins) sim.add(p.species, p.x, {0, 0, -0.5});
  sim.start();
  return sim;
}

}  // namespace

TEST(DemNeighborList, HistoryPreservedAcrossRebuildAndPermutation) {
  Sim sim = settling_pile(3);
  for (int k = 0; k < 10000; ++k) sim.step();
  const auto h1 = sim.nl.extract_history();
  ASSERT_GT(h1.size(), 50u);
  ASSERT_TRUE(std::is_sorted(h1.begin(), h1.end(), [](const auto& a, const auto& b) {
    return a.id_lo != b.id_lo ? a.id_lo < b.id_lo : a.id_hi < b.id_hi;
  }));
  // reference: forces after a plain rebuild
  Sim ref = sim;
  ref.nl.build(ref.s, h1);
  EXPECT_TRUE(ref.nl.extract_history().size() == h1.size());
  ref.stats = compute_contact_forces(ref.s, ref.nl, ref.model, ref.walls, ref.dt);
  // random permutation of the owned particles, then rebuild with the extracted history
  std::vector<std::size_t> perm(sim.s.n_owned);
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), std::mt19937_64(8));
  sim.s.permute(perm);
  sim.nl.build(sim.s, h1);
  const auto h2 = sim.nl.extract_history();
  ASSERT_EQ(h1.size(), h2.size());
  for (std::size_t k = 0; k < h1.size(); ++k) {
    EXPECT_EQ(h1[k].id_lo, h2[k].id_lo);
    EXPECT_EQ(h1[k].id_hi, h2[k].id_hi);
    EXPECT_TRUE(h1[k].delta_t == h2[k].delta_t);
  }
  // the next sweep gives the same forces per id (pair forces are bitwise equal; sums may
  // differ by round-off in their order) and the same wall history
  sim.stats = compute_contact_forces(sim.s, sim.nl, sim.model, sim.walls, sim.dt);
  for (std::size_t i = 0; i < sim.s.n_owned; ++i) {
    const std::size_t o = perm[i];
    ASSERT_EQ(sim.s.id[i], ref.s.id[o]);
    EXPECT_NEAR(norm(sim.s.f[i] - ref.s.f[o]), 0.0, 1e-12 * (norm(ref.s.f[o]) + 1e-9));
    for (int w = 0; w < 6; ++w) EXPECT_TRUE(sim.s.wall_history[i][w] == ref.s.wall_history[o][w]);
  }
  EXPECT_EQ(sim.stats.n_contacts, ref.stats.n_contacts);
  // and through sort_by_bin
  sim.nl.sort_by_bin(sim.s);
  sim.nl.build(sim.s, h2);
  const auto h3 = sim.nl.extract_history();
  ASSERT_EQ(h3.size(), h1.size());
  for (std::size_t k = 0; k < h1.size(); ++k) EXPECT_TRUE(h1[k].delta_t == h3[k].delta_t);
}

// The history carried over by index (history_is_extract, the same particles in the same
// order, no ghosts) equals the look-up by id, slot for slot, after the particles moved; and
// the index path is not taken when the order changed or when the history is not the list's.
TEST(DemNeighborList, HistoryByIndexEqualsLookupById) {
  Sim sim = settling_pile(5);
  int checked = 0;
  for (int k = 0; k < 6000; ++k) {
    sim.step();
    if (k % 500 != 499) continue;
    const auto h = sim.nl.extract_history();
    NeighborList by_id = sim.nl, by_index = sim.nl;
    by_id.build(sim.s, h, false);
    by_index.build(sim.s, h, true);
    ASSERT_EQ(by_id.neighbors(), by_index.neighbors());
    ASSERT_EQ(by_id.history().size(), by_index.history().size());
    std::size_t nonzero = 0;
    for (std::size_t q = 0; q < by_id.history().size(); ++q) {
      EXPECT_TRUE(by_id.history()[q] == by_index.history()[q]) << "slot " << q;
      nonzero += norm2(by_id.history()[q]) > 0.0;
    }
    EXPECT_EQ(nonzero, h.size());
    checked += nonzero > 20;
  }
  EXPECT_GE(checked, 5);
  // a history that is not the list's own (here: all of it dropped) is used as given
  NeighborList fresh = sim.nl;
  fresh.build(sim.s, {}, false);
  for (const Vec3& d : fresh.history()) EXPECT_TRUE(d == Vec3{});
  // after a permutation the ids differ: the look-up by id, whatever the flag says
  const auto h = sim.nl.extract_history();
  std::vector<std::size_t> perm(sim.s.n_owned);
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), std::mt19937_64(3));
  sim.s.permute(perm);
  NeighborList a = sim.nl, b = sim.nl;
  a.build(sim.s, h, true);
  b.build(sim.s, h, false);
  ASSERT_EQ(a.history().size(), b.history().size());
  for (std::size_t q = 0; q < a.history().size(); ++q) EXPECT_TRUE(a.history()[q] == b.history()[q]);
  EXPECT_EQ(a.extract_history().size(), h.size());
}

TEST(DemNeighborList, NoHistoryWithoutFriction) {
  Case c = make_case({0.001}, 0.0);
  Sim sim(c, 2e-4);
  EXPECT_FALSE(sim.nl.keeps_history());
  sim.add(0, {0, 0, 0});
  sim.add(0, {0.00099, 0, 0}, {-0.1, 0.1, 0});
  sim.start();
  EXPECT_EQ(sim.stats.n_contacts, 1);
  for (int k = 0; k < 20; ++k) sim.step();
  EXPECT_TRUE(sim.nl.history().empty());
  EXPECT_TRUE(sim.nl.extract_history().empty());
  EXPECT_FALSE(sim.s.has_wall_history);
}

// The sweep visits wall contacts only for the wall rows of the current build (particles within
// the skin of a wall face then). Beads rattling in a small box under gravity: at every step
// the wall contacts the sweep counted equal a brute-force count over every particle and face,
// and the run equals one with skin 0 (list and wall rows rebuilt at every step) exactly.
TEST(DemNeighborList, WallRowsCoverEveryWallContact) {
  Case c = make_case({0.001, 0.0015}, 0.3, 0.2, 0.003);
  c.domain.gravity = {0, 0, -9.81};
  const auto run = [&](double skin, bool brute_check) {
    Sim sim(c, skin);
    std::mt19937_64 rng(5);
    int n = 0;
    for (int ix = 0; ix < 4; ++ix)
      for (int iy = 0; iy < 4; ++iy)
        for (int iz = 0; iz < 3; ++iz) {
          const Vec3 x{-0.0023 + 0.00155 * ix, -0.0023 + 0.00155 * iy, -0.0023 + 0.00155 * iz};
          const Vec3 v{uniform01(rng()) - 0.5, uniform01(rng()) - 0.5, uniform01(rng()) - 0.5};
          sim.add(n++ % 5 == 0 ? 1 : 0, x, v * 0.6);
        }
    sim.start();
    std::int64_t total = 0, builds_before = std::int64_t(sim.nl.builds());
    for (int k = 0; k < 6000; ++k) {
      sim.step();
      total += sim.stats.n_wall_contacts;
      if (!brute_check) continue;
      std::int64_t brute = 0;
      for (std::size_t i = 0; i < sim.s.n_owned; ++i)
        for (int a = 0; a < 3; ++a) {
          brute += sim.s.radius[i] > sim.s.x[i][a] - c.domain.lo[a];
          brute += sim.s.radius[i] > c.domain.hi[a] - sim.s.x[i][a];
        }
      EXPECT_EQ(sim.stats.n_wall_contacts, brute) << "step " << k;
      if (sim.stats.n_wall_contacts != brute) break;
    }
    std::printf("skin %g: %lld wall contact-steps, %lld list builds\n", skin, (long long)total,
                (long long)(std::int64_t(sim.nl.builds()) - builds_before));
    return std::make_pair(total, sim.s.x);
  };
  const auto [total_skin, x_skin] = run(3e-4, true);
  const auto [total_zero, x_zero] = run(0.0, false);
  EXPECT_GT(total_skin, 2000);  // the beads do touch the walls, many times (5329 contact-steps)
  EXPECT_EQ(total_skin, total_zero);
  ASSERT_EQ(x_skin.size(), x_zero.size());
  for (std::size_t i = 0; i < x_skin.size(); ++i) EXPECT_EQ(x_skin[i], x_zero[i]) << "particle " << i;
}
