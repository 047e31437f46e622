// Conservation and orientation properties of the contact sweep:
//  - a cloud of colliding particles with friction and rolling resistance, no gravity, no wall
//    contact: total linear momentum is conserved to round-off (every pair force is applied as
//    +F / -F);
//  - canonical orientation: swapping the storage order of a contacting pair gives bitwise
//    identical forces, torques and trajectories;
//  - ghosts (periodic images on one rank): a pair across a periodic face, computed twice
//    ("newton off" for ghosts), gives the same motion as the same pair without periodicity,
//    and its history is extracted once.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "../unit/test_dem_common.hpp"

using namespace ccdm;
using namespace ccdm::dem;
using namespace ccdm::dem::test;

TEST(DemMomentum, ConservedInCollidingCloud) {
  Case c = make_case({0.001, 0.002}, 0.3, 0.2, 0.05);
  c.materials[0].rolling_friction = 1e-5;
  c.species[0].count = 300;
  c.species[1].count = 40;
  const auto ins = random_insertion(c, {-0.006, -0.006, -0.006}, {0.006, 0.006, 0.006}, 7);
  Sim sim(c, 2e-4);
  std::mt19937_64 rng(3);
  for (const auto& p : ins) {
    const Vec3 rnd{uniform01(rng()) - 0.5, uniform01(rng()) - 0.5, uniform01(rng()) - 0.5};
    sim.add(p.species, p.x, p.x * -200.0 + rnd, rnd * 1000.0);
  }
  sim.start();
  ASSERT_TRUE(has_friction(sim.model) && has_rolling(sim.model));
  const Vec3 p0 = total_momentum(sim.s);
  double scale = 0;
  for (std::size_t i = 0; i < sim.s.n_owned; ++i) scale += norm(sim.s.v[i]) / sim.s.inv_mass[i];
  std::int64_t contacts = 0;
  double max_dev = 0;
  for (int k = 0; k < 2000; ++k) {
    sim.step();
    contacts += sim.stats.n_contacts;
    ASSERT_EQ(sim.stats.n_wall_contacts, 0);
    max_dev = std::max(max_dev, norm(total_momentum(sim.s) - p0));
    if (k % 500 == 499) {  // exercise the reorder + history path
      const auto h = sim.nl.extract_history();
      sim.nl.sort_by_bin(sim.s);
      sim.nl.build(sim.s, h);
    }
  }
  EXPECT_GT(contacts, 20000);
  EXPECT_GT(sim.nl.builds(), 3u);
  EXPECT_LT(max_dev, 1e-13 * scale);
}

namespace {
// Two spheres in an oblique, spinning contact; `swap` stores them in reverse order.
Sim pair_sim(bool swap) {
  Case c = make_case({0.001, 0.002}, 0.3, 0.2, 0.05);
  c.materials[0].rolling_friction = 1e-5;
  Sim sim(c, 1e-4);
  sim.dt = 1e-7;
  const Vec3 xa{-0.0005, 0.0001, 0.00002}, xb{0.001, -0.0001, 0.0};
  const Vec3 va{0.7, 0.2, -0.1}, vb{-0.3, 0.1, 0.05}, wa{10, -300, 50}, wb{-100, 20, 400};
  if (!swap) {
    sim.add(0, xa, va, wa, 5);
    sim.add(1, xb, vb, wb, 9);
  } else {
    sim.add(1, xb, vb, wb, 9);
    sim.add(0, xa, va, wa, 5);
  }
  sim.start();
  return sim;
}
}  // namespace

