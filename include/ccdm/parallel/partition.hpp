// Partition: which rank owns each cell of the partition grid (the CFD grid when there is gas,
// a DEM grid otherwise). A rank owns the particles whose centres lie in its cells.
// Built by parallel::make_partition (METIS, weighted by cost + particles per cell).
#pragma once
#include <cstdint>
#include <vector>

#include "ccdm/core/cell_grid.hpp"

namespace ccdm {

struct Partition {
  CellGrid grid;
  std::vector<int> owner;  // owner rank of every global cell (replicated on all ranks)
  int rank = 0;
  int size = 1;

  int owner_of_point(const Vec3& p) const { return owner[std::size_t(grid.cell_of(p))]; }
};

}  // namespace ccdm
