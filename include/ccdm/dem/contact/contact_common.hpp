// Shared pieces of every contact law: the per-contact kinematic state handed to a pair
// kernel, the force it returns, effective material properties of a material pair, the
// per species-pair / species-wall coefficient table, and two small inline helpers
// (tangential-history projection, rolling resistance).
//
// Conventions (PHYSICS.md 1.1): a pair is always evaluated in canonical orientation,
// a = the particle with the lower global id, b = the other one (or the wall).
//   n      = (x_b - x_a)/|x_b - x_a|                      unit normal from a to b
//   dn     = R_a + R_b - |x_b - x_a| > 0                  overlap
//   v_rel  = v_a - v_b + (R_a w_a + R_b w_b) x n          velocity of a relative to b at the contact
//   1/m* = 1/m_a + 1/m_b,  1/R* = 1/R_a + 1/R_b           (wall: m* = m_a, R* = R_a)
//   1/E* = (1-nu_a^2)/E_a + (1-nu_b^2)/E_b
//   1/G* = 2(2-nu_a)(1+nu_a)/E_a + 2(2-nu_b)(1+nu_b)/E_b
// The kernel returns the force on a; b receives the opposite force. Torques (applied by the
// sweep): T_a = R_a n x F_t + M_r,  T_b = R_b n x F_t - M_r (lever arm = radius, not the
// contact-point distance R - dn/2; PHYSICS.md 1.2 allows both).
//
// Mixed materials: E* and G* combine harmonically (formulas above); sliding friction,
// rolling friction and the dimensionless damping coefficient of a pair are the arithmetic
// MEAN of the two materials' values (a documented ccdm choice; for equal materials it is the
// material value, which is the only case Feng & Yu 2004 uses).
#pragma once
#include <cmath>
#include <cstddef>
#include <vector>

#include "ccdm/case/case.hpp"
#include "ccdm/core/error.hpp"
#include "ccdm/core/vec3.hpp"

namespace ccdm::dem {

// Kinematic state of one contact, as seen from a (canonical orientation).
struct ContactState {
  Vec3 n;             // unit normal from a to b
  double dn = 0;      // overlap, m (> 0)
  double r_star = 0;  // effective radius, m
  double m_star = 0;  // effective mass, kg
  Vec3 v_rel;         // relative velocity of a w.r.t. b at the contact point, m/s
  Vec3 omega_rel;     // w_a - w_b (wall: w_a), rad/s; used only by rolling resistance
};

// What a pair kernel returns: forces on a (b gets the opposite).
struct ContactForce {
  Vec3 fn;  // normal force on a, N
  Vec3 ft;  // tangential force on a, acting at the contact point, N
  Vec3 mr;  // rolling-resistance torque on a, N m (b gets -mr)
};

// Effective properties of a material pair (see the header comment for the mixing rules).
struct MaterialPair {
  double e_star = 0;   // Pa
  double g_star = 0;   // Pa
  double mu = 0;       // sliding friction
  double mu_r = 0;     // rolling friction, m
  double damping = 0;  // hertz-mindlin dimensionless damping c_n = c_t
};

inline MaterialPair combine_materials(const Material& a, const Material& b) {
  MaterialPair p;
  p.e_star = 1.0 / ((1.0 - a.poisson_ratio * a.poisson_ratio) / a.youngs_modulus +
                    (1.0 - b.poisson_ratio * b.poisson_ratio) / b.youngs_modulus);
  p.g_star = 1.0 / (2.0 * (2.0 - a.poisson_ratio) * (1.0 + a.poisson_ratio) / a.youngs_modulus +
                    2.0 * (2.0 - b.poisson_ratio) * (1.0 + b.poisson_ratio) / b.youngs_modulus);
  p.mu = 0.5 * (a.sliding_friction + b.sliding_friction);
  p.mu_r = 0.5 * (a.rolling_friction + b.rolling_friction);
  p.damping = 0.5 * (a.damping + b.damping);
  return p;
}

// Coefficients per species pair (symmetric, ns x ns) and per species-wall contact.
template <class Coeff>
struct CoeffTable {
  int n_species = 0;
  std::vector<Coeff> pair;  // [sa * n_species + sb]
  std::vector<Coeff> wall;  // [s]
  const Coeff& at(int sa, int sb) const { return pair[std::size_t(sa) * std::size_t(n_species) + std::size_t(sb)]; }
  const Coeff& at_wall(int s) const { return wall[std::size_t(s)]; }

