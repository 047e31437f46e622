// compute_contact_forces: one contact sweep. Zeroes f and torque of the owned particles, then
// adds every particle-particle contact of the neighbour list and every particle-wall
// contact, and updates the tangential histories (pair history in the list, wall history in
// store.wall_history). Each pair is evaluated in canonical orientation (a = lower global id),
// so the pair force does not depend on storage order or rank count; +F goes to a and -F to b,
// each only when owned (ghost pairs are computed on both ranks: "newton off" for ghosts).
// Gravity and the fluid force are not included here (the integrator adds them).
// The law is dispatched once (std::visit) and the friction / rolling switches are template
// parameters of the sweep: a friction-free case has no tangential work and no history.
// Where the CPU has AVX-512 or AVX2 the sweep runs (part of) its work in vector lanes with
// bitwise the same results (contact_lanes.hpp; CCDM_PAIR_LANES=0 in the environment turns
// the lanes off).
#pragma once
#include <cstdint>

#include "ccdm/dem/contact_model.hpp"
#include "ccdm/dem/neighbor_list.hpp"
#include "ccdm/dem/walls.hpp"
#include "ccdm/particles/particle_store.hpp"

namespace ccdm::dem {

struct ContactStats {
  double max_overlap_ratio = 0;        // max over contacts of dn / (smaller diameter); wall: dn / d
  std::int64_t max_overlap_id_a = -1;  // ids of that contact (id_b = -1 - face for a wall)
  std::int64_t max_overlap_id_b = -1;
  std::int64_t n_contacts = 0;  // particle-particle contacts (an owned-ghost pair counts once per rank)
  std::int64_t n_wall_contacts = 0;
};

ContactStats compute_contact_forces(ParticleStore& store, NeighborList& list, const ContactModel& model,
                                    const Walls& walls, double dt);

// Enable store.has_wall_history (and size it) when the law has friction; call at set-up,
// before ghosts/migration buffers are sized. Returns the flag.
bool enable_wall_history(ParticleStore& store, const ContactModel& model);

}  // namespace ccdm::dem
