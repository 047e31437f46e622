// Tangential contact mechanics with the real kernels: oblique wall impacts, a sphere sliding
// into rolling (PHYSICS.md 5.5, tests/data/reference/targets.json "sliding_sphere", a copy of
// /work/shared/reference/targets.json), rolling down an incline, rolling resistance.
//
// Oblique impact of a sphere (mass m, radius R, I = 2/5 m R^2, no spin) on a wall with normal
// speed v_n and tangential speed v_t. The friction impulse J_t changes
//   v_t by -J_t/m   and   w by R J_t / I = 5 J_t / (2 m R),
// so the slip speed of the contact point u = v_t - R w changes by -(7/2) J_t/m, and in every
// regime  R w_final = (5/2) |dv_t|  (impulse consistency, exact for the lever arm R).
// Gross sliding (the contact slides throughout): J_t = mu int |F_cn| dt. The damping impulse
// int c dn^{1/4} d(dn) vanishes over a contact that starts and ends at dn = 0 (tensile force
// allowed), so int |F_cn| dt = int F_n dt = m (1 + e) v_n and
//   dv_t = -mu (1 + e) v_n,   w = 5 mu (1 + e) v_n / (2 R),
// valid while the slip never stops: v_t > (7/2) mu (1 + e) v_n (impact angle > 58.3 deg from
// the normal for mu = 0.3, e = 0.5449). Below that angle the slip is arrested; the rigid-body
// value dv_t = -(2/7) v_t is then only an estimate (Mindlin compliance lets the slip oscillate),
// so the small-angle test asserts the bounds |dv_t| <= mu (1 + e) v_n and |u_final| < v_t.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "../unit/test_dem_common.hpp"

using namespace ccdm;
using namespace ccdm::dem;
using namespace ccdm::dem::test;

namespace {

constexpr double g0 = 9.81;

Case yu_case(double mu, double damping = 0.2) {
  Case c = make_case({0.001}, mu, damping, 0.5);
  c.contact.model = ccdm::ContactModel::hertz_mindlin;
  c.contact.damping_prefactor = 6;
  return c;
}

struct Oblique {
  double dvt, w, vn_after;
};

Oblique oblique_impact_case(const Case& c, double angle_deg) {
  Sim sim(c, 1e-4);
  sim.dt = 1e-7;
  const double r = 0.0005, a = angle_deg * std::numbers::pi / 180;
  sim.add(0, {0, 0, c.domain.lo.z + r}, {std::sin(a), 0, -std::cos(a)});
  sim.start();
  bool touched = false;
  for (int k = 0; k < 100000; ++k) {
    sim.step();
    const double dn = r - (sim.s.x[0].z - c.domain.lo.z);
    if (dn > 0) touched = true;
    if (touched && dn <= 0) break;
  }
  return {sim.s.v[0].x - std::sin(a), sim.s.omega[0].y, sim.s.v[0].z};
}

Oblique oblique_impact(double angle_deg, double mu) { return oblique_impact_case(yu_case(mu), angle_deg); }

double static_overlap(double mass, double r, double g) {
  const double e_star = 1e8 / (2 * (1 - 0.09));
  return std::pow(mass * g / (4.0 / 3.0 * e_star * std::sqrt(r)), 2.0 / 3.0);
}

// A 1 mm sphere resting on the z- wall (at its static overlap), gravity `g`.
Sim resting_sphere(const Case& c0, Vec3 g, Vec3 v, Vec3 w) {
  Case c = c0;
  c.domain.gravity = g;
  Sim sim(c, 1e-4);
  const double r = 0.0005;
  const double m = 2500 * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  sim.add(0, {0, 0, c.domain.lo.z + r - static_overlap(m, r, -g.z)}, v, w);
  sim.start();
  return sim;
}

}  // namespace

TEST(DemFriction, ObliqueImpactGrossSliding) {
  const double e = load_reference("restitution_targets.json")["yu_cn0.2_1mm_pair_v1"]["YU6"]["e_overlap"];
  const double mu = 0.3, r = 0.0005;
  for (double angle : {65.0, 75.0, 85.0}) {
    SCOPED_TRACE("angle " + std::to_string(angle));
    const double vn = std::cos(angle * std::numbers::pi / 180);
    ASSERT_GT(std::sin(angle * std::numbers::pi / 180), 3.5 * mu * (1 + e) * vn);  // in the sliding regime
    const Oblique o = oblique_impact(angle, mu);
    EXPECT_NEAR(o.vn_after, e * vn, 0.01 * e * vn);
    EXPECT_NEAR(o.dvt, -mu * (1 + e) * vn, 0.01 * mu * (1 + e) * vn);
    EXPECT_NEAR(o.w, 5 * mu * (1 + e) * vn / (2 * r), 0.01 * 5 * mu * (1 + e) * vn / (2 * r));
    EXPECT_NEAR(r * o.w, 2.5 * std::fabs(o.dvt), 1e-9 * r * o.w);
  }
}

