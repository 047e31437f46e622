// DEM time scales of a case, for the set-up check of time.dt (DESIGN.md "Numerics"; PHYSICS.md
// 1.4) and the default neighbour skin.
//   Rayleigh time   t_R = pi R sqrt(rho/G) / (0.1631 nu + 0.8766),  G = E / (2 (1 + nu))
//                   (smallest over species; Li et al. 2005 form used by EDEM/Lethe)
//   Hertz contact   t_c = 2.943275 dn_max / v,  dn_max = (5 m* v^2 / (4 K))^{2/5},
//   duration        K = (4/3) E* sqrt(R*), elastic, relative normal speed v (PHYSICS.md 1.4);
//                   linear-spring-dashpot: t_c = pi sqrt(m*/k_n) (elastic)
//                   (smallest over species pairs and species-wall contacts)
// Rule of thumb (PHYSICS.md 1.4, Lethe): dt <= 0.15-0.2 t_R and >= ~16 steps per contact.
#pragma once
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "ccdm/case/case.hpp"
#include "ccdm/dem/contact/contact_common.hpp"

namespace ccdm::dem {

struct TimeScales {
  double rayleigh = 0;         // s, smallest species
  double contact = 0;          // s, shortest elastic contact at the reference speed
  double reference_speed = 0;  // m/s
};

inline double rayleigh_time(const Material& m, double radius) {
  const double g = m.youngs_modulus / (2.0 * (1.0 + m.poisson_ratio));
  return std::numbers::pi * radius * std::sqrt(m.density / g) / (0.1631 * m.poisson_ratio + 0.8766);
}

// Elastic Hertz contact duration for effective mass, radius and modulus at relative speed v.
inline double hertz_contact_time(double m_star, double r_star, double e_star, double v) {
  const double k = 4.0 / 3.0 * e_star * std::sqrt(r_star);
  const double dn_max = std::pow(5.0 * m_star * v * v / (4.0 * k), 0.4);
  return 2.943275 * dn_max / v;
}

inline TimeScales time_scales(const Case& c, double v_ref = 1.0) {
  TimeScales ts;
  ts.reference_speed = v_ref;
  ts.rayleigh = ts.contact = std::numeric_limits<double>::infinity();
  const auto mass = [&](const Species& s) {
    const double r = 0.5 * s.diameter;
    return c.materials.at(std::size_t(s.material)).density * 4.0 / 3.0 * std::numbers::pi * r * r * r;
  };
  const Material& wm = c.materials.at(std::size_t(c.wall_material));
  for (const auto& a : c.species) {
    const Material& ma = c.materials.at(std::size_t(a.material));
    ts.rayleigh = std::min(ts.rayleigh, rayleigh_time(ma, 0.5 * a.diameter));
    const auto pair_time = [&](double m_star, double r_star, const Material& mb) {
      if (c.contact.model == ::ccdm::ContactModel::linear_spring_dashpot)
        return std::numbers::pi * std::sqrt(m_star / c.contact.normal_stiffness);
      return hertz_contact_time(m_star, r_star, combine_materials(ma, mb).e_star, v_ref);
    };
    for (const auto& b : c.species) {
      const double ra = 0.5 * a.diameter, rb = 0.5 * b.diameter;
      const double ms = 1.0 / (1.0 / mass(a) + 1.0 / mass(b));
      ts.contact = std::min(ts.contact, pair_time(ms, ra * rb / (ra + rb), c.materials.at(std::size_t(b.material))));
    }
    ts.contact = std::min(ts.contact, pair_time(mass(a), 0.5 * a.diameter, wm));
  }
  return ts;
}

// The case's Verlet skin (contact.neighbor_skin), else the default: default_skin_fraction x the
// smallest diameter (what the loader resolves and the driver uses).
inline double neighbor_skin(const Case& c) {
  if (c.contact.neighbor_skin > 0) return c.contact.neighbor_skin;
  double d = std::numeric_limits<double>::infinity();
  for (const auto& s : c.species) d = std::min(d, s.diameter);
  return default_skin_fraction * d;
}

}  // namespace ccdm::dem
