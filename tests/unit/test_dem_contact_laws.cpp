// Contact-law coefficient tables and pair kernels in isolation: Mindlin-Deresiewicz
// consistency (restitution_targets.json "mindlin", a copy of /work/shared/reference/),
// mixing rules, Coulomb cap, clamp, dissipation sign, history projection, registry.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

#include "ccdm/dem/time_scales.hpp"
#include "test_dem_common.hpp"

using namespace ccdm;
using namespace ccdm::dem;
using namespace ccdm::dem::test;

namespace {
ContactState random_state(std::mt19937_64& rng, double dn) {
  ContactState s;
  Vec3 n{uniform01(rng()) - 0.5, uniform01(rng()) - 0.5, uniform01(rng()) - 0.5};
  s.n = n / norm(n);
  s.dn = dn;
  s.r_star = 2.5e-4;
  s.m_star = 6.544985e-7;
  s.v_rel = Vec3{uniform01(rng()) - 0.5, uniform01(rng()) - 0.5, uniform01(rng()) - 0.5} * 2.0;
  s.omega_rel = Vec3{uniform01(rng()) - 0.5, uniform01(rng()) - 0.5, uniform01(rng()) - 0.5} * 100.0;
  return s;
}
}  // namespace

TEST(DemContactLaws, MindlinStiffnessConsistency) {
  const auto ref = load_reference("restitution_targets.json")["mindlin"];
  const Case c = make_case({0.001});
  const HertzMindlin m = HertzMindlin::from_case(c);
  const auto& k = m.table.at(0, 0);
  EXPECT_NEAR(k.dtmax_factor, ref["dtmax_over_dn"].get<double>(), 1e-12);
  EXPECT_NEAR(HertzMindlin::initial_tangential_stiffness(k, 2.5e-4, 1e-6), ref["kt0_at_1um"].get<double>(),
              1e-9 * ref["kt0_at_1um"].get<double>());
  // and 8 G* sqrt(R* dn) with G* from its own formula
  const double g_star = 1.0 / (2 * 2 * (2 - 0.3) * (1 + 0.3) / 1e8);
  EXPECT_NEAR(HertzMindlin::initial_tangential_stiffness(k, 2.5e-4, 1e-6), 8 * g_star * std::sqrt(2.5e-4 * 1e-6),
              1e-9 * ref["kt_mindlin_at_1um"].get<double>());
  // E* of equal materials: E / (2 (1 - nu^2))
  EXPECT_NEAR(k.e_star, load_reference("restitution_targets.json")["hertz_elastic_1mm_pair_v1"]["E_star"].get<double>(),
              1e-6);
}

TEST(DemContactLaws, MixedMaterialsAndWallTable) {
  Case c = make_case({0.001, 0.002});
  Material steel;
  steel.name = "steel";
  steel.density = 7800;
  steel.youngs_modulus = 2e11;
  steel.poisson_ratio = 0.25;
  steel.sliding_friction = 0.5;
  steel.rolling_friction = 2e-5;
  steel.damping = 0.1;
  c.materials.push_back(steel);
  c.species[1].material = 1;
  c.wall_material = 1;
  const HertzMindlin m = HertzMindlin::from_case(c);
  const auto& k01 = m.table.at(0, 1);
  const auto& k10 = m.table.at(1, 0);
  const double e_star = 1.0 / ((1 - 0.09) / 1e8 + (1 - 0.0625) / 2e11);
  const double g_star = 1.0 / (2 * 1.7 * 1.3 / 1e8 + 2 * 1.75 * 1.25 / 2e11);
  EXPECT_NEAR(k01.e_star, e_star, 1e-9 * e_star);
  EXPECT_EQ(k01.e_star, k10.e_star);
  EXPECT_NEAR(k01.mu, 0.4, 1e-15);
  EXPECT_NEAR(k01.mu_r, 1e-5, 1e-18);
  EXPECT_NEAR(k01.c_n, 0.15, 1e-15);
  EXPECT_NEAR(k01.dtmax_factor, 0.4 * e_star / (4 * g_star), 1e-12);
  // species 0 (glass) against the steel wall = the glass-steel pair; species 1 against the
  // wall = steel-steel
  EXPECT_EQ(m.table.at_wall(0).e_star, k01.e_star);
  EXPECT_NEAR(m.table.at_wall(1).e_star, 2e11 / (2 * (1 - 0.0625)), 1e-3);
  EXPECT_TRUE(m.friction);
  EXPECT_TRUE(m.rolling);
}

TEST(DemContactLaws, CoulombCapStoresDtMax) {
  const HertzMindlin m = HertzMindlin::from_case(make_case({0.001}));
  const auto& k = m.table.at(0, 0);
  ContactState s;
  s.n = {0, 0, 1};
  s.dn = 2e-6;
  s.r_star = 2.5e-4;
  s.m_star = 6.5e-7;
  s.v_rel = {0.3, 0, 0};
  Vec3 h{1e-5, 0, 0};  // far beyond dt_max = 0.364 * 2e-6
  const ContactForce f = m.force<true, false>(k, s, h, 1e-7);
  const double fcn = 4.0 / 3.0 * k.e_star * std::sqrt(s.r_star * s.dn) * s.dn;
  EXPECT_NEAR(norm(f.ft), 0.3 * fcn, 1e-12 * fcn);
  EXPECT_LT(f.ft.x, 0.0);
  EXPECT_NEAR(norm(h), k.dtmax_factor * s.dn, 1e-18);
  // below the cap the elastic part follows mu F_cn [1 - (1 - xi)^1.5]
  Vec3 h2{0.5 * k.dtmax_factor * s.dn, 0, 0};
  s.v_rel = {};
  const ContactForce f2 = m.force<true, false>(k, s, h2, 1e-7);
  EXPECT_NEAR(-f2.ft.x, 0.3 * fcn * (1 - std::pow(0.5, 1.5)), 1e-12 * fcn);
}

