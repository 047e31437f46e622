// Partitioner: builds the one Partition that serves particles and gas (DESIGN.md, parallel
// decomposition): METIS k-way on the 6-neighbour cell graph with vertex weight = cell cost +
// particles per cell, computed on rank 0 and broadcast; slabs along the longest axis as a
// fallback. Also the DEM partition grid for gas-free cases and the load-imbalance measure.
#pragma once
#include <mpi.h>

#include <vector>

#include "ccdm/case/case.hpp"
#include "ccdm/core/cell_grid.hpp"
#include "ccdm/parallel/partition.hpp"
#include "ccdm/particles/particle_store.hpp"

namespace ccdm::parallel {

// Collective. Owner rank of every cell of `grid` for the ranks of `comm`, balancing
// `cell_weight` (one value >= 0 per global cell; only rank 0's copy is used). Deterministic and
// identical on all ranks. Throws ccdm::Error (on all ranks) if METIS fails. 1 rank: all zero.
Partition make_partition(const CellGrid& grid, const std::vector<double>& cell_weight, MPI_Comm comm);

// Serial core of make_partition: METIS_PartGraphKway (contiguous parts, 2 % imbalance
// allowed, fixed seed) into `nparts` parts; falls back to slab_partition if a part would be
// empty, or if METIS's weight imbalance exceeds 1.1 and the slabs balance better. Throws
// ccdm::Error if METIS fails.
std::vector<int> partition_cells(const CellGrid& grid, const std::vector<double>& cell_weight, int nparts);

// Slabs along the physically longest axis, contiguous runs of cells (axis-major order) with
// about equal cumulative weight; every part non-empty when there are at least nparts cells.
std::vector<int> slab_partition(const CellGrid& grid, const std::vector<double>& cell_weight, int nparts);

// DEM partition grid for a gas-free case: cells about 2.5 largest diameters wide and never
// narrower than `cutoff` (at least one cell per axis).
CellGrid make_dem_grid(const Case& c, double cutoff);

// Collective. Per-cell weight = cell_cost + number of owned particles whose centre is in the
// cell, summed over all ranks (replicated). For make_partition / repartition.
std::vector<double> particle_cell_weights(const CellGrid& grid, const ParticleStore& store, double cell_cost,
                                          MPI_Comm comm);

// Sum of the weights of the cells of each part (size nparts).
std::vector<double> part_weights(const std::vector<int>& owner, const std::vector<double>& cell_weight, int nparts);

// Collective. Moves per-cell values from the cells' old owners to their new owners (the gas
// state when a run repartitions). `values` holds, on each rank, `width` doubles per cell it
// owns under old_owner, cells in ascending global index; the result holds the same for the
// cells it owns under new_owner. old_owner and new_owner are replicated (Partition::owner).
std::vector<double> redistribute_cells(const std::vector<int>& old_owner, const std::vector<int>& new_owner,
                                       const std::vector<double>& values, int width, MPI_Comm comm);

// Collective. Load imbalance = max over ranks / mean over ranks of local_work (1 if all zero).
double imbalance(double local_work, MPI_Comm comm);

}  // namespace ccdm::parallel
