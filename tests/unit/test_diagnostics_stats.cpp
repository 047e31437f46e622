// Diagnostics: kinetic energy, per-species sums, Lacey index, bed profile, pressure drop,
// each against hand-computed or statistically bounded values.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "ccdm/diagnostics/diagnostics.hpp"

using namespace ccdm;
using namespace ccdm::diagnostics;

namespace {
const double rho = 2500.0;
double mass(double d) { return rho * std::numbers::pi * d * d * d / 6.0; }

// Append one owned particle of diameter d, species s at x.
void add(ParticleStore& p, int s, double d, Vec3 x, Vec3 v = {}, Vec3 w = {}, Vec3 ff = {}) {
  const std::size_t i = p.size();
  p.resize(i + 1);
  p.n_owned = i + 1;
  p.id[i] = std::int64_t(i);
  p.species[i] = s;
  p.radius[i] = d / 2;
  const double m = mass(d);
  p.inv_mass[i] = 1.0 / m;
  p.inv_inertia[i] = 1.0 / (0.4 * m * d * d / 4);
  p.x[i] = x;
  p.v[i] = v;
  p.omega[i] = w;
  p.fluid_force[i] = ff;
}
}  // namespace

TEST(DiagnosticsEnergy, TranslationalPlusRotational) {
  ParticleStore p;
  add(p, 0, 1e-3, {0, 0, 0}, {1, 2, 2}, {10, 0, 0});
  add(p, 1, 2e-3, {0, 0, 0}, {0, 0, -0.5}, {0, 3, 4});
  // a ghost must not count
  p.resize(3);
  p.inv_mass[2] = 1;
  p.v[2] = {100, 0, 0};
  const double m1 = mass(1e-3), m2 = mass(2e-3);
  const double i1 = 0.4 * m1 * 0.25e-6, i2 = 0.4 * m2 * 1e-6;
  const double expect = 0.5 * m1 * 9 + 0.5 * i1 * 100 + 0.5 * m2 * 0.25 + 0.5 * i2 * 25;
  EXPECT_NEAR(kinetic_energy(p), expect, 1e-15 * expect);
}

TEST(DiagnosticsSpecies, MeanZAndForceOverWeight) {
  ParticleStore p;
  const double g = 9.81;
  const double w1 = mass(1e-3) * g, w2 = mass(2e-3) * g;
  add(p, 0, 1e-3, {0, 0, 0.01}, {}, {}, {0, 0, 1.5 * w1});
  add(p, 0, 1e-3, {0, 0, 0.03}, {}, {}, {5, 0, 0.5 * w1});
  add(p, 1, 2e-3, {0, 0, 0.02}, {}, {}, {0, 0, 0.8 * w2});
  const auto s = species_sums(p, 3, {0, 0, -g});
  const auto st = finish_species_stats(s, 3);
  EXPECT_EQ(st.count[0], 2);
  EXPECT_EQ(st.count[1], 1);
  EXPECT_NEAR(st.mean_z[0], 0.02, 1e-15);
  EXPECT_NEAR(st.mean_z[1], 0.02, 1e-15);
  EXPECT_NEAR(st.fz_fluid_over_weight[0], 1.0, 1e-14);
  EXPECT_NEAR(st.fz_fluid_over_weight[1], 0.8, 1e-14);
  EXPECT_TRUE(std::isnan(st.mean_z[2]));
  EXPECT_TRUE(std::isnan(st.fz_fluid_over_weight[2]));
}

TEST(DiagnosticsPressureDrop, BottomMinusTopLayerMean) {
  CellGrid grid{{0, 0, 0}, {1, 1, 1}, {2, 1, 3}};
  // cells 0,1 bottom (p = 10, 20), 2,3 middle, 4,5 top (p = 1, 3); split over two "ranks"
  std::vector<std::int64_t> a{0, 4, 2}, b{5, 1, 3};
  std::vector<double> pa{10, 1, 99}, pb{3, 20, 77};
  const auto sa = pressure_drop_local(grid, a, pa), sb = pressure_drop_local(grid, b, pb);
  std::array<double, 4> s{};
  for (int i = 0; i < 4; ++i) s[i] = sa[i] + sb[i];
  EXPECT_DOUBLE_EQ(finish_pressure_drop(s), 15.0 - 2.0);
}

