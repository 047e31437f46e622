// Benchmark (CTest label `long`, left out of CI): the paper's 25 000-particle binary bed
// (PHYSICS.md 0) inserted at random in the whole bed and settling under gravity with
// hertz-mindlin (friction 0.3, c_n = 0.2) at dt = 2.5e-6 s, DEM only. Prints particle-steps
// per second of CPU time split into contact / neighbour / integrate, for comparison with
// LIGGGHTS on the same bed. Steps: env CCDM_DEM_BENCH_STEPS (default 40 000 = 0.1 s).
// Asserts the run stays healthy (finite, inside, overlaps < 5 % of d) and loses mechanical
// energy (kinetic + potential; damped contacts can only dissipate it). Not the kinetic energy
// alone: inserted over the whole 0.26 m height, most of the bed is still falling at 0.1 s.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <ctime>

#include "../unit/test_dem_common.hpp"
#include "ccdm/dem/health.hpp"
#include "ccdm/dem/time_scales.hpp"

using namespace ccdm;
using namespace ccdm::dem;
using namespace ccdm::dem::test;

TEST(DemBench, SettlingBed25k) {
  Case c = make_case({0.001, 0.002}, 0.3, 0.2);
  c.domain.lo = {0, 0, 0};
  c.domain.hi = {0.065, 0.0081, 0.26};
  c.domain.gravity = {0, 0, -9.81};
  c.species[0].count = 22223;
  c.species[1].count = 2777;
  const char* env = std::getenv("CCDM_DEM_BENCH_STEPS");
  const int steps = env ? std::atoi(env) : 40000;
  const auto ins = random_insertion(c, c.domain.lo, c.domain.hi, 1);
  Sim sim(c, neighbor_skin(c));
  for (const auto& p : ins) sim.add(p.species, p.x);
  init_particle_properties(sim.s, c);
  sim.nl.sort_by_bin(sim.s);
  sim.start();
  const auto mechanical_energy = [&] {
    double pe = 0;
    for (std::size_t i = 0; i < sim.s.n_owned; ++i) pe -= dot(sim.g, sim.s.x[i]) / sim.s.inv_mass[i];
    return kinetic_energy(sim.s) + pe;
  };
  const double e0 = mechanical_energy();
  const auto cpu = [] { return double(std::clock()) / CLOCKS_PER_SEC; };
  double t_contact = 0, t_neigh = 0, t_int = 0;
  std::int64_t contacts = 0;
  for (int k = 0; k < steps; ++k) {
    const double a0 = cpu();
    integrate_first_half(sim.s, sim.dt, sim.g);
    const double a1 = cpu();
    if (sim.nl.needs_rebuild(sim.s)) {
      const auto h = sim.nl.extract_history();
      if (sim.nl.builds() % 20 == 0) sim.nl.sort_by_bin(sim.s);
      sim.nl.build(sim.s, h);
    }
    const double a2 = cpu();
    sim.stats = compute_contact_forces(sim.s, sim.nl, sim.model, sim.walls, sim.dt);
    const double a3 = cpu();
    integrate_second_half(sim.s, sim.dt, sim.g);
    const double a4 = cpu();
    t_int += (a1 - a0) + (a4 - a3);
    t_neigh += a2 - a1;
    t_contact += a3 - a2;
    contacts += sim.stats.n_contacts + sim.stats.n_wall_contacts;
    ASSERT_LT(sim.stats.max_overlap_ratio, 0.05) << "step " << k;
  }
  std::string msg;
  EXPECT_EQ(find_unhealthy(sim.s, c.domain.lo, c.domain.hi, &msg), -1) << msg;
  const double total = t_contact + t_neigh + t_int;
  std::printf("dem bench: %d steps, %zu particles, %.1f contacts/particle (mean), %zu list builds\n", steps,
              sim.s.n_owned, double(contacts) / steps / double(sim.s.n_owned), sim.nl.builds());
  std::printf("dem bench: cpu s: contact %.2f neighbour %.2f integrate %.2f -> %.3e particle-steps/s\n", t_contact,
              t_neigh, t_int, double(steps) * double(sim.s.n_owned) / total);
  const double e1 = mechanical_energy();
  std::printf("dem bench: mechanical energy %.6e J -> %.6e J (kinetic %.6e J)\n", e0, e1, kinetic_energy(sim.s));
  EXPECT_LT(e1, e0);
}
