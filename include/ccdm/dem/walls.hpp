// Walls: the faces of the domain box (Case::domain) that are not periodic, with the case's
// wall_material. A wall is a flat plane of infinite mass and radius: particle-wall contacts
// use the pair law with R* = R_i, m* = m_i and E*, G*, mu, damping of (particle material,
// wall material). Face index w (also the slot in ParticleStore::wall_history):
// 0 x-, 1 x+, 2 y-, 3 y+, 4 z-, 5 z+.
#pragma once
#include <array>

#include "ccdm/case/case.hpp"
#include "ccdm/core/vec3.hpp"

namespace ccdm::dem {

struct Walls {
  Vec3 lo, hi;                   // the box
  std::array<bool, 6> active{};  // per face (see above)
  int material = 0;              // index into Case::materials

  bool any() const {
    for (bool a : active)
      if (a) return true;
    return false;
  }
};

// Distance from a centre x to wall face `face` (0 x-, 1 x+, ... 5 z+), positive inside the box.
inline double wall_gap(const Walls& walls, int face, const Vec3& x) {
  const int ax = face >> 1;
  return (face & 1) ? walls.hi[ax] - x[ax] : x[ax] - walls.lo[ax];
}

inline Walls make_walls(const Case& c) {
  Walls w;
  w.lo = c.domain.lo;
  w.hi = c.domain.hi;
  w.material = c.wall_material;
  for (int a = 0; a < 3; ++a) {
    const bool wall = c.domain.boundaries[std::size_t(a)] == BoundaryKind::wall;
    w.active[std::size_t(2 * a)] = wall;
    w.active[std::size_t(2 * a + 1)] = wall;
  }
  return w;
}

}  // namespace ccdm::dem
