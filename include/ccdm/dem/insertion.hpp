// Random non-overlapping insertion (insertion.method: random) and per-particle properties.
//
// random_insertion: sequential random addition, largest species first, in the box [lo, hi]
// (the insertion region) shrunk by each particle's radius, so no particle touches a wall or
// leaves the region. Candidates are tested against the particles already placed in the 27
// neighbouring cells of a grid of edge >= 2 r_max. Random numbers: std::mt19937_64 (fully
// specified by the C++ standard) seeded with `seed`, bits mapped to doubles by hand
// ((u >> 11) * 2^-53), so the packing is identical on every machine and compiler.
// At most `max_attempts_per_particle` candidates per particle; then InputError explaining
// which species did not fit and the solids fraction reached.
#pragma once
#include <cstdint>
#include <vector>

#include "ccdm/case/case.hpp"
#include "ccdm/core/vec3.hpp"
#include "ccdm/particles/particle_store.hpp"

namespace ccdm::dem {

struct InsertedParticle {
  int species = 0;
  Vec3 x;
};

std::vector<InsertedParticle> random_insertion(const Case& c, Vec3 lo, Vec3 hi, std::uint64_t seed,
                                               int max_attempts_per_particle = 20000);

// Fill radius, inv_mass and inv_inertia (solid sphere, I = 2/5 m r^2) of every particle
// (owned and ghost) from its species; enables store.has_wall_history when the case has
// friction (sizing wall_history).
void init_particle_properties(ParticleStore& store, const Case& c);

// Uniform double in [0, 1) from 53 random bits (portable).
inline double uniform01(std::uint64_t bits) { return double(bits >> 11) * 0x1.0p-53; }

}  // namespace ccdm::dem
