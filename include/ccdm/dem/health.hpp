// Health checks for exit code 3 (SPEC.md): local answers per rank, reduced by the driver.
#pragma once
#include <array>
#include <string>

#include "ccdm/core/vec3.hpp"
#include "ccdm/dem/contact_forces.hpp"
#include "ccdm/particles/particle_store.hpp"

namespace ccdm::dem {

// Index of the first OWNED particle with a non-finite position or velocity (or angular
// velocity) or a centre outside [lo, hi] on a checked axis (pass check_axis false for
// periodic axes, whose positions are wrapped elsewhere); -1 when all are healthy. When a
// particle is found and `message` is given, it names the particle id, the quantity and its
// value.
int find_unhealthy(const ParticleStore& store, Vec3 lo, Vec3 hi, std::string* message = nullptr,
                   std::array<bool, 3> check_axis = {true, true, true});

// True when stats.max_overlap_ratio exceeds overlap_limit; `message` names the pair.
bool overlap_exceeded(const ContactStats& stats, double overlap_limit, std::string* message = nullptr);

}  // namespace ccdm::dem