// Lacey, constructed case, equal sizes, 4 kept samples of 4 particles + one sparse sample:
// x = 3/4, 1/4, 1/2, 1 -> p = 5/8, S^2 = (1/4)(1/64+9/64+1/64+9/64) = 5/64,
// S0^2 = 15/64, SR^2 = 15/256, M = (15/64 - 5/64)/(15/64 - 15/256) = (10/64)/(45/256) = 8/9.
TEST(DiagnosticsLacey, HandComputedEqualSizes) {
  LaceySampling s{CellGrid{{0, 0, 0}, {5, 1, 1}, {5, 1, 1}}, 4};
  ParticleStore p;
  const int flot[5] = {3, 1, 2, 4, 0}, jet[5] = {1, 3, 2, 0, 3};  // sample 4: N = 3 < 4, dropped
  for (int k = 0; k < 5; ++k) {
    for (int i = 0; i < flot[k]; ++i) add(p, 0, 1e-3, {k + 0.5, 0.5, 0.5});
    for (int i = 0; i < jet[k]; ++i) add(p, 1, 1e-3, {k + 0.5, 0.5, 0.5});
  }
  const auto sums = lacey_local_sums(p, s);
  EXPECT_NEAR(finish_lacey(sums, s, 2), 8.0 / 9.0, 1e-12);
}

// Lacey, constructed case, flotsam d and jetsam 2d (volume 8x), two kept samples:
// A: 8 f + 1 j -> N = 9, x = 8/16 = 1/2;  B: 2 f + 1 j -> N = 3, x = 2/10 = 1/5.
// p = 7/20, S^2 = ((3/20)^2 + (3/20)^2)/2 = 9/400, S0^2 = (7/20)(13/20) = 91/400,
// Nbar = 6, SR^2 = 91/2400, M = (82/400)/(455/2400) = 492/455.
TEST(DiagnosticsLacey, HandComputedUnequalSizesAndThreeSpecies) {
  LaceySampling s{CellGrid{{0, 0, 0}, {2, 1, 1}, {2, 1, 1}}, 1};
  ParticleStore p;
  for (int i = 0; i < 8; ++i) add(p, 0, 1e-3, {0.5, 0.5, 0.5});
  add(p, 1, 2e-3, {0.5, 0.5, 0.5});
  for (int i = 0; i < 2; ++i) add(p, 0, 1e-3, {1.5, 0.5, 0.5});
  add(p, 2, 2e-3, {1.5, 0.5, 0.5});  // third species counts as "rest" (not flotsam)
  EXPECT_NEAR(finish_lacey(lacey_local_sums(p, s), s, 3), 492.0 / 455.0, 1e-12);
}

TEST(DiagnosticsLacey, FullySegregatedIsExactlyZero) {
  // 10 x 1 x 20 samples, every sample pure: bottom 12 rows jetsam, top 8 rows flotsam.
  LaceySampling s{CellGrid{{0, 0, 0}, {0.065, 0.008, 0.26}, {10, 1, 20}}, 5};
  ParticleStore p;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  const Vec3 h = s.grid.spacing();
  for (int k = 0; k < 20; ++k)
    for (int i = 0; i < 10; ++i) {
      const int n = 5 + int(u(rng) * 30);
      for (int m = 0; m < n; ++m)
        add(p, k < 12 ? 1 : 0, k < 12 ? 2e-3 : 1e-3,
            {(i + 0.01 + 0.98 * u(rng)) * h.x, 0.004, (k + 0.01 + 0.98 * u(rng)) * h.z});
    }
  EXPECT_EQ(finish_lacey(lacey_local_sums(p, s), s, 2), 0.0);
}

