// The contact sweep's lane kernels (contact_lanes.hpp: the AVX-512 law, the AVX-512 and AVX2
// collect passes with the scalar law) against the scalar sweep: forces, torques, pair and
// wall histories, positions and velocities, and the contact statistics must be the same bits,
// step after step, for both laws that have a lane kernel and their options (damping
// prefactor 6 / 8, tensile force allowed / clamped, rolling resistance or none), for
// linear-spring-dashpot and a frictionless case (collect pass only), with mixed materials
// (one species frictionless), walls, list rebuilds, contacts that form and break, and a list
// with ghost rows and histories from zero and denormal to sliding; and the list build's lane
// candidate tests against the scalar build.
#include <gtest/gtest.h>

#include <cstring>
#include <iostream>
#include <random>
#include <string>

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
  double mu;       // the glass's sliding friction
  const char* name;
};

const Variant kVariants[] = {
    {ccdm::ContactModel::hertz_mindlin, 6, TensileForce::allow, 0.0, 0.3, "hertz-mindlin P=6 allow"},
    {ccdm::ContactModel::hertz_mindlin, 8, TensileForce::clamp, 0.0, 0.3, "hertz-mindlin P=8 clamp"},
    {ccdm::ContactModel::hertz_restitution, 6, TensileForce::allow, 0.0, 0.3, "hertz-restitution allow"},
    {ccdm::ContactModel::hertz_restitution, 6, TensileForce::clamp, 0.0, 0.3, "hertz-restitution clamp"},
    {ccdm::ContactModel::hertz_mindlin, 6, TensileForce::allow, 3e-5, 0.3, "hertz-mindlin P=6 allow, rolling"},
    {ccdm::ContactModel::hertz_restitution, 6, TensileForce::clamp, 3e-5, 0.3, "hertz-restitution clamp, rolling"},
    // laws without a lane kernel: the collect pass in lanes, the scalar law
    {ccdm::ContactModel::linear_spring_dashpot, 6, TensileForce::allow, 0.0, 0.3, "linear-spring-dashpot"},
    {ccdm::ContactModel::hertz_mindlin, 6, TensileForce::allow, 0.0, 0.0, "hertz-mindlin frictionless"},
};

// A 10 mm box of 1, 2 and 1.5 mm spheres (the last of a frictionless, less damped material),
// inserted without overlap, pushed 4 % towards the centre (first contacts at step 0) and
// given random velocities (~1 m/s) and spins, under a strong gravity (a dense pile forms).
Sim make_pile(const Variant& v) {
  Case c = make_case({0.001, 0.002, 0.0015}, v.mu, 0.2, 0.005);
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
  c.contact.normal_stiffness = 2000.0;  // linear-spring-dashpot
  Sim sim(c, 1e-4);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const InsertedParticle& p : random_insertion(c, c.domain.lo, c.domain.hi, 11))
    sim.add(p.species, p.x * 0.96, Vec3{u(rng), u(rng), u(rng)}, Vec3{300 * u(rng), 300 * u(rng), 300 * u(rng)});
  return sim;
}

// The modes this CPU has besides the scalar one (the scalar sweep is the reference).
std::vector<detail::LaneMode> lane_modes() {
  std::vector<detail::LaneMode> m;
  if (detail::cpu_has_avx2_collect()) m.push_back(detail::LaneMode::avx2);
  if (detail::cpu_has_pair_lanes()) m.push_back(detail::LaneMode::avx512);
  return m;
}
const char* mode_name(detail::LaneMode m) { return m == detail::LaneMode::avx512 ? "avx512" : "avx2"; }