  // Fill from a Case with `make(const MaterialPair&) -> Coeff`.
  template <class Make>
  static CoeffTable build(const Case& c, Make&& make) {
    CCDM_CHECK(!c.species.empty(), "contact model: the case has no species");
    CoeffTable t;
    t.n_species = int(c.species.size());
    t.pair.resize(c.species.size() * c.species.size());
    t.wall.resize(c.species.size());
    const Material& wm = c.materials.at(std::size_t(c.wall_material));
    for (int a = 0; a < t.n_species; ++a) {
      const Material& ma = c.materials.at(std::size_t(c.species[std::size_t(a)].material));
      for (int b = 0; b < t.n_species; ++b) {
        const Material& mb = c.materials.at(std::size_t(c.species[std::size_t(b)].material));
        t.pair[std::size_t(a) * c.species.size() + std::size_t(b)] = make(combine_materials(ma, mb));
      }
      t.wall[std::size_t(a)] = make(combine_materials(ma, wm));
    }
    return t;
  }
};

// True when any contact that can occur in the case (species-species, species-wall) has
// sliding (resp. rolling) friction.
inline bool case_has_friction(const Case& c) {
  const auto& w = c.materials.at(std::size_t(c.wall_material));
  if (w.sliding_friction > 0) return true;
  for (const auto& s : c.species)
    if (c.materials.at(std::size_t(s.material)).sliding_friction > 0) return true;
  return false;
}
inline bool case_has_rolling(const Case& c) {
  const auto& w = c.materials.at(std::size_t(c.wall_material));
  if (w.rolling_friction > 0) return true;
  for (const auto& s : c.species)
    if (c.materials.at(std::size_t(s.material)).rolling_friction > 0) return true;
  return false;
}

// Rotate a stored tangential displacement onto the current tangent plane (normal n), keeping
// its length (PHYSICS.md 1.2).
inline void project_history(Vec3& h, const Vec3& n) {
  const double l2 = norm2(h);
  if (l2 == 0.0) return;
  h -= dot(h, n) * n;
  const double p2 = norm2(h);
  h = p2 > 0.0 ? h * std::sqrt(l2 / p2) : Vec3{};
}

// Rolling resistance (Zhu et al. 2007): M_r = -mu_r |F_n| w_rel / |w_rel|, mu_r in metres.
inline Vec3 rolling_torque(double mu_r, double fn_abs, const Vec3& omega_rel) {
  const double w2 = norm2(omega_rel);
  if (w2 == 0.0 || mu_r == 0.0) return {};
  return omega_rel * (-mu_r * fn_abs / std::sqrt(w2));
}

// Tangential spring-dashpot with a Coulomb cap on the TOTAL force: F_t = -k_t h - g_t v_t;
// when |F_t| > f_max (sliding) it is scaled to f_max and the spring carries the whole sliding
// force, h = -F_t/k_t, so the next step starts from the Coulomb limit. (LAMMPS instead resets
// h = -(F_t + g_t v_t)/k_t, which can leave the spring pointing backwards at first touch,
// where damping dominates, and then under-shoots the Coulomb force.)
inline Vec3 cap_tangential(Vec3& h, const Vec3& vt, double kt, double gt, double f_max) {
  Vec3 ft = h * (-kt) - vt * gt;
  const double f2 = norm2(ft);
  if (f2 > f_max * f_max) {
    ft *= f_max / std::sqrt(f2);
    h = kt > 0.0 ? ft * (-1.0 / kt) : Vec3{};
  }
  return ft;
}

}  // namespace ccdm::dem
