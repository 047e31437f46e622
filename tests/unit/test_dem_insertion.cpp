// Random insertion (the paper's 25 000-particle binary mixture in its bed, PHYSICS.md 0)
// and particle properties (masses against targets.json "bed", a copy of
// /work/shared/reference/targets.json).
#include <gtest/gtest.h>

#include <chrono>
#include <numbers>

#include "test_dem_common.hpp"

using namespace ccdm;
using namespace ccdm::dem;
using namespace ccdm::dem::test;

namespace {
Case paper_case() {
  Case c = make_case({0.001, 0.002}, 0.3, 0.2);
  c.domain.lo = {0, 0, 0};
  c.domain.hi = {0.065, 0.0081, 0.26};
  c.domain.gravity = {0, 0, -9.81};
  c.species[0].name = "flotsam";
  c.species[0].count = 22223;
  c.species[1].name = "jetsam";
  c.species[1].count = 2777;
  return c;
}
}  // namespace

TEST(DemInsertion, PaperMixtureCountsNoOverlapInsideFast) {
  const Case c = paper_case();
  const auto t0 = std::chrono::steady_clock::now();
  const auto ins = random_insertion(c, c.domain.lo, c.domain.hi, 1);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(seconds, 1.0);
  ASSERT_EQ(ins.size(), 25000u);
  std::size_t n_small = 0;
  ParticleStore s;
  s.resize(ins.size());
  s.n_owned = ins.size();
  for (std::size_t i = 0; i < ins.size(); ++i) {
    n_small += ins[i].species == 0;
    s.id[i] = std::int64_t(i);
    s.species[i] = ins[i].species;
    s.x[i] = ins[i].x;
  }
  EXPECT_EQ(n_small, 22223u);
  // largest first
  EXPECT_EQ(ins.front().species, 1);
  EXPECT_EQ(ins.back().species, 0);
  init_particle_properties(s, c);
  for (std::size_t i = 0; i < s.size(); ++i)
    for (int a = 0; a < 3; ++a) {
      ASSERT_GE(s.x[i][a] - s.radius[i], c.domain.lo[a]);
      ASSERT_LE(s.x[i][a] + s.radius[i], c.domain.hi[a]);
    }
  // no overlaps: a list with zero skin holds exactly the overlapping pairs
  NeighborList nl(0.0, false);
  nl.build(s);
  EXPECT_EQ(nl.n_pairs(), 0u);
  // the check itself finds overlaps when there are some
  s.x[1] = s.x[0] + Vec3{0.0015, 0, 0};
  nl.build(s);
  EXPECT_GE(nl.n_pairs(), 1u);
}

TEST(DemInsertion, DeterministicPerSeed) {
  Case c = paper_case();
  c.species[0].count = 2000;
  c.species[1].count = 200;
  const auto a = random_insertion(c, c.domain.lo, c.domain.hi, 17);
  const auto b = random_insertion(c, c.domain.lo, c.domain.hi, 17);
  const auto d = random_insertion(c, c.domain.lo, c.domain.hi, 18);
  ASSERT_EQ(a.size(), b.size());
  bool differs = false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(a[i].x == b[i].x);
    EXPECT_EQ(a[i].species, b[i].species);
    differs = differs || !(a[i].x == d[i].x);
  }
  EXPECT_TRUE(differs);
  // a sub-region is respected
  const Vec3 lo{0.01, 0.0, 0.05}, hi{0.05, 0.0081, 0.2};
  for (const auto& p : random_insertion(c, lo, hi, 2)) {
    const double r = 0.5 * c.species[std::size_t(p.species)].diameter;
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(p.x[k], lo[k] + r);
      EXPECT_LE(p.x[k], hi[k] - r);
    }
  }
}

TEST(DemInsertion, TooManyParticlesIsInputError) {
  Case c = paper_case();
  c.species[1].count = 40000;  // 1.7e-4 m^3 of 2 mm spheres in a 1.4e-4 m^3 box
  try {
    random_insertion(c, c.domain.lo, c.domain.hi, 1, 200);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("jetsam"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("insertion.region"), std::string::npos) << e.what();
  }
  // a particle wider than the region
  EXPECT_THROW(random_insertion(c, {0, 0, 0}, {0.0015, 0.1, 0.1}, 1), InputError);
}

TEST(DemInsertion, ParticleProperties) {
  const Case c = paper_case();
  const auto bed = load_reference("targets.json")["bed"];
  ParticleStore s;
  s.resize(2);
  s.n_owned = 2;
  s.species = {0, 1};
  init_particle_properties(s, c);
  const double m_small = bed["mass_flotsam"].get<double>() / 22223, m_large = bed["mass_jetsam"].get<double>() / 2777;
  EXPECT_NEAR(1.0 / s.inv_mass[0], m_small, 1e-12 * m_small);
  EXPECT_NEAR(1.0 / s.inv_mass[1], m_large, 1e-12 * m_large);
  EXPECT_DOUBLE_EQ(s.radius[1], 0.001);
  EXPECT_NEAR(1.0 / s.inv_inertia[0], 0.4 * m_small * 0.0005 * 0.0005, 1e-12 * 0.4 * m_small * 0.0005 * 0.0005);
  EXPECT_TRUE(s.has_wall_history);  // friction 0.3
  EXPECT_EQ(s.wall_history.size(), 2u);
}
