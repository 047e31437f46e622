// Gas-to-particle interpolation of cell-centred fields (u, eps, grad p).
//
// cell:      f(x_i) = sum_c w_ic f_c with the particle's voidage weights (voidage.hpp); with
//            centroid weights this is the value of the particle's cell. Because the gas sink
//            uses the same weights, scheme 3 is then exactly momentum-conservative.
// trilinear: over the 8 surrounding cell centres; along a non-periodic axis a point beyond the
//            first/last centre takes the boundary value (clamped: constant extrapolation to
//            the wall), along a periodic axis the stencil wraps. A stencil cell absent from the
//            rank (local index -1) falls back to the cell value and is counted.
#pragma once
#include <cmath>
#include <cstddef>

#include "ccdm/coupling/cell_map.hpp"
#include "ccdm/coupling/voidage.hpp"

namespace ccdm::coupling {

enum class Interpolation { cell, trilinear };

// Weighted cell value of particle row p.
template <class T>
T interpolate_cell(const ParticleWeights& wts, std::size_t p, const T* field) {
  T acc{};
  for (std::uint32_t e = wts.offset[p]; e < wts.offset[p + 1]; ++e) acc += field[wts.cell[e]] * wts.w[e];
  return acc;
}

// Trilinear value at x; `fallback` is the home cell, used when a stencil cell is absent
// (then *missing is incremented).
template <class T>
T interpolate_trilinear(const CellMap& map, const T* field, const Vec3& x, int fallback,
                        std::size_t* missing = nullptr) {
  const CellGrid& g = map.grid;
  int i0[3], i1[3];
  double t[3];
  for (int a = 0; a < 3; ++a) {
    const double h = (g.hi[a] - g.lo[a]) / g.n[a];
    const double s = (x[a] - g.lo[a]) / h - 0.5;
    const int i = int(std::floor(s));
    t[a] = s - i;
    i0[a] = i;
    i1[a] = i + 1;
    if (!map.periodic[a]) {
      if (i < 0) {
        i0[a] = i1[a] = 0;
        t[a] = 0.0;
      } else if (i >= g.n[a] - 1) {
        i0[a] = i1[a] = g.n[a] - 1;
        t[a] = 0.0;
      }
    }
  }
  T acc{};
  for (int m = 0; m < 8; ++m) {
    const int di = m & 1, dj = (m >> 1) & 1, dk = (m >> 2) & 1;
    const double w = (di ? t[0] : 1 - t[0]) * (dj ? t[1] : 1 - t[1]) * (dk ? t[2] : 1 - t[2]);
    if (w == 0.0) continue;
    const int c = map.local(di ? i1[0] : i0[0], dj ? i1[1] : i0[1], dk ? i1[2] : i0[2]);
    if (c < 0) {
      if (missing) ++*missing;
      return field[fallback];
    }
    acc += field[c] * w;
  }
  return acc;
}

// The interpolated value of particle row p (store position x) under the chosen option.
template <class T>
T interpolate(Interpolation how, const CellMap& map, const ParticleWeights& wts, std::size_t p, const Vec3& x,
              const T* field, std::size_t* missing = nullptr) {
  if (how == Interpolation::cell) return interpolate_cell(wts, p, field);
  return interpolate_trilinear(map, field, x, wts.home[p], missing);
}

}  // namespace ccdm::coupling
