// CellGrid: a uniform structured grid over the domain box (the CFD grid, or the DEM
// partition grid when there is no gas). Cell index = i + nx*(j + ny*k), x fastest.
#pragma once
#include <algorithm>
#include <array>
#include <cstdint>

#include "ccdm/core/vec3.hpp"

namespace ccdm {

struct CellGrid {
  Vec3 lo, hi;
  std::array<int, 3> n{1, 1, 1};

  Vec3 spacing() const { return {(hi.x - lo.x) / n[0], (hi.y - lo.y) / n[1], (hi.z - lo.z) / n[2]}; }
  double cell_volume() const {
    const Vec3 h = spacing();
    return h.x * h.y * h.z;
  }
  std::int64_t count() const { return std::int64_t(n[0]) * n[1] * n[2]; }
  std::int64_t index(int i, int j, int k) const { return i + std::int64_t(n[0]) * (j + std::int64_t(n[1]) * k); }
  std::array<int, 3> ijk(std::int64_t c) const {
    const int i = int(c % n[0]);
    const std::int64_t r = c / n[0];
    return {i, int(r % n[1]), int(r / n[1])};
  }
  // Cell holding point p, clamped into the grid (points on or beyond the boundary go to the
  // nearest boundary cell).
  std::array<int, 3> ijk_of(const Vec3& p) const {
    const Vec3 h = spacing();
    std::array<int, 3> c{};
    for (int a = 0; a < 3; ++a) {
      const int i = int((p[a] - lo[a]) / h[a]);
      c[a] = std::clamp(i, 0, n[a] - 1);
    }
    return c;
  }
  std::int64_t cell_of(const Vec3& p) const {
    const auto c = ijk_of(p);
    return index(c[0], c[1], c[2]);
  }
  Vec3 centre(int i, int j, int k) const {
    const Vec3 h = spacing();
    return {lo.x + (i + 0.5) * h.x, lo.y + (j + 0.5) * h.y, lo.z + (k + 0.5) * h.z};
  }
};

}  // namespace ccdm
