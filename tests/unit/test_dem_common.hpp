// Shared helpers of the DEM tests: a glass case (Feng & Yu 2004 Table 2 properties), a small
// simulation loop over the real kernels (list, sweep, Verlet), and the reference JSON.
//
// Reference data: tests/data/reference/restitution_targets.json and targets.json are
// verbatim copies of /work/shared/reference/ (produced by reference/restitution.py and
// reference/targets.py, PHYSICS.md sections 1 and 5).
#pragma once
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "ccdm/case/case.hpp"
#include "ccdm/dem/contact_forces.hpp"
#include "ccdm/dem/insertion.hpp"
#include "ccdm/dem/integrator.hpp"
#include "ccdm/dem/neighbor_list.hpp"
#include "ccdm/dem/walls.hpp"

namespace ccdm::dem::test {

inline nlohmann::json load_reference(const std::string& file) {
  std::ifstream in(std::string(CCDM_DEM_TEST_DATA) + "/reference/" + file);
  if (!in) throw std::runtime_error("cannot open reference file " + file);
  return nlohmann::json::parse(in);
}

inline Material glass(double mu = 0.3, double damping = 0.2) {
  Material m;
  m.name = "glass";
  m.density = 2500;
  m.youngs_modulus = 1.0e8;
  m.poisson_ratio = 0.3;
  m.sliding_friction = mu;
  m.rolling_friction = 0.0;
  m.damping = damping;
  return m;
}

// Case with one glass material and the given species diameters (count 0), walls on every face
// of the box [-L, L]^3, no gravity.
inline Case make_case(std::vector<double> diameters, double mu = 0.3, double damping = 0.2, double L = 0.05) {
  Case c;
  c.name = "dem-test";
  c.domain.lo = {-L, -L, -L};
  c.domain.hi = {L, L, L};
  c.domain.gravity = {0, 0, 0};
  c.materials = {glass(mu, damping)};
  for (std::size_t s = 0; s < diameters.size(); ++s) {
    Species sp;
    sp.name = "s";
    sp.name += std::to_string(s);
    sp.diameter = diameters[s];
    sp.count = 0;
    sp.material = 0;
    c.species.push_back(sp);
  }
  return c;
}

// A serial DEM run on the real kernels.
struct Sim {
  Case c;
  ParticleStore s;
  ContactModel model;
  Walls walls;
  NeighborList nl;
  Vec3 g;
  double dt = 2.5e-6;
  double t = 0;
  ContactStats stats;

  explicit Sim(const Case& cs, double skin = 2e-4)
      : c(cs),
        model(make_contact_model(cs)),
        walls(make_walls(cs)),
        nl(skin, has_friction(model)),
        g(cs.domain.gravity) {}

  std::size_t add(int species, Vec3 x, Vec3 v = {}, Vec3 w = {}, std::int64_t id = -1) {
    const std::size_t i = s.size();
    s.resize(i + 1);
    s.n_owned = i + 1;
    s.id[i] = id >= 0 ? id : std::int64_t(i);
    s.species[i] = species;
    s.x[i] = x;
    s.v[i] = v;
    s.omega[i] = w;
    return i;
  }
  // After all particles are added: properties, list, initial forces.
  void start() {
    init_particle_properties(s, c);
    nl.build(s);
    stats = compute_contact_forces(s, nl, model, walls, dt);
  }
  void rebuild_if_needed() {
    if (nl.needs_rebuild(s)) nl.build(s, nl.extract_history());
  }
  void step() {
    integrate_first_half(s, dt, g);
    rebuild_if_needed();
    stats = compute_contact_forces(s, nl, model, walls, dt);
    integrate_second_half(s, dt, g);
    t += dt;
  }
  double mass(std::size_t i) const { return 1.0 / s.inv_mass[i]; }
};

}  // namespace ccdm::dem::test
