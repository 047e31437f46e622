// Velocity Verlet (exact for constant forces) and the health checks.
#include <gtest/gtest.h>

#include <limits>

#include "ccdm/dem/health.hpp"
#include "test_dem_common.hpp"

using namespace ccdm;
using namespace ccdm::dem;
using namespace ccdm::dem::test;

namespace {
ParticleStore one_particle() {
  ParticleStore s;
  s.resize(2);
  s.n_owned = 1;  // slot 1 is a ghost: never integrated
  s.id = {3, 4};
  s.species = {0, 0};
  s.inv_mass = {2.0, 2.0};
  s.inv_inertia = {10.0, 10.0};
  s.radius = {0.001, 0.001};
  return s;
}
}  // namespace

TEST(DemIntegrator, ExactForConstantForces) {
  ParticleStore s = one_particle();
  const Vec3 g{0, 0, -9.81}, f{0.3, 0, 0}, ff{0, 0.1, 0}, tq{0, 0, 0.01};
  const Vec3 x0{1, 2, 3}, v0{0.5, -0.5, 1};
  s.x[0] = x0;
  s.v[0] = v0;
  s.fluid_force[0] = ff;
  s.x[1] = {7, 7, 7};
  const double dt = 1e-3;
  const int n = 1000;
  for (int k = 0; k < n; ++k) {
    s.f[0] = f;
    s.torque[0] = tq;
    integrate_first_half(s, dt, g);
    s.f[0] = f;  // "recomputed" forces
    integrate_second_half(s, dt, g);
  }
  const double t = n * dt;
  const Vec3 a = (f + ff) * 2.0 + g;
  const Vec3 x = x0 + v0 * t + a * (0.5 * t * t), v = v0 + a * t;
  EXPECT_NEAR(norm(s.x[0] - x), 0.0, 1e-12);
  EXPECT_NEAR(norm(s.v[0] - v), 0.0, 1e-12);
  EXPECT_NEAR(norm(s.omega[0] - tq * (10.0 * t)), 0.0, 1e-12);
  EXPECT_TRUE(s.x[1] == (Vec3{7, 7, 7}));  // ghost untouched
  EXPECT_TRUE(s.v[1] == Vec3{});
}

TEST(DemIntegrator, FixedParticleFeelsNoGravity) {
  ParticleStore s = one_particle();
  s.inv_mass[0] = 0.0;
  s.x[0] = {1, 1, 1};
  integrate_first_half(s, 1e-3, {0, 0, -9.81});
  integrate_second_half(s, 1e-3, {0, 0, -9.81});
  EXPECT_TRUE(s.x[0] == (Vec3{1, 1, 1}));
  EXPECT_TRUE(s.v[0] == Vec3{});
}

namespace {
// 'n' owned particles and 3 ghosts with random state (full mantissas), some fixed (1/m = 0).
ParticleStore random_particles(std::size_t n, std::vector<Vec3>& x0) {
  ParticleStore a;
  a.resize(n + 3);
  a.n_owned = n;  // 3 ghosts: never integrated
  std::uint64_t r = 12345;
  auto rnd = [&r] {  // deterministic values in (-1, 1) with full mantissas
    r = r * 6364136223846793005ull + 1442695040888963407ull;
    return double(r >> 11) * 0x1.0p-52 - 1.0;
  };
  auto rv = [&] { return Vec3{rnd(), rnd(), rnd()}; };
  x0.assign(n, Vec3{});
  for (std::size_t i = 0; i < n + 3; ++i) {
    a.id[i] = std::int64_t(i);
    a.x[i] = rv() * 1e-2;
    a.v[i] = rv();
    a.omega[i] = rv() * 10.0;
    a.f[i] = rv() * 1e-3;
    a.fluid_force[i] = rv() * 1e-4;
    a.torque[i] = rv() * 1e-7;
    a.inv_mass[i] = i % 17 == 0 ? 0.0 : 1e3 * (1.5 + rnd());
    a.inv_inertia[i] = 1e8 * (1.5 + rnd());
    a.radius[i] = 1e-3;
    if (i < n) x0[i] = a.x[i] + rv() * 1e-6;
  }
  return a;
}
}  // namespace

// The integrator's loops (AVX2 lanes four particles at a time where the CPU has them, the rest
// one by one) against the scalar expressions of integrator.hpp, particle by particle, exactly.
TEST(DemIntegrator, EveryParticleGetsTheScalarExpression) {
  const Vec3 g{0.3, -0.2, -9.81};
  const double dt = 2.5e-6, h = 0.5 * dt;
  for (const std::size_t n : {std::size_t(1), std::size_t(7), std::size_t(64), std::size_t(259)})
    for (const bool fluid : {false, true}) {
      std::vector<Vec3> x0;
      const ParticleStore a = random_particles(n, x0);
      ParticleStore b = a, c = a, d = a;
      integrate_first_half(b, dt, g, fluid);
      const bool moved = integrate_first_half_moved(c, dt, g, fluid, x0.data(), 4e-12);
      integrate_second_half(d, dt, g, fluid);
      bool want_moved = false;
      for (std::size_t i = 0; i < n + 3; ++i) {
        Vec3 v = a.v[i], w = a.omega[i], x = a.x[i];
        if (i < n) {
          const double gi = a.inv_mass[i] > 0.0 ? h : 0.0;
          const Vec3 f = fluid ? a.f[i] + a.fluid_force[i] : a.f[i];
          v += f * (a.inv_mass[i] * h) + g * gi;
          w += a.torque[i] * (a.inv_inertia[i] * h);
          x += v * dt;
          want_moved = want_moved || norm2(x - x0[i]) > 4e-12;
        }
        ASSERT_TRUE(d.v[i] == v && d.omega[i] == w && d.x[i] == a.x[i]) << "second half, particle " << i;
        ASSERT_TRUE(b.v[i] == v && b.omega[i] == w && b.x[i] == x) << "first half, particle " << i;
        ASSERT_TRUE(c.v[i] == v && c.omega[i] == w && c.x[i] == x) << "first half (moved), particle " << i;
      }
      EXPECT_EQ(moved, want_moved) << n;
    }
}