// Random mixture: n = 400 samples of exactly N = 50 equal spheres, each flotsam with
// probability 1/2. Then x_k ~ Binomial(N, 1/2)/N; with sigma^2 = p(1-p)/N,
// E[S^2] = sigma^2 (1 - 1/n) and sd(S^2) ~ sigma^2 sqrt(2/n), so
// M - 1 ~ (SR^2 - S^2)/S0^2 has sd ~ sqrt(2/n)/N = 0.0014 and bias ~ 1/(nN) = 5e-5.
// Bound: |M - 1| < 0.0071 (5 sd). Checked over five seeds.
TEST(DiagnosticsLacey, RandomMixtureNearOne) {
  LaceySampling s{CellGrid{{0, 0, 0}, {20, 1, 20}, {20, 1, 20}}, 10};
  for (int seed = 1; seed <= 5; ++seed) {
    ParticleStore p;
    std::mt19937_64 rng(seed);
    std::bernoulli_distribution coin(0.5);
    std::uniform_real_distribution<double> u(0.01, 0.99);
    for (int k = 0; k < 20; ++k)
      for (int i = 0; i < 20; ++i)
        for (int m = 0; m < 50; ++m) add(p, coin(rng) ? 0 : 1, 1e-3, {i + u(rng), 0.5, k + u(rng)});
    const double m = finish_lacey(lacey_local_sums(p, s), s, 2);
    EXPECT_LT(std::abs(m - 1.0), 0.0071) << "seed " << seed;
  }
}

TEST(DiagnosticsLacey, UndefinedIsNaN) {
  LaceySampling s{CellGrid{{0, 0, 0}, {1, 1, 1}, {2, 1, 1}}, 2};
  ParticleStore p;
  for (int i = 0; i < 4; ++i) add(p, 0, 1e-3, {0.25, 0.5, 0.5});
  EXPECT_TRUE(std::isnan(finish_lacey(lacey_local_sums(p, s), s, 1)));  // one species
  EXPECT_TRUE(std::isnan(finish_lacey(lacey_local_sums(p, s), s, 2)));  // p = 1
  ParticleStore empty;
  EXPECT_TRUE(std::isnan(finish_lacey(lacey_local_sums(empty, s), s, 2)));
}

// Profile of a constructed bed: 2 layers between z = 0.01 and 0.03.
// layer 0 [0.01, 0.02): 2 jetsam (z = 0.01, 0.015) + 1 flotsam (0.019);
// layer 1 [0.02, 0.03]: 3 flotsam (0.02, 0.025, 0.03 on the top edge).
TEST(DiagnosticsProfile, ConstructedBed) {
  ParticleStore a, b;  // two "ranks"
  add(a, 1, 2e-3, {0, 0, 0.01});
  add(a, 0, 1e-3, {0, 0, 0.025});
  add(b, 1, 2e-3, {0, 0, 0.015});
  add(b, 0, 1e-3, {0, 0, 0.019});
  add(b, 0, 1e-3, {0, 0, 0.02});
  add(b, 0, 1e-3, {0, 0, 0.03});
  const auto ea = bed_extent_local(a), eb = bed_extent_local(b);
  const double z_lo = std::min(ea[0], eb[0]), z_hi = -std::min(ea[1], eb[1]);
  EXPECT_EQ(z_lo, 0.01);
  EXPECT_EQ(z_hi, 0.03);
  auto sa = profile_local_sums(a, 2, z_lo, z_hi, 2), sb = profile_local_sums(b, 2, z_lo, z_hi, 2);
  for (std::size_t i = 0; i < sa.size(); ++i) sa[i] += sb[i];
  const Profile pr = finish_profile(sa, 2, z_lo, z_hi, 2);
  ASSERT_EQ(pr.z_edges.size(), 3u);
  EXPECT_NEAR(pr.z_edges[1], 0.02, 1e-17);
  EXPECT_EQ(pr.z_edges[2], 0.03);
  EXPECT_EQ(pr.count[0 * 2 + 0], 1);
  EXPECT_EQ(pr.count[0 * 2 + 1], 2);
  EXPECT_EQ(pr.count[1 * 2 + 0], 3);
  EXPECT_EQ(pr.count[1 * 2 + 1], 0);
  const double mf = mass(1e-3), mj = mass(2e-3);
  EXPECT_NEAR(pr.mass_fraction[0], mf / (mf + 2 * mj), 1e-14);
  EXPECT_NEAR(pr.mass_fraction[1], 2 * mj / (mf + 2 * mj), 1e-14);
  EXPECT_EQ(pr.mass_fraction[2], 1.0);
  EXPECT_EQ(pr.mass_fraction[3], 0.0);
}

