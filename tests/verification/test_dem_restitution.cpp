// Normal impacts with the real kernels (neighbour list + sweep + velocity Verlet), against
// PHYSICS.md 1.3-1.5 and tests/data/reference/restitution_targets.json (a copy of
// /work/shared/reference/restitution_targets.json, from reference/restitution.py: RK4 solution
// of the same normal-impact ODE). Tolerance 1 % (PHYSICS.md 1.3: at the paper's dt velocity
// Verlet is 0.35 % off; at dt = t_c/400 the discretization error is far below 1 %).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "../unit/test_dem_common.hpp"

using namespace ccdm;
using namespace ccdm::dem;
using namespace ccdm::dem::test;

namespace {

struct Impact {
  double e = 0;             // normal restitution
  double t_c = 0;           // duration of overlap (interpolated to the zero crossing)
  double t_force_zero = 0;  // first time the (clamped) normal force is zero while overlapping
  double delta_max = 0;
  double ke_ratio = 0;  // kinetic energy after / before
};

// d2 = 0: impact of particle 1 on the z- wall. Otherwise particle 1 (d1) at speed v hits
// particle 2 (d2) at rest along x; the spheres touch at t = 0.
Impact run_impact(const Case& base, double d1, double d2, double v, double dt) {
  Case c = base;
  const bool wall = d2 == 0.0;
  c.species.clear();
  for (double d : wall ? std::vector<double>{d1} : std::vector<double>{d1, d2}) {
    Species sp;
    sp.name = "s";
    sp.name += std::to_string(c.species.size());
    sp.diameter = d;
    c.species.push_back(sp);
  }
  Sim sim(c, 0.2 * d1);
  sim.dt = dt;
  const double r1 = 0.5 * d1, r2 = 0.5 * d2;
  Vec3 n;  // from particle 1 towards its partner
  if (wall) {
    sim.add(0, {0, 0, c.domain.lo.z + r1}, {0, 0, -v});
    n = {0, 0, -1};
  } else {
    sim.add(0, {-r1, 0, 0}, {v, 0, 0});
    sim.add(1, {r2, 0, 0}, {0, 0, 0});
    n = {1, 0, 0};
  }
  sim.start();
  const auto overlap = [&] {
    if (wall) return r1 - (sim.s.x[0].z - c.domain.lo.z);
    return r1 + r2 - norm(sim.s.x[1] - sim.s.x[0]);
  };
  const auto vrel = [&] { return dot(wall ? sim.s.v[0] : sim.s.v[0] - sim.s.v[1], n); };
  const double ke0 = kinetic_energy(sim.s);
  const double vn0 = vrel();
  Impact out;
  double dn_prev = 0;
  bool in_contact = false;
  for (int k = 0; k < 1000000; ++k) {
    sim.step();
    const double dn = overlap();
    out.delta_max = std::max(out.delta_max, dn);
    if (dn > 0) in_contact = true;
    if (in_contact && dn > 0 && out.t_force_zero == 0 && -dot(sim.s.f[0], n) == 0.0) out.t_force_zero = sim.t;
    if (in_contact && dn <= 0) {
      out.t_c = sim.t - sim.dt + sim.dt * dn_prev / (dn_prev - dn);
      break;
    }
    dn_prev = dn;
  }
  out.e = -vrel() / vn0;
  out.ke_ratio = kinetic_energy(sim.s) / ke0;
  return out;
}

Case yu_case(double prefactor, double c_n, bool clamp = false) {
  Case c = make_case({0.001}, 0.0, c_n, 0.05);
  c.contact.model = ccdm::ContactModel::hertz_mindlin;
  c.contact.damping_prefactor = prefactor;
  c.contact.tensile_force = clamp ? TensileForce::clamp : TensileForce::allow;
  return c;
}

// dt resolving a contact of duration tc with 400 steps
double fine_dt(double tc) { return tc / 400.0; }

}  // namespace

TEST(DemRestitution, Yu6PairsAndWallAllSpeeds) {
  const auto ref = load_reference("restitution_targets.json");
  const Case c = yu_case(6, 0.2);
  for (const auto& row : ref["yu6_contact_times"]) {
    const double d1 = row["d_i"], d2 = row["wall"].get<bool>() ? 0.0 : row["d_j"].get<double>();
    const double v = row["v"], e_ref = row["e"], tc_ref = row["t_c"];
    const Impact im = run_impact(c, d1, d2, v, fine_dt(tc_ref));
    SCOPED_TRACE("d1=" + std::to_string(d1) + " d2=" + std::to_string(d2) + " v=" + std::to_string(v));
    EXPECT_NEAR(im.e, e_ref, 0.01 * e_ref);
    EXPECT_NEAR(im.t_c, tc_ref, 0.01 * tc_ref);
  }
}