// The driver's pending second half kick, done in the next step's first pass, must give the
// doubles of the two passes it replaces, with and without the fluid force and the rebuild test.
TEST(DemIntegrator, PendingKickInTheFirstPassEqualsTwoPasses) {
  const std::size_t n = 257;
  std::vector<Vec3> x0;
  const ParticleStore a = random_particles(n, x0);
  const Vec3 g{0, 0, -9.81};
  const double dt = 2.5e-6;
  for (const bool fluid : {false, true})
    for (const double lim2 : {-1.0, 1e-12, 1.0}) {  // the rebuild test: none / some / all moved
      ParticleStore b = a, c = a;
      integrate_second_half(b, dt, g, fluid);
      bool moved_b = false, moved_c = false;
      if (lim2 < 0) {
        integrate_first_half(b, dt, g, fluid);
        integrate_pending_and_first_half(c, dt, g, fluid);
      } else {
        moved_b = integrate_first_half_moved(b, dt, g, fluid, x0.data(), lim2);
        moved_c = integrate_pending_and_first_half_moved(c, dt, g, fluid, x0.data(), lim2);
      }
      EXPECT_EQ(moved_b, moved_c);
      if (lim2 == 1e-12) {
        EXPECT_TRUE(moved_c);
      }
      if (lim2 == 1.0) {
        EXPECT_FALSE(moved_c);
      }
      for (std::size_t i = 0; i < n + 3; ++i) {
        ASSERT_TRUE(b.x[i] == c.x[i]) << "x of " << i << " (fluid " << fluid << ")";
        ASSERT_TRUE(b.v[i] == c.v[i]) << "v of " << i;
        ASSERT_TRUE(b.omega[i] == c.omega[i]) << "omega of " << i;
      }
      EXPECT_FALSE(b.v[1] == a.v[1]);  // something happened (particle 0 is fixed)
    }
}

TEST(DemHealth, FindsNonFiniteAndEscapedParticles) {
  ParticleStore s;
  s.resize(4);
  s.n_owned = 3;
  s.id = {10, 11, 12, 13};
  for (std::size_t i = 0; i < 4; ++i) s.x[i] = {0.5, 0.5, 0.5};
  const Vec3 lo{0, 0, 0}, hi{1, 1, 1};
  std::string msg;
  EXPECT_EQ(find_unhealthy(s, lo, hi, &msg), -1);
  s.x[3].z = -5;  // ghosts are not checked
  EXPECT_EQ(find_unhealthy(s, lo, hi, &msg), -1);
  s.v[1].y = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(find_unhealthy(s, lo, hi, &msg), 1);
  EXPECT_NE(msg.find("id 11"), std::string::npos) << msg;
  EXPECT_NE(msg.find("velocity"), std::string::npos) << msg;
  s.v[1].y = 0;
  s.x[2].z = -0.01;
  EXPECT_EQ(find_unhealthy(s, lo, hi, &msg), 2);
  EXPECT_NE(msg.find("id 12"), std::string::npos) << msg;
  EXPECT_NE(msg.find("z-"), std::string::npos) << msg;
  EXPECT_EQ(find_unhealthy(s, lo, hi, &msg, {true, true, false}), -1);  // z periodic
  s.omega[0].x = std::numeric_limits<double>::infinity();
  EXPECT_EQ(find_unhealthy(s, lo, hi, &msg), 0);
  EXPECT_NE(msg.find("angular velocity"), std::string::npos) << msg;
}

TEST(DemHealth, OverlapLimitFromSweep) {
  Case c = make_case({0.001}, 0.3);
  Sim sim(c, 1e-4);
  sim.add(0, {0, 0, 0}, {}, {}, 21);
  sim.add(0, {0.0009, 0, 0}, {}, {}, 22);                   // 10 % overlap with 21
  sim.add(0, {0, 0, c.domain.lo.z + 0.00049}, {}, {}, 23);  // 1 % of d into the z- wall
  sim.start();
  EXPECT_NEAR(sim.stats.max_overlap_ratio, 0.1, 1e-9);
  EXPECT_EQ(sim.stats.n_contacts, 1);
  EXPECT_EQ(sim.stats.n_wall_contacts, 1);
  std::string msg;
  EXPECT_FALSE(overlap_exceeded(sim.stats, 0.2, &msg));
  EXPECT_TRUE(overlap_exceeded(sim.stats, 0.05, &msg));
  EXPECT_NE(msg.find("id 21"), std::string::npos) << msg;
  EXPECT_NE(msg.find("id 22"), std::string::npos) << msg;
  ContactStats w;
  w.max_overlap_ratio = 0.3;
  w.max_overlap_id_a = 5;
  w.max_overlap_id_b = -1 - 4;  // z- face
  EXPECT_TRUE(overlap_exceeded(w, 0.1, &msg));
  EXPECT_NE(msg.find("z- wall"), std::string::npos) << msg;
}
