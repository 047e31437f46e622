// linear-spring-dashpot: Cundall & Strack (1979), Geotechnique 29:47; PHYSICS.md 1.5b.
// Forces on a:
//
//   F_n = -(k_n dn + eta_n v_n) n,   eta_n = 2 zeta sqrt(m* k_n)
//   F_t = -k_t dt - eta_t v_t,       eta_t = 2 zeta sqrt(m* k_t),  |F_t| <= mu |F_n|
//         (cap on the total force: F_t scaled to mu |F_n| and dt reset to -F_t/k_t;
//         cap_tangential in contact_common.hpp)
//   zeta = -ln e / sqrt(pi^2 + ln^2 e),  e = contact.restitution
//   k_n = contact.normal_stiffness, k_t = contact.tangential_stiffness (0 -> 2/7 k_n, which
//         matches the normal and tangential periods of solid spheres)
//   rolling: M_r = -mu_r |F_n| w_rel_hat (only when some rolling_friction > 0)
//
// Analytic (force allowed to go tensile): e = exp(-pi zeta / sqrt(1 - zeta^2)),
// t_c = pi / (w0 sqrt(1 - zeta^2)), w0 = sqrt(k_n / m*). The stiffness is the same for all
// pairs and walls (materials only supply friction); validity: dn << R, which the user ensures
// with a large enough k_n (k_n = 3.92e3 N/m gives the elastic Hertz t_c of two 1 mm glass
// spheres at 1 m/s).
#pragma once
#include <cmath>

#include "ccdm/dem/contact/contact_common.hpp"
#include "ccdm/dem/contact/hertz_restitution.hpp"

namespace ccdm::dem {

struct LinearSpringDashpot {
  struct Coeff {
    double mu = 0;
    double mu_r = 0;  // m
  };

  CoeffTable<Coeff> table;
  double k_n = 0;   // N/m
  double k_t = 0;   // N/m
  double zeta = 0;  // damping ratio from e
  bool clamp = false;
  bool friction = false;
  bool rolling = false;

  static Coeff make_coeff(const MaterialPair& p) { return {p.mu, p.mu_r}; }

  static LinearSpringDashpot from_case(const Case& c) {
    LinearSpringDashpot m;
    m.table = CoeffTable<Coeff>::build(c, make_coeff);
    m.k_n = c.contact.normal_stiffness;
    if (!(m.k_n > 0.0))
      throw InputError("contact.normal_stiffness must be > 0 for linear-spring-dashpot (found " +
                       std::to_string(m.k_n) + ")");
    m.k_t = c.contact.tangential_stiffness > 0.0 ? c.contact.tangential_stiffness : (2.0 / 7.0) * m.k_n;
    m.zeta = -restitution_beta(c.contact.restitution);
    m.clamp = c.contact.tensile_force == TensileForce::clamp;
    m.friction = case_has_friction(c);
    m.rolling = case_has_rolling(c);
    return m;
  }

  template <bool Friction, bool Rolling>
  inline ContactForce force(const Coeff& c, const ContactState& s, Vec3& h, double dt) const {
    ContactForce out;
    const double vn = dot(s.v_rel, s.n);
    double fn = k_n * s.dn + 2.0 * zeta * std::sqrt(s.m_star * k_n) * vn;
    if (clamp && fn < 0.0) fn = 0.0;
    out.fn = s.n * (-fn);
    if constexpr (Friction) {
      const Vec3 vt = s.v_rel - vn * s.n;
      project_history(h, s.n);
      h += vt * dt;
      const double gt = 2.0 * zeta * std::sqrt(s.m_star * k_t);
      out.ft = cap_tangential(h, vt, k_t, gt, c.mu * std::fabs(fn));
    }
    if constexpr (Rolling) out.mr = rolling_torque(c.mu_r, std::fabs(fn), s.omega_rel);
    return out;
  }
};

}  // namespace ccdm::dem