TEST(DemRestitution, Yu8SameForAllPairsAndSpeeds) {
  // e depends on Gamma only (PHYSICS.md 1.3): the YU8 value holds for every pair and speed
  const auto ref = load_reference("restitution_targets.json");
  const double e_ref = ref["yu_cn0.2_1mm_pair_v1"]["YU8"]["e_overlap"];
  const Case c = yu_case(8, 0.2);
  for (const auto& row : ref["yu6_contact_times"]) {
    const double d1 = row["d_i"], d2 = row["wall"].get<bool>() ? 0.0 : row["d_j"].get<double>();
    const double v = row["v"], tc_yu6 = row["t_c"];
    SCOPED_TRACE("d1=" + std::to_string(d1) + " d2=" + std::to_string(d2) + " v=" + std::to_string(v));
    EXPECT_NEAR(run_impact(c, d1, d2, v, fine_dt(tc_yu6)).e, e_ref, 0.01 * e_ref);
  }
}

TEST(DemRestitution, Yu6AndYu8AtPaperTimeStep) {
  const auto ref = load_reference("restitution_targets.json")["yu_cn0.2_1mm_pair_v1"];
  for (const char* variant : {"YU6", "YU8"}) {
    const double p = std::string(variant) == "YU6" ? 6 : 8;
    const auto& r = ref[variant];
    const Impact im = run_impact(yu_case(p, 0.2), 0.001, 0.001, 1.0, 2.5e-6);
    SCOPED_TRACE(variant);
    EXPECT_NEAR(im.e, r["e_overlap"].get<double>(), 0.01 * r["e_overlap"].get<double>());
    // fine step: duration and maximum overlap
    const Impact fine = run_impact(yu_case(p, 0.2), 0.001, 0.001, 1.0, fine_dt(r["t_c"]));
    EXPECT_NEAR(fine.t_c, r["t_c"].get<double>(), 0.01 * r["t_c"].get<double>());
    EXPECT_NEAR(fine.delta_max, r["delta_max"].get<double>(), 0.01 * r["delta_max"].get<double>());
  }
}

TEST(DemRestitution, ClampedVariant) {
  const auto ref = load_reference("restitution_targets.json")["yu_cn0.2_1mm_pair_v1"];
  for (const char* variant : {"YU6", "YU8"}) {
    const double p = std::string(variant) == "YU6" ? 6 : 8;
    const auto& r = ref[variant];
    const Impact im = run_impact(yu_case(p, 0.2, true), 0.001, 0.001, 1.0, r["t_c"].get<double>() / 2000);
    SCOPED_TRACE(variant);
    EXPECT_NEAR(im.e, r["e_clamped"].get<double>(), 0.01 * r["e_clamped"].get<double>());
    EXPECT_NEAR(im.t_force_zero, r["t_c_clamped_forcezero"].get<double>(),
                0.01 * r["t_c_clamped_forcezero"].get<double>());
  }
}

TEST(DemRestitution, RestitutionVersusDampingCoefficient) {
  const auto ref = load_reference("restitution_targets.json");
  const double tc = ref["yu_cn0.2_1mm_pair_v1"]["YU6"]["t_c"];
  int checked = 0;
  for (const auto& row : ref["e_vs_cn"]) {
    const double cn = row["c_n"];
    if (cn < 0.04 || cn > 0.61) continue;  // e ~ 1e-4 at c_n = 1: a 1 % check is meaningless there
    for (int p : {6, 8}) {
      const std::string key = "e_YU" + std::to_string(p);
      SCOPED_TRACE(key + " c_n=" + std::to_string(cn));
      const Impact a = run_impact(yu_case(p, cn), 0.001, 0.001, 1.0, fine_dt(tc));
      EXPECT_NEAR(a.e, row[key].get<double>(), 0.01 * row[key].get<double>());
      const Impact b = run_impact(yu_case(p, cn, true), 0.001, 0.001, 1.0, fine_dt(tc));
      EXPECT_NEAR(b.e, row[key + "_clamped"].get<double>(), 0.01 * row[key + "_clamped"].get<double>());
      ++checked;
    }
  }
  EXPECT_GE(checked, 14);
}