TEST(DiagnosticsProfile, EmptyLayerIsNaN) {
  ParticleStore a;
  add(a, 0, 1e-3, {0, 0, 0.0});
  add(a, 0, 1e-3, {0, 0, 0.3});
  const Profile pr = finish_profile(profile_local_sums(a, 1, 0.0, 0.3, 3), 1, 0.0, 0.3, 3);
  EXPECT_EQ(pr.count[0], 1);
  EXPECT_EQ(pr.count[1], 0);
  EXPECT_TRUE(std::isnan(pr.mass_fraction[1]));
  EXPECT_EQ(pr.count[2], 1);
}

// The local-sums design: particles split over three "ranks" give, after summing the arrays,
// exactly (to rounding) the statistics of the whole set on one rank.
TEST(DiagnosticsSums, SplitOverRanksEqualsSerial) {
  LaceySampling s{CellGrid{{0, 0, 0}, {0.065, 0.008, 0.26}, {10, 1, 20}}, 5};
  ParticleStore all, part[3];
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < 3000; ++i) {
    const int sp = u(rng) < 0.8 ? 0 : 1;
    const Vec3 x{u(rng) * 0.065, u(rng) * 0.008, u(rng) * u(rng) * 0.26};
    const Vec3 v{u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5}, ff{0, 0, 1e-5 * u(rng)};
    add(all, sp, sp ? 2e-3 : 1e-3, x, v, v, ff);
    add(part[i % 3], sp, sp ? 2e-3 : 1e-3, x, v, v, ff);
  }
  auto sum3 = [&](auto fn) {
    auto a = fn(part[0]);
    for (int r = 1; r < 3; ++r) {
      const auto b = fn(part[r]);
      for (std::size_t i = 0; i < a.size(); ++i) a[i] += b[i];
    }
    return a;
  };
  const double m_all = finish_lacey(lacey_local_sums(all, s), s, 2);
  const double m_split = finish_lacey(sum3([&](const ParticleStore& p) { return lacey_local_sums(p, s); }), s, 2);
  EXPECT_TRUE(std::isfinite(m_all));
  EXPECT_NEAR(m_split, m_all, 1e-12);
  const auto st_all = finish_species_stats(species_sums(all, 2, {0, 0, -9.81}), 2);
  const auto st_split = finish_species_stats(sum3([&](const ParticleStore& p) {
                                               return species_sums(p, 2, {0, 0, -9.81});
                                             }),
                                             2);
  for (int sp = 0; sp < 2; ++sp) {
    EXPECT_EQ(st_split.count[std::size_t(sp)], st_all.count[std::size_t(sp)]);
    EXPECT_NEAR(st_split.mean_z[std::size_t(sp)], st_all.mean_z[std::size_t(sp)], 1e-14);
    EXPECT_NEAR(st_split.fz_fluid_over_weight[std::size_t(sp)], st_all.fz_fluid_over_weight[std::size_t(sp)], 1e-12);
  }
  double e_split = 0;
  for (const auto& p : part) e_split += kinetic_energy(p);
  EXPECT_NEAR(e_split, kinetic_energy(all), 1e-14 * kinetic_energy(all));
  // profile: extent by min, sums by addition
  std::array<double, 2> ext{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
  for (const auto& p : part) {
    const auto e = bed_extent_local(p);
    ext = {std::min(ext[0], e[0]), std::min(ext[1], e[1])};
  }
  const auto ea = bed_extent_local(all);
  EXPECT_EQ(ext, ea);
  const auto pa = finish_profile(profile_local_sums(all, 2, ea[0], -ea[1], 10), 2, ea[0], -ea[1], 10);
  const auto ps =
      finish_profile(sum3([&](const ParticleStore& p) { return profile_local_sums(p, 2, ext[0], -ext[1], 10); }), 2,
                     ext[0], -ext[1], 10);
  EXPECT_EQ(ps.count, pa.count);
  for (std::size_t i = 0; i < pa.mass_fraction.size(); ++i)
    EXPECT_NEAR(ps.mass_fraction[i], pa.mass_fraction[i], 1e-14);
}
