// hertz-mindlin: the Yu-group contact law (Xu & Yu 1997; Feng et al. 2004; Zhu et al. 2007,
// CES 62:3378, Table 1), as written in PHYSICS.md 1.2 and selected by `contact.model:
// hertz-mindlin`.  Forces on a (conventions in contact_common.hpp, v_n = v_rel.n):
//
//   normal elastic   F_cn = -(4/3) E* sqrt(R*) dn^{3/2} n
//   normal damping   F_dn = -c_n sqrt(P m* E* sqrt(R* dn)) v_n n,  P = contact.damping_prefactor
//                    (6: "YU6", Zhu 2007 as recalled; 8: "YU8", c_n = fraction of critical
//                    damping of the tangent stiffness)
//   tensile_force    allow: F_n as above (may pull near the end of a contact);
//                    clamp: the scalar normal force is clamped at >= 0
//   tangential       F_ct = -mu |F_cn| [1 - (1 - xi)^{3/2}] dt_hat, xi = |dt|/dt_max,
//   (Mindlin-        dt_max = mu E*/(4 G*) dn  (= mu (2-nu)/(2(1-nu)) dn for equal materials,
//    Deresiewicz)    the value for which the initial slope equals 8 G* sqrt(R* dn))
//                    F_dt = -c_t sqrt(6 mu m* |F_cn| sqrt(1 - xi) / dt_max) v_t
//   sliding cap      |dt| >= dt_max: F_t = -mu |F_cn| dt_hat (Coulomb, no damping), and the
//                    stored |dt| is set to dt_max
//   rolling          M_r = -mu_r |F_n| w_rel_hat (only when some rolling_friction > 0)
//
// dt (the tangential displacement, history) is rotated onto the current tangent plane and
// then incremented by v_t * step each step. c_t = c_n = the material damping (pair mean).
// Coulomb uses the elastic |F_cn| (Zhu 2007). With tensile_force: allow, the restitution
// coefficient depends only on Gamma = c_n sqrt(P/(4/3)) (PHYSICS.md 1.3): YU6, c_n = 0.2 ->
// e = 0.5449; YU8 -> 0.4939. Valid for small overlaps (dn << R) of elastic spheres, impact
// speeds well below the plastic-yield speed; the time step must resolve the contact
// (~16+ steps per collision; PHYSICS.md 1.4).
#pragma once
#include <cmath>

#include "ccdm/dem/contact/contact_common.hpp"

namespace ccdm::dem {

struct HertzMindlin {
  struct Coeff {
    double e_star = 0;        // Pa
    double mu = 0;            // sliding friction
    double mu_r = 0;          // rolling friction, m
    double c_n = 0;           // normal damping coefficient
    double c_t = 0;           // tangential damping coefficient
    double dtmax_factor = 0;  // dt_max / dn = mu E*/(4 G*)
  };

  CoeffTable<Coeff> table;
  double damping_prefactor = 6;  // P
  bool clamp = false;            // tensile_force: clamp
  bool friction = false;         // some pair has mu > 0: keep tangential history
  bool rolling = false;          // some pair has mu_r > 0

  static Coeff make_coeff(const MaterialPair& p) {
    Coeff c;
    c.e_star = p.e_star;
    c.mu = p.mu;
    c.mu_r = p.mu_r;
    c.c_n = p.damping;
    c.c_t = p.damping;
    c.dtmax_factor = p.mu * p.e_star / (4.0 * p.g_star);
    return c;
  }

  static HertzMindlin from_case(const Case& c) {
    HertzMindlin m;
    m.table = CoeffTable<Coeff>::build(c, make_coeff);
    m.damping_prefactor = c.contact.damping_prefactor;
    m.clamp = c.contact.tensile_force == TensileForce::clamp;
    m.friction = case_has_friction(c);
    m.rolling = case_has_rolling(c);
    return m;
  }

  // The pair kernel. `h` is the pair's tangential history (unused when !Friction); `dt` the
  // time step.
  template <bool Friction, bool Rolling>
  inline ContactForce force(const Coeff& c, const ContactState& s, Vec3& h, double dt) const {
    ContactForce out;
    const double sq = std::sqrt(s.r_star * s.dn);           // sqrt(R* dn)
    const double fcn = (4.0 / 3.0) * c.e_star * sq * s.dn;  // |F_cn|
    const double vn = dot(s.v_rel, s.n);
    const double cdn = c.c_n * std::sqrt(damping_prefactor * s.m_star * c.e_star * sq);
    double fn = fcn + cdn * vn;  // scalar normal force, repulsive > 0
    if (clamp && fn < 0.0) fn = 0.0;
    out.fn = s.n * (-fn);
    if constexpr (Friction) {
      const Vec3 vt = s.v_rel - vn * s.n;
      project_history(h, s.n);
      h += vt * dt;
      const double dtmax = c.dtmax_factor * s.dn;
      if (dtmax > 0.0) {
        const double hl2 = norm2(h);
        const double mu_fcn = c.mu * fcn;
        const double hl = std::sqrt(hl2);
        const double inv_hl = hl > 0.0 ? 1.0 / hl : 0.0;
        if (hl >= dtmax) {  // gross sliding: Coulomb, |dt| := dt_max
          out.ft = h * (-mu_fcn * inv_hl);
          h *= dtmax * inv_hl;
        } else {
          const double inv_dtmax = 1.0 / dtmax;
          const double one_m_xi = 1.0 - hl * inv_dtmax;
          const double sq1 = std::sqrt(one_m_xi);
          const double fel_over_hl = mu_fcn * (1.0 - one_m_xi * sq1) * inv_hl;
          const double ct = c.c_t * std::sqrt(6.0 * c.mu * s.m_star * fcn * sq1 * inv_dtmax);
          out.ft = h * (-fel_over_hl) - vt * ct;
        }
      } else {
        h = Vec3{};
      }
    }
    if constexpr (Rolling) out.mr = rolling_torque(c.mu_r, std::fabs(fn), s.omega_rel);
    return out;
  }

  // Initial tangential stiffness 1.5 mu |F_cn| / dt_max (for tests: equals 8 G* sqrt(R* dn)).
  static double initial_tangential_stiffness(const Coeff& c, double r_star, double dn) {
    const double fcn = (4.0 / 3.0) * c.e_star * std::sqrt(r_star * dn) * dn;
    return 1.5 * c.mu * fcn / (c.dtmax_factor * dn);
  }
};

}  // namespace ccdm::dem