TEST(DemContactLaws, DampingDissipatesAndClampNeverPulls) {
  std::mt19937_64 rng(11);
  for (auto model : {ccdm::ContactModel::hertz_mindlin, ccdm::ContactModel::hertz_restitution,
                     ccdm::ContactModel::linear_spring_dashpot}) {
    for (bool clamp : {false, true}) {
      Case c = make_case({0.001}, 0.3, 0.3);
      c.contact.model = model;
      c.contact.restitution = 0.5;
      c.contact.normal_stiffness = 4000;
      c.contact.tensile_force = clamp ? TensileForce::clamp : TensileForce::allow;
      Case c0 = c;  // no damping
      c0.materials[0].damping = 0;
      c0.contact.restitution = 1.0;
      const dem::ContactModel m = make_contact_model(c), m0 = make_contact_model(c0);
      for (int k = 0; k < 200; ++k) {
        const ContactState s = random_state(rng, 1e-7 + 1e-5 * uniform01(rng()));
        Vec3 h{}, h0{};
        const ContactForce f =
            std::visit([&](const auto& x) { return x.template force<false, false>(x.table.at(0, 0), s, h, 0.0); }, m);
        const ContactForce f0 =
            std::visit([&](const auto& x) { return x.template force<false, false>(x.table.at(0, 0), s, h0, 0.0); }, m0);
        if (clamp) {
          EXPECT_LE(dot(f.fn, s.n), 0.0);  // force on a never points towards b
        } else {
          EXPECT_LE(dot(f.fn - f0.fn, s.v_rel), 1e-18);  // damping power <= 0
        }
      }
    }
  }
}

TEST(DemContactLaws, HistoryProjectionKeepsLength) {
  std::mt19937_64 rng(5);
  for (int k = 0; k < 100; ++k) {
    const ContactState s = random_state(rng, 1e-6);
    Vec3 h{uniform01(rng()) - 0.5, uniform01(rng()) - 0.5, uniform01(rng()) - 0.5};
    const double l = norm(h);
    project_history(h, s.n);
    EXPECT_NEAR(norm(h), l, 1e-14);
    EXPECT_NEAR(dot(h, s.n), 0.0, 1e-14);
  }
  Vec3 z{};
  project_history(z, {0, 0, 1});
  EXPECT_TRUE(z == Vec3{});
}

TEST(DemContactLaws, RollingTorqueOpposesRelativeSpin) {
  const Vec3 w{3, -4, 0};
  const Vec3 m = rolling_torque(1e-5, 2.0, w);
  EXPECT_NEAR(norm(m), 2e-5, 1e-18);
  EXPECT_NEAR(dot(m, w) / (norm(m) * norm(w)), -1.0, 1e-14);
  EXPECT_TRUE(rolling_torque(1e-5, 2.0, {}) == Vec3{});
}

TEST(DemContactLaws, RegistryAndFactory) {
  std::set<std::string_view> names;
  for (const auto& r : contact_model_registry) {
    names.insert(r.name);
    EXPECT_FALSE(r.description.empty());
    EXPECT_FALSE(r.reference.empty());
    EXPECT_EQ(contact_model_info(r.kind).name, r.name);
  }
  EXPECT_EQ(names.size(), 3u);
  Case c = make_case({0.001}, 0.0);
  c.contact.normal_stiffness = 1000;
  c.contact.model = ccdm::ContactModel::hertz_mindlin;
  EXPECT_EQ(make_contact_model(c).index(), 0u);
  c.contact.model = ccdm::ContactModel::hertz_restitution;
  EXPECT_EQ(make_contact_model(c).index(), 1u);
  c.contact.model = ccdm::ContactModel::linear_spring_dashpot;
  const dem::ContactModel lsd = make_contact_model(c);
  ASSERT_EQ(lsd.index(), 2u);
  EXPECT_NEAR(std::get<LinearSpringDashpot>(lsd).k_t, 2.0 / 7.0 * 1000, 1e-12);  // default k_t
  EXPECT_FALSE(has_friction(lsd));  // mu = 0 everywhere: no tangential history
  c.contact.normal_stiffness = 0;
  EXPECT_THROW(make_contact_model(c), InputError);
  // restitution -> beta -> zeta (restitution_targets.json lsd.zeta_of_e)
  const auto lsd_ref = load_reference("restitution_targets.json")["lsd"];
  for (const auto& row : lsd_ref["zeta_of_e"])
    EXPECT_NEAR(-restitution_beta(row["e"]), row["zeta"].get<double>(), 1e-12);
}

TEST(DemContactLaws, TimeScales) {
  const auto ref = load_reference("restitution_targets.json");
  const Case c = make_case({0.001});
  const TimeScales ts = time_scales(c, 1.0);
  EXPECT_NEAR(ts.rayleigh, ref["rayleigh_time_1mm"].get<double>(), 1e-6 * ref["rayleigh_time_1mm"].get<double>());
  // shortest contact at 1 m/s is the 1 mm pair (the wall contact has twice the m* and R*)
  const double tc = ref["hertz_elastic_1mm_pair_v1"]["t_c"];
  EXPECT_NEAR(ts.contact, tc, 1e-6 * tc);
  EXPECT_NEAR(neighbor_skin(make_case({0.002, 0.001})), 0.0002, 1e-15);
}