// hertz-restitution and linear-spring-dashpot cap |F_t| by mu |F_n| with the total normal force;
// with tensile_force: clamp (F_n >= 0) the sliding impulse is mu int F_n dt = mu m (1 + e) v_n
// exactly, e being the measured normal restitution.
TEST(DemFriction, ObliqueImpactGrossSlidingOtherLaws) {
  const double mu = 0.3, r = 0.0005, angle = 75.0;
  const double vn = std::cos(angle * std::numbers::pi / 180);
  for (auto law : {ccdm::ContactModel::hertz_restitution, ccdm::ContactModel::linear_spring_dashpot}) {
    Case c = yu_case(mu);
    c.contact.model = law;
    c.contact.restitution = 0.7;
    c.contact.normal_stiffness = 3920.68;
    c.contact.tensile_force = TensileForce::clamp;
    SCOPED_TRACE(std::string(contact_model_info(law).name));
    const Oblique o = oblique_impact_case(c, angle);
    const double e = o.vn_after / vn;
    EXPECT_GT(e, 0.69);
    EXPECT_NEAR(o.dvt, -mu * (1 + e) * vn, 0.01 * mu * (1 + e) * vn);
    EXPECT_NEAR(r * o.w, 2.5 * std::fabs(o.dvt), 1e-9 * r * o.w);
  }
}

TEST(DemFriction, ObliqueImpactSticking) {
  const double e = load_reference("restitution_targets.json")["yu_cn0.2_1mm_pair_v1"]["YU6"]["e_overlap"];
  const double mu = 0.3, r = 0.0005;
  for (double angle : {10.0, 20.0, 30.0}) {
    SCOPED_TRACE("angle " + std::to_string(angle));
    const double vn = std::cos(angle * std::numbers::pi / 180), vt = std::sin(angle * std::numbers::pi / 180);
    const Oblique o = oblique_impact(angle, mu);
    EXPECT_LT(o.dvt, 0.0);
    EXPECT_LE(std::fabs(o.dvt), mu * (1 + e) * vn);
    const double u_final = vt + o.dvt - r * o.w;
    EXPECT_LT(std::fabs(u_final), vt);
    EXPECT_NEAR(r * o.w, 2.5 * std::fabs(o.dvt), 1e-9 * r * o.w);
  }
}

TEST(DemFriction, SlidingSphereStartsRolling) {
  const auto ref = load_reference("targets.json")["sliding_sphere"];
  const double t_roll = ref["t_roll"], x_slide = ref["x_slide"], v_final = ref["v_final"];
  Sim sim = resting_sphere(yu_case(0.3), {0, 0, -g0}, {1, 0, 0}, {});
  const double r = 0.0005, x0 = sim.s.x[0].x;
  double t_found = -1, x_found = 0;
  while (sim.t < 0.15) {
    sim.step();
    const double slip = sim.s.v[0].x - r * sim.s.omega[0].y;
    if (t_found < 0 && slip < 1e-3) {
      t_found = sim.t;
      x_found = sim.s.x[0].x - x0;
    }
  }
  EXPECT_NEAR(t_found, t_roll, 0.01 * t_roll);
  EXPECT_NEAR(x_found, x_slide, 0.01 * x_slide);
  EXPECT_NEAR(sim.s.v[0].x, v_final, 0.01 * v_final);
  EXPECT_NEAR(r * sim.s.omega[0].y, v_final, 0.01 * v_final);
}

TEST(DemFriction, InclineRollingAndSliding) {
  const double th = 20 * std::numbers::pi / 180;
  const Vec3 g{g0 * std::sin(th), 0, -g0 * std::cos(th)};
  // rolling without slip needs mu >= (2/7) tan(theta) = 0.104
  for (double mu : {0.5, 0.05}) {
    SCOPED_TRACE("mu " + std::to_string(mu));
    Sim sim = resting_sphere(yu_case(mu), g, {}, {});
    double v1 = 0, t1 = 0.01, t2 = 0.05;
    while (sim.t < t2 - 0.5 * sim.dt) {
      sim.step();
      if (std::fabs(sim.t - t1) < 0.5 * sim.dt) v1 = sim.s.v[0].x;
    }
    const double a = (sim.s.v[0].x - v1) / (t2 - t1);
    const double a_ref = mu > 0.2 ? 5.0 / 7.0 * g0 * std::sin(th) : g0 * (std::sin(th) - mu * std::cos(th));
    EXPECT_NEAR(a, a_ref, 0.01 * a_ref);
  }
}

TEST(DemFriction, RollingResistanceDeceleratesRollingSphere) {
  Case c = yu_case(0.5);
  const double mu_r = 1e-5, r = 0.0005, v0 = 0.5;
  c.materials[0].rolling_friction = mu_r;
  Sim sim = resting_sphere(c, {0, 0, -g0}, {v0, 0, 0}, {0, v0 / r, 0});
  ASSERT_TRUE(has_rolling(sim.model));
  double v1 = 0;
  const double t1 = 0.005, t2 = 0.025;
  while (sim.t < t2 - 0.5 * sim.dt) {
    sim.step();
    if (std::fabs(sim.t - t1) < 0.5 * sim.dt) v1 = sim.s.v[0].x;
  }
  const double a = (sim.s.v[0].x - v1) / (t2 - t1);
  const double a_ref = -5.0 * mu_r * g0 / (7.0 * r);  // torque balance about the contact point
  EXPECT_NEAR(a, a_ref, 0.01 * std::fabs(a_ref));
}