TEST(DemRestitution, ElasticHertzDurationAndEnergy) {
  const auto ref = load_reference("restitution_targets.json")["hertz_elastic_1mm_pair_v1"];
  const double tc = ref["t_c"];
  // fine step: energy of a zero-damping contact is conserved (velocity Verlet, symplectic)
  const Impact im = run_impact(yu_case(6, 0.0), 0.001, 0.001, 1.0, tc / 4000);
  EXPECT_NEAR(im.t_c, tc, 0.01 * tc);
  EXPECT_NEAR(im.delta_max, ref["delta_max"].get<double>(), 0.01 * ref["delta_max"].get<double>());
  EXPECT_NEAR(im.ke_ratio, 1.0, 1e-6);
  EXPECT_NEAR(im.e, 1.0, 1e-6);
  // the same on a wall and for unequal spheres
  EXPECT_NEAR(run_impact(yu_case(6, 0.0), 0.001, 0.0, 1.0, tc / 4000).ke_ratio, 1.0, 1e-6);
  EXPECT_NEAR(run_impact(yu_case(6, 0.0), 0.001, 0.002, 1.0, tc / 4000).ke_ratio, 1.0, 1e-6);
}

TEST(DemRestitution, HertzRestitutionReproducesInputE) {
  const auto ref = load_reference("restitution_targets.json");
  const double tc = ref["yu_cn0.2_1mm_pair_v1"]["YU6"]["t_c"];
  for (const auto& row : ref["tsuji_liggghts"]) {
    const double e = row["e_target"];
    Case c = make_case({0.001}, 0.0, 0.2);
    c.contact.model = ccdm::ContactModel::hertz_restitution;
    c.contact.restitution = e;
    SCOPED_TRACE("e=" + std::to_string(e));
    for (double d2 : {0.001, 0.002, 0.0})
      for (double v : {0.1, 3.0}) {
        const Impact im = run_impact(c, 0.001, d2, v, fine_dt(tc) * std::pow(v, -0.2));
        EXPECT_NEAR(im.e, e, 0.01 * e);
      }
  }
}

TEST(DemRestitution, LinearSpringDashpotReproducesInputEAndDuration) {
  const auto ref = load_reference("restitution_targets.json");
  const double kn = ref["lsd"]["kn_matching_hertz_tc_1mm_v1"];
  const double tc_hertz = ref["hertz_elastic_1mm_pair_v1"]["t_c"];
  const double m_star = ref["hertz_elastic_1mm_pair_v1"]["m_star"];
  // elastic: t_c = pi sqrt(m*/k_n) equals the Hertz t_c at 1 m/s by construction of k_n
  {
    Case c = make_case({0.001}, 0.0, 0.0);
    c.contact.model = ccdm::ContactModel::linear_spring_dashpot;
    c.contact.restitution = 1.0;
    c.contact.normal_stiffness = kn;
    const Impact im = run_impact(c, 0.001, 0.001, 1.0, tc_hertz / 400);
    EXPECT_NEAR(im.t_c, tc_hertz, 0.01 * tc_hertz);
    EXPECT_NEAR(im.e, 1.0, 1e-4);
  }
  for (const auto& row : ref["lsd"]["zeta_of_e"]) {
    const double e = row["e"], zeta = row["zeta"];
    Case c = make_case({0.001}, 0.0, 0.0);
    c.contact.model = ccdm::ContactModel::linear_spring_dashpot;
    c.contact.restitution = e;
    c.contact.normal_stiffness = kn;
    const double tc = std::numbers::pi / (std::sqrt(kn / m_star) * std::sqrt(1 - zeta * zeta));
    SCOPED_TRACE("e=" + std::to_string(e));
    const Impact im = run_impact(c, 0.001, 0.001, 1.0, tc / 400);
    EXPECT_NEAR(im.e, e, 0.01 * e);
    EXPECT_NEAR(im.t_c, tc, 0.01 * tc);
    EXPECT_NEAR(run_impact(c, 0.001, 0.0, 0.3, tc / 400).e, e, 0.01 * e);  // wall: speed-independent too
  }
}

TEST(DemRestitution, StaticOverlapOnWall) {
  const auto ref = load_reference("restitution_targets.json");
  Case c = yu_case(6, 0.2);
  c.materials[0].sliding_friction = 0.3;
  c.domain.gravity = {0, 0, -9.81};
  Sim sim(c, 1e-4);
  const double r = 0.0005;
  sim.add(0, {0, 0, c.domain.lo.z + r});
  sim.start();
  for (int k = 0; k < 8000; ++k) sim.step();  // 0.02 s: ~60 periods of the bounce, damped
  const double dn = r - (sim.s.x[0].z - c.domain.lo.z);
  const double dn_ref = ref["static_overlap_1mm_wall"];
  EXPECT_NEAR(dn, dn_ref, 0.01 * dn_ref);
  // and the Hertz value from its formula: (m g / K)^(2/3), K = (4/3) E* sqrt(R)
  const double e_star = 1e8 / (2 * (1 - 0.09));
  const double K = 4.0 / 3.0 * e_star * std::sqrt(r);
  EXPECT_NEAR(dn, std::pow(sim.mass(0) * 9.81 / K, 2.0 / 3.0), 0.01 * dn_ref);
  EXPECT_LT(std::fabs(sim.s.v[0].z), 1e-5);
}
