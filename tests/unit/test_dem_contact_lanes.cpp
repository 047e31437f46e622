// The contact sweep's AVX-512 lane kernel (contact_lanes.hpp) against the scalar sweep:
// forces, torques, pair and wall histories, positions and velocities, and the contact
// statistics must be the same bits, step after step, for both laws that have a lane kernel
// and their options (damping prefactor 6 / 8, tensile force allowed / clamped, rolling
// resistance or none), with mixed
// materials (one species frictionless), walls, list rebuilds, contacts that form and break,
// and a list with ghost rows and histories from zero and denormal to sliding.
#include <gtest/gtest.h>

#include <cstring>
#include <iostream>
#include <random>

#include "ccdm/dem/contact_lanes.hpp"
#include "test_dem_common.hpp"

namespace ccdm::dem::test {
namespace {

template <class T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

bool same_stats(const ContactStats& a, const ContactStats& b) {
  return std::memcmp(&a.max_overlap_ratio, &b.max_overlap_ratio, sizeof(double)) == 0 &&
         a.max_overlap_id_a == b.max_overlap_id_a && a.max_overlap_id_b == b.max_overlap_id_b &&
         a.n_contacts == b.n_contacts && a.n_wall_contacts == b.n_wall_contacts;
}

struct Variant {
  ccdm::ContactModel model;
  double prefactor;
  TensileForce tensile;
  double rolling;  // the glass's rolling friction, m (the frictionless material has none)
  const char* name;
};

const Variant kVariants[] = {
    {ccdm::ContactModel::hertz_mindlin, 6, TensileForce::allow, 0.0, "hertz-mindlin P=6 allow"},
    {ccdm::ContactModel::hertz_mindlin, 8, TensileForce::clamp, 0.0, "hertz-mindlin P=8 clamp"},
    {ccdm::ContactModel::hertz_restitution, 6, TensileForce::allow, 0.0, "hertz-restitution allow"},
    {ccdm::ContactModel::hertz_restitution, 6, TensileForce::clamp, 0.0, "hertz-restitution clamp"},
    {ccdm::ContactModel::hertz_mindlin, 6, TensileForce::allow, 3e-5, "hertz-mindlin P=6 allow, rolling"},
    {ccdm::ContactModel::hertz_restitution, 6, TensileForce::clamp, 3e-5, "hertz-restitution clamp, rolling"},
};

// A 10 mm box of 1, 2 and 1.5 mm spheres (the last of a frictionless, less damped material),
// inserted without overlap, pushed 4 % towards the centre (first contacts at step 0) and
// given random velocities (~1 m/s) and spins, under a strong gravity (a dense pile forms).
Sim make_pile(const Variant& v) {
  Case c = make_case({0.001, 0.002, 0.0015}, 0.3, 0.2, 0.005);
  Material slick = glass(0.0, 0.1);
  slick.name = "slick";
  c.materials.push_back(slick);
  c.materials[0].rolling_friction = v.rolling;
  c.species[2].material = 1;
  c.species[0].count = 300;
  c.species[1].count = 25;
  c.species[2].count = 40;
  c.domain.gravity = {0, 0, -2000.0};  // piles up within the test's few ms
  c.contact.model = v.model;
  c.contact.damping_prefactor = v.prefactor;
  c.contact.tensile_force = v.tensile;
  c.contact.restitution = 0.7;
  Sim sim(c, 1e-4);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const InsertedParticle& p : random_insertion(c, c.domain.lo, c.domain.hi, 11))
    sim.add(p.species, p.x * 0.96, Vec3{u(rng), u(rng), u(rng)}, Vec3{300 * u(rng), 300 * u(rng), 300 * u(rng)});
  return sim;
}

TEST(DemContactLanes, StepsEqualTheScalarSweepBitForBit) {
  if (!detail::cpu_has_pair_lanes()) GTEST_SKIP() << "this CPU has no AVX-512: only the scalar sweep runs";
  for (const Variant& v : kVariants) {
    SCOPED_TRACE(v.name);
    Sim a = make_pile(v), b = make_pile(v);
    detail::set_pair_lanes(false);
    a.start();
    detail::set_pair_lanes(true);
    b.start();
    std::int64_t contacts = 0, broken = 0, wall = 0;
    std::size_t builds0 = a.nl.builds();
    for (int step = 0; step < 1000; ++step) {
      const std::vector<Vec3> h0 = a.nl.history();
      const std::size_t builds = a.nl.builds();
      detail::set_pair_lanes(false);
      a.step();
      detail::set_pair_lanes(true);
      b.step();
      ASSERT_TRUE(same_bytes(a.s.f, b.s.f)) << "force, step " << step;
      ASSERT_TRUE(same_bytes(a.s.torque, b.s.torque)) << "torque, step " << step;
      ASSERT_TRUE(same_bytes(a.nl.history(), b.nl.history())) << "pair history, step " << step;
      ASSERT_TRUE(same_bytes(a.s.wall_history, b.s.wall_history)) << "wall history, step " << step;
      ASSERT_TRUE(same_bytes(a.s.x, b.s.x) && same_bytes(a.s.v, b.s.v) && same_bytes(a.s.omega, b.s.omega))
          << "state, step " << step;
      ASSERT_TRUE(same_stats(a.stats, b.stats)) << "statistics, step " << step;
      contacts += a.stats.n_contacts;
      wall += a.stats.n_wall_contacts;
      if (a.nl.builds() == builds)  // a contact that broke this step: its history went to zero
        for (std::size_t k = 0; k < h0.size(); ++k) broken += !(h0[k] == Vec3{}) && a.nl.history()[k] == Vec3{};
    }
    std::cout << v.name << ": contacts " << contacts << " broken " << broken << " wall " << wall << " builds "
              << a.nl.builds() - builds0 << "\n";
    // the run exercised what it claims to
    EXPECT_GT(contacts, 50000);
    EXPECT_GT(broken, 100);
    EXPECT_GT(wall, 1000);
    EXPECT_GT(a.nl.builds(), builds0 + 5);
  }
  detail::set_pair_lanes(true);
}

// Ghost rows (the neighbour is not owned: no reaction written) and histories of every kind.
TEST(DemContactLanes, GhostRowsAndAnyHistoryEqualTheScalarSweep) {
  if (!detail::cpu_has_pair_lanes()) GTEST_SKIP() << "this CPU has no AVX-512: only the scalar sweep runs";
  for (const Variant& v : kVariants) {
    SCOPED_TRACE(v.name);
    Sim a = make_pile(v);
    a.start();
    for (int step = 0; step < 1000; ++step) a.step();
    // the last 90 particles become ghosts, then the list is rebuilt
    a.s.n_owned = a.s.size() - 90;
    a.nl.build(a.s);
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const double scales[] = {0.0, 4.9e-324, 1e-310, 1e-12, 1e-7, 1e-4};
    for (Vec3& h : a.nl.history()) h = Vec3{u(rng), u(rng), u(rng)} * scales[rng() % 6];
    for (auto& wh : a.s.wall_history)
      for (Vec3& h : wh) h = Vec3{u(rng), u(rng), u(rng)} * scales[rng() % 6];
    Sim b = a;
    for (int sweep = 0; sweep < 3; ++sweep) {
      detail::set_pair_lanes(false);
      const ContactStats sa = compute_contact_forces(a.s, a.nl, a.model, a.walls, a.dt);
      detail::set_pair_lanes(true);
      const ContactStats sb = compute_contact_forces(b.s, b.nl, b.model, b.walls, b.dt);
      if (sweep == 0)
        std::cout << v.name << ": ghost-list contacts " << sa.n_contacts << " of " << a.nl.n_pairs() << " pairs\n";
      ASSERT_GT(sa.n_contacts, 100);
      ASSERT_TRUE(same_bytes(a.s.f, b.s.f)) << "force, sweep " << sweep;
      ASSERT_TRUE(same_bytes(a.s.torque, b.s.torque)) << "torque, sweep " << sweep;
      ASSERT_TRUE(same_bytes(a.nl.history(), b.nl.history())) << "pair history, sweep " << sweep;
      ASSERT_TRUE(same_bytes(a.s.wall_history, b.s.wall_history)) << "wall history, sweep " << sweep;
      ASSERT_TRUE(same_stats(sa, sb)) << "statistics, sweep " << sweep;
      // move every particle a little (contacts form and break between sweeps)
      for (std::size_t i = 0; i < a.s.size(); ++i) {
        const Vec3 d{2e-6 * u(rng), 2e-6 * u(rng), 2e-6 * u(rng)};
        a.s.x[i] += d;
        b.s.x[i] += d;
      }
    }
  }
  detail::set_pair_lanes(true);
}

}  // namespace
}  // namespace ccdm::dem::test
