// inspect_case: physics sanity checks of a valid case (warnings, never errors).
#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "ccdm/case/load.hpp"
#include "ccdm/case/registry.hpp"

namespace ccdm::input {

double rayleigh_time(double radius, double density, double youngs_modulus, double poisson_ratio) {
  const double shear_modulus = youngs_modulus / (2.0 * (1.0 + poisson_ratio));
  return std::numbers::pi * radius * std::sqrt(density / shear_modulus) / (0.1631 * poisson_ratio + 0.8766);
}

double hertz_collision_time(double m_eff, double r_eff, double e_eff, double v) {
  return 2.868 * std::pow(m_eff * m_eff / (r_eff * e_eff * e_eff * v), 0.2);
}

namespace {

constexpr double kMaxRayleighShare = 0.2;  // DEM step / Rayleigh time (PHYSICS.md 1.4, Lethe ~0.15)
constexpr double kMinStepsPerCollision = 10;
constexpr double kReferenceImpactSpeed = 1.0;  // m/s
constexpr double kMaxGasStep = 1e-3;           // s

double mass(const Species& s, const Material& m) {
  return m.density * std::numbers::pi / 6.0 * s.diameter * s.diameter * s.diameter;
}

}  // namespace

std::vector<std::string> inspect_case(const Case& c) {
  std::vector<std::string> w;

  // Rayleigh time of each species; the smallest decides.
  double tr_min = std::numeric_limits<double>::infinity();
  std::string tr_species;
  for (const auto& s : c.species) {
    const Material& m = c.materials[static_cast<std::size_t>(s.material)];
    const double tr = rayleigh_time(0.5 * s.diameter, m.density, m.youngs_modulus, m.poisson_ratio);
    if (tr < tr_min) {
      tr_min = tr;
      tr_species = s.name;
    }
  }
  if (c.dt > kMaxRayleighShare * tr_min)
    w.push_back(
        fmt::format("time.dt = {:.4g} s is {:.2f} of the Rayleigh time {:.4g} s of species '{}' "
                    "(PHYSICS.md 1.4); keep the share below {} (time.dt <= {:.3g} s)",
                    c.dt, c.dt / tr_min, tr_min, tr_species, kMaxRayleighShare, kMaxRayleighShare * tr_min));

  // Collision time of every pair (and particle-wall) at the reference impact speed.
  double tc_min = std::numeric_limits<double>::infinity();
  std::string tc_pair;
  const Material& wall = c.materials[static_cast<std::size_t>(c.wall_material)];
  auto consider = [&](double m_eff, double r_eff, double e_eff, const std::string& what) {
    double tc = 0;
    if (c.contact.model == ContactModel::linear_spring_dashpot)
      tc = std::numbers::pi * std::sqrt(m_eff / c.contact.normal_stiffness);  // undamped half period
    else
      tc = hertz_collision_time(m_eff, r_eff, e_eff, kReferenceImpactSpeed);
    if (tc < tc_min) {
      tc_min = tc;
      tc_pair = what;
    }
  };
  for (std::size_t i = 0; i < c.species.size(); ++i) {
    const Species& si = c.species[i];
    const Material& mi = c.materials[static_cast<std::size_t>(si.material)];
    const double ri = 0.5 * si.diameter, massi = mass(si, mi);
    const double inv_ei = (1 - mi.poisson_ratio * mi.poisson_ratio) / mi.youngs_modulus;
    for (std::size_t j = i; j < c.species.size(); ++j) {
      const Species& sj = c.species[j];
      const Material& mj = c.materials[static_cast<std::size_t>(sj.material)];
      const double rj = 0.5 * sj.diameter, massj = mass(sj, mj);
      const double inv_ej = (1 - mj.poisson_ratio * mj.poisson_ratio) / mj.youngs_modulus;
      consider(massi * massj / (massi + massj), ri * rj / (ri + rj), 1.0 / (inv_ei + inv_ej), si.name + "-" + sj.name);
    }
    const double inv_ew = (1 - wall.poisson_ratio * wall.poisson_ratio) / wall.youngs_modulus;
    consider(massi, ri, 1.0 / (inv_ei + inv_ew), si.name + "-wall");
  }
  if (c.dt > tc_min / kMinStepsPerCollision)
    w.push_back(
        fmt::format("time.dt = {:.4g} s resolves the {} collision time {:.4g} s of the pair {} at {} m/s "
                    "with only {:.1f} steps; use at least {} (time.dt <= {:.3g} s)",
                    c.dt, name_of(c.contact.model), tc_min, tc_pair, kReferenceImpactSpeed, tc_min / c.dt,
                    kMinStepsPerCollision, tc_min / kMinStepsPerCollision));

  if (c.gas) {
    double d_max = 0;
    std::string d_species;
    for (const auto& s : c.species)
      if (s.diameter > d_max) {
        d_max = s.diameter;
        d_species = s.name;
      }
    const char* axes[3] = {"x", "y", "z"};
    for (int a = 0; a < 3; ++a) {
      const double h = (c.domain.hi[a] - c.domain.lo[a]) / c.gas->cells[static_cast<std::size_t>(a)];
      if (h < d_max)
        w.push_back(
            fmt::format("gas cell size {:.4g} m along {} (gas.cells) is smaller than the largest particle "
                        "diameter {:.4g} m (species '{}'); the locally averaged voidage needs cells at least "
                        "one particle wide",
                        h, axes[a], d_max, d_species));
    }
    const double gas_step = c.dt * c.gas->coupling_interval;
    if (gas_step > kMaxGasStep)
      w.push_back(
          fmt::format("the gas step time.dt x gas.coupling_interval = {:.4g} s is above {} s; reduce "
                      "gas.coupling_interval",
                      gas_step, kMaxGasStep));
  }
  for (const auto& s : c.load_warnings) w.push_back(s);
  return w;
}

}  // namespace ccdm::input
