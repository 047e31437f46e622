// hertz-restitution: Hertz-Mindlin with restitution-based damping (Tsuji et al. 1992,
// Powder Technol. 71:239; LIGGGHTS `model hertz` + `tangential history`, checked in
// CFDEMproject/LIGGGHTS-PUBLIC src/normal_model_hertz.h; PHYSICS.md 1.5a). Forces on a:
//
//   k_n = (4/3) E* sqrt(R* dn),  S_n = 2 E* sqrt(R* dn),  S_t = k_t = 8 G* sqrt(R* dn)
//   beta = ln e / sqrt(ln^2 e + pi^2)  (< 0),  e = contact.restitution (all pairs)
//   gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*),  gamma_t = -2 sqrt(5/6) beta sqrt(S_t m*)
//   F_n = -(k_n dn + gamma_n v_n) n          (tensile_force: clamp -> scalar clamped >= 0)
//   F_t = -k_t dt - gamma_t v_t,  |F_t| <= mu |F_n| on the TOTAL tangential force: when
//         exceeded, F_t is scaled to mu |F_n| and dt reset to -F_t/k_t (cap_tangential in
//         contact_common.hpp). LIGGGHTS caps only the elastic part k_t |dt| and then drops the
//         damping, which lets |F_t| exceed mu |F_n| at first touch: a documented difference.
//         With tensile_force: clamp the sliding impulse is then exactly mu int F_n dt.
//   rolling: M_r = -mu_r |F_n| w_rel_hat (only when some rolling_friction > 0)
//
// With the normal force allowed to go tensile, the normal restitution equals e exactly
// (PHYSICS.md 1.3). Materials' `damping` is not used. Validity as hertz-mindlin.
#pragma once
#include <cmath>
#include <numbers>

#include "ccdm/dem/contact/contact_common.hpp"

namespace ccdm::dem {

// beta = ln e / sqrt(ln^2 e + pi^2) (e in (0, 1]; e <= 0 gives -1, critical damping).
inline double restitution_beta(double e) {
  if (e <= 0.0) return -1.0;
  const double l = std::log(e);
  return l / std::sqrt(l * l + std::numbers::pi * std::numbers::pi);
}

struct HertzRestitution {
  struct Coeff {
    double e_star = 0;  // Pa
    double g_star = 0;  // Pa
    double mu = 0;
    double mu_r = 0;  // m
  };

  CoeffTable<Coeff> table;
  double restitution = 0.9;
  double gamma_factor = 0;  // -2 sqrt(5/6) beta  (>= 0)
  bool clamp = false;
  bool friction = false;
  bool rolling = false;

  static Coeff make_coeff(const MaterialPair& p) { return {p.e_star, p.g_star, p.mu, p.mu_r}; }

  static HertzRestitution from_case(const Case& c) {
    HertzRestitution m;
    m.table = CoeffTable<Coeff>::build(c, make_coeff);
    m.restitution = c.contact.restitution;
    m.gamma_factor = -2.0 * std::sqrt(5.0 / 6.0) * restitution_beta(c.contact.restitution);
    m.clamp = c.contact.tensile_force == TensileForce::clamp;
    m.friction = case_has_friction(c);
    m.rolling = case_has_rolling(c);
    return m;
  }

  template <bool Friction, bool Rolling>
  inline ContactForce force(const Coeff& c, const ContactState& s, Vec3& h, double dt) const {
    ContactForce out;
    const double sq = std::sqrt(s.r_star * s.dn);
    const double vn = dot(s.v_rel, s.n);
    const double gn = gamma_factor * std::sqrt(2.0 * c.e_star * sq * s.m_star);
    double fn = (4.0 / 3.0) * c.e_star * sq * s.dn + gn * vn;
    if (clamp && fn < 0.0) fn = 0.0;
    out.fn = s.n * (-fn);
    if constexpr (Friction) {
      const Vec3 vt = s.v_rel - vn * s.n;
      project_history(h, s.n);
      h += vt * dt;
      const double kt = 8.0 * c.g_star * sq;
      const double gt = gamma_factor * std::sqrt(kt * s.m_star);
      out.ft = cap_tangential(h, vt, kt, gt, c.mu * std::fabs(fn));
    }
    if constexpr (Rolling) out.mr = rolling_torque(c.mu_r, std::fabs(fn), s.omega_rel);
    return out;
  }
};

}  // namespace ccdm::dem