TEST(DemContactLanes, StepsEqualTheScalarSweepBitForBit) {
  const std::vector<detail::LaneMode> modes = lane_modes();
  if (modes.empty()) GTEST_SKIP() << "this CPU has neither AVX2 nor AVX-512: only the scalar sweep runs";
  for (const Variant& v : kVariants)
    for (const detail::LaneMode mode : modes) {
      SCOPED_TRACE(std::string(v.name) + ", " + mode_name(mode));
      Sim a = make_pile(v), b = make_pile(v);
      detail::set_lane_mode(detail::LaneMode::scalar);
      a.start();
      detail::set_lane_mode(mode);
      ASSERT_EQ(detail::lane_mode(), mode);
      b.start();
      std::int64_t contacts = 0, broken = 0, wall = 0;
      std::size_t builds0 = a.nl.builds();
      for (int step = 0; step < 1000; ++step) {
        const std::vector<Vec3> h0 = a.nl.history();
        const std::size_t builds = a.nl.builds();
        detail::set_lane_mode(detail::LaneMode::scalar);
        a.step();
        detail::set_lane_mode(mode);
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
      std::cout << v.name << ", " << mode_name(mode) << ": contacts " << contacts << " broken " << broken << " wall "
                << wall << " builds " << a.nl.builds() - builds0 << "\n";
      // the run exercised what it claims to
      EXPECT_GT(contacts, 50000);
      if (v.mu > 0) {
        EXPECT_GT(broken, 100);
      }
      EXPECT_GT(wall, 1000);
      EXPECT_GT(a.nl.builds(), builds0 + 5);
    }
  detail::set_pair_lanes(true);
}

// Ghost rows (the neighbour is not owned: no reaction written) and histories of every kind.
TEST(DemContactLanes, GhostRowsAndAnyHistoryEqualTheScalarSweep) {
  const std::vector<detail::LaneMode> modes = lane_modes();
  if (modes.empty()) GTEST_SKIP() << "this CPU has neither AVX2 nor AVX-512: only the scalar sweep runs";
  for (const Variant& v : kVariants)
    for (const detail::LaneMode mode : modes) {
      SCOPED_TRACE(std::string(v.name) + ", " + mode_name(mode));
      Sim a = make_pile(v);
      detail::set_lane_mode(mode);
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
        detail::set_lane_mode(detail::LaneMode::scalar);
        const ContactStats sa = compute_contact_forces(a.s, a.nl, a.model, a.walls, a.dt);
        detail::set_lane_mode(mode);
        const ContactStats sb = compute_contact_forces(b.s, b.nl, b.model, b.walls, b.dt);
        if (sweep == 0)
          std::cout << v.name << ", " << mode_name(mode) << ": ghost-list contacts " << sa.n_contacts << " of "
                    << a.nl.n_pairs() << " pairs\n";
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

// The neighbour list built with the lanes' candidate tests is the scalar build's list.
TEST(DemContactLanes, ListBuildEqualsTheScalarBuild) {
  if (!detail::cpu_has_pair_lanes()) GTEST_SKIP() << "this CPU has no AVX-512: only the scalar build runs";
  const Variant& v = kVariants[0];
  Sim a = make_pile(v);
  a.start();
  for (int step = 0; step < 600; ++step) a.step();
  for (const std::size_t ghosts : {std::size_t(0), std::size_t(90)}) {
    a.s.n_owned = a.s.size() - ghosts;
    NeighborList l0(1e-4, true), l1(1e-4, true);
    detail::set_lane_mode(detail::LaneMode::scalar);
    l0.build(a.s);
    detail::set_lane_mode(detail::LaneMode::avx512);
    l1.build(a.s);
    EXPECT_GT(l0.n_pairs(), 400u);
    EXPECT_EQ(l0.offsets(), l1.offsets()) << ghosts << " ghosts";
    EXPECT_EQ(l0.ghost_begin(), l1.ghost_begin()) << ghosts << " ghosts";
    EXPECT_EQ(l0.neighbors(), l1.neighbors()) << ghosts << " ghosts";
  }
  detail::set_pair_lanes(true);
}

}  // namespace
}  // namespace ccdm::dem::test
