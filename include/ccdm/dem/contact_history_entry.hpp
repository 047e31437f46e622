// One pair's tangential contact history, in a form that survives neighbour-list rebuilds,
// reordering, migration between ranks and checkpoints: keyed by the two global ids
// (id_lo < id_hi), displacement expressed as seen from the particle with the lower id.
#pragma once
#include <cstdint>

#include "ccdm/core/vec3.hpp"

namespace ccdm {

struct ContactHistoryEntry {
  std::int64_t id_lo = 0;
  std::int64_t id_hi = 0;
  Vec3 delta_t;  // accumulated tangential displacement of lo relative to hi, m
};

}  // namespace ccdm