TEST(DemMomentum, CanonicalOrientationIsStorageIndependent) {
  Sim a = pair_sim(false), b = pair_sim(true);
  int contacts = 0;
  for (int k = 0; k < 400; ++k) {
    a.step();
    b.step();
    contacts += int(a.stats.n_contacts);
    for (std::size_t i = 0; i < 2; ++i) {
      const std::size_t j = 1 - i;  // same particle in b
      ASSERT_EQ(a.s.id[i], b.s.id[j]);
      ASSERT_TRUE(a.s.f[i] == b.s.f[j]) << "step " << k;
      ASSERT_TRUE(a.s.torque[i] == b.s.torque[j]) << "step " << k;
      ASSERT_TRUE(a.s.x[i] == b.s.x[j]) << "step " << k;
      ASSERT_TRUE(a.s.omega[i] == b.s.omega[j]) << "step " << k;
    }
  }
  EXPECT_GT(contacts, 50);
  const auto ha = a.nl.extract_history(), hb = b.nl.extract_history();
  ASSERT_EQ(ha.size(), hb.size());
  for (std::size_t k = 0; k < ha.size(); ++k) EXPECT_TRUE(ha[k].delta_t == hb[k].delta_t);
}

TEST(DemMomentum, PeriodicGhostPairMatchesDirectPair) {
  // Periodic along x with length L: particle 0 near x = +L/2, particle 1 just across the
  // face near x = -L/2. On one rank each gets a ghost image shifted by -/+ L.
  const double L = 0.01;
  Case c = make_case({0.001}, 0.3, 0.2, L / 2);
  c.domain.boundaries = {BoundaryKind::periodic, BoundaryKind::wall, BoundaryKind::wall};
  const Vec3 x0{L / 2 - 0.0004, 0.0, 0.0}, x1{-L / 2 + 0.00055, 0.0002, 0.0};
  const Vec3 v0{0.5, 0.1, 0.0}, v1{-0.4, 0.0, 0.2}, w0{0, 0, 200}, w1{50, 0, 0};
  Sim per(c, 1e-4);
  per.dt = 1e-7;
  per.add(0, x0, v0, w0, 0);
  per.add(0, x1, v1, w1, 1);
  per.s.resize(4);  // ghosts: image of 0 at x - L, image of 1 at x + L
  const auto refresh_ghosts = [&] {
    const Vec3 shift{L, 0, 0};
    for (std::size_t g = 0; g < 2; ++g) per.s.copy_particle(2 + g, per.s, g);
    per.s.x[2] = per.s.x[0] - shift;
    per.s.x[3] = per.s.x[1] + shift;
  };
  Case c_direct = make_case({0.001}, 0.3, 0.2, L);
  Sim dir(c_direct, 1e-4);
  dir.dt = 1e-7;
  dir.add(0, x0, v0, w0, 0);
  dir.add(0, x1 + Vec3{L, 0, 0}, v1, w1, 1);
  init_particle_properties(per.s, c);
  refresh_ghosts();
  per.nl.build(per.s);
  per.stats = compute_contact_forces(per.s, per.nl, per.model, per.walls, per.dt);
  dir.start();
  EXPECT_EQ(per.nl.n_pairs(), 2u);  // (0, image of 1) and (1, image of 0)
  int contacts = 0;
  bool checked_history = false;
  for (int k = 0; k < 300; ++k) {
    integrate_first_half(per.s, per.dt, per.g);
    refresh_ghosts();
    ASSERT_FALSE(per.nl.needs_rebuild(per.s));
    per.stats = compute_contact_forces(per.s, per.nl, per.model, per.walls, per.dt);
    integrate_second_half(per.s, per.dt, per.g);
    dir.step();
    contacts += int(per.stats.n_contacts);
    for (std::size_t i = 0; i < 2; ++i) {
      const double fs = norm(dir.s.f[i]) + 1e-12;
      ASSERT_NEAR(norm(per.s.f[i] - dir.s.f[i]), 0.0, 1e-9 * fs) << "step " << k;
      ASSERT_NEAR(norm(per.s.torque[i] - dir.s.torque[i]), 0.0, 1e-9 * (norm(dir.s.torque[i]) + 1e-15));
    }
    if (!checked_history && per.stats.n_contacts > 0) {
      const auto h = per.nl.extract_history();
      ASSERT_EQ(h.size(), 1u);  // the pair is listed twice, extracted once
      EXPECT_EQ(h[0].id_lo, 0);
      EXPECT_EQ(h[0].id_hi, 1);
      checked_history = true;
    }
  }
  EXPECT_GT(contacts, 100);  // both owned particles see the contact: 2 per step
  EXPECT_TRUE(checked_history);
}
