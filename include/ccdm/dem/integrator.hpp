// Velocity Verlet for translation and rotation (spheres, isotropic inertia), over the OWNED
// particles:
//   first half:  v += dt/2 (inv_m (f + f_fluid) + g);  w += dt/2 inv_I torque;  x += dt v
//   (recompute contact forces)
//   second half: v += dt/2 (inv_m (f + f_fluid) + g);  w += dt/2 inv_I torque
// f, torque: the contact sweep's accumulators; f_fluid = store.fluid_force (already a force);
// gravity enters as m g. A particle with inv_mass == 0 is fixed (no gravity either).
// Second order, symplectic for conservative forces; the step must resolve contacts
// (PHYSICS.md 1.4).
#pragma once
#include "ccdm/core/vec3.hpp"
#include "ccdm/particles/particle_store.hpp"

namespace ccdm::dem {

void integrate_first_half(ParticleStore& store, double dt, const Vec3& gravity);
void integrate_second_half(ParticleStore& store, double dt, const Vec3& gravity);

// Kinetic energy (translation + rotation) and momentum of the owned particles (diagnostics,
// tests).
double kinetic_energy(const ParticleStore& store);
Vec3 total_momentum(const ParticleStore& store);

}  // namespace ccdm::dem
