// CellMap: how the coupling kernels see the CFD cells of one rank. The gas solver's arrays are
// over the LOCAL cells (owned cells first, [0, n_owned), then ghost cells, [n_owned, n_local));
// local_of_global maps a global cell index i + nx*(j + ny*k) to its local index or -1.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>

#include "ccdm/core/cell_grid.hpp"

namespace ccdm::coupling {

struct CellMap {
  CellGrid grid;
  const int* local_of_global = nullptr;               // grid.count() entries; nullptr: local == global (serial)
  std::size_t n_local = 0;                            // owned + ghost cells
  std::size_t n_owned = 0;                            // owned cells are local [0, n_owned)
  std::array<bool, 3> periodic{false, false, false};  // periodic axes wrap, others clamp

  int local(std::int64_t global) const {
    if (global < 0 || global >= grid.count()) return -1;
    return local_of_global ? local_of_global[global] : int(global);
  }
  // Local index of cell (i, j, k) with periodic wrap (non-periodic indices must be in range).
  int local(int i, int j, int k) const {
    std::array<int, 3> c{i, j, k};
    for (int a = 0; a < 3; ++a) {
      if (periodic[a]) c[a] = ((c[a] % grid.n[a]) + grid.n[a]) % grid.n[a];
      if (c[a] < 0 || c[a] >= grid.n[a]) return -1;
    }
    return local(grid.index(c[0], c[1], c[2]));
  }
  // One rank holding every cell (local index == global index).
  static CellMap serial(const CellGrid& g, std::array<bool, 3> periodic_axes = {false, false, false}) {
    CellMap m;
    m.grid = g;
    m.n_local = m.n_owned = std::size_t(g.count());
    m.periodic = periodic_axes;
    return m;
  }
};

}  // namespace ccdm::coupling
