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

// fluid_force = false: the caller guarantees store.fluid_force is all zero (no gas coupling
// on), so it is not read (one array less per pass over the particles; same result).
void integrate_first_half(ParticleStore& store, double dt, const Vec3& gravity, bool fluid_force = true);

// The same first half, and in the same pass the neighbour list's rebuild test: returns true
// when some owned particle ends more than sqrt(limit2) from x0[i] (x0: the positions at the
// list's build, at least n_owned of them; NeighborList::needs_rebuild's test on the new
// positions, so the caller can skip that second pass).
bool integrate_first_half_moved(ParticleStore& store, double dt, const Vec3& gravity, bool fluid_force, const Vec3* x0,
                                double limit2);
void integrate_second_half(ParticleStore& store, double dt, const Vec3& gravity, bool fluid_force = true);

// The second half of the last step (which the caller left pending: nothing read v or omega
// since, and the forces are those it would have used) and this step's first half, in one pass:
// the same doubles as integrate_second_half followed by integrate_first_half(_moved).
void integrate_pending_and_first_half(ParticleStore& store, double dt, const Vec3& gravity, bool fluid_force);
bool integrate_pending_and_first_half_moved(ParticleStore& store, double dt, const Vec3& gravity, bool fluid_force,
                                            const Vec3* x0, double limit2);

// Kinetic energy (translation + rotation) and momentum of the owned particles (diagnostics,
// tests).
double kinetic_energy(const ParticleStore& store);
Vec3 total_momentum(const ParticleStore& store);

}  // namespace ccdm::dem
