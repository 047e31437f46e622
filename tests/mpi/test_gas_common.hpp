// Shared helpers of the gas-layer tests: PETSc environment, test partitions, solver set-up.
#pragma once
#include <gtest/gtest.h>
#include <mpi.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "ccdm/gas/gas_solver.hpp"
#include "ccdm/parallel/cell_halo.hpp"

namespace ccdm::gas::test {

// PETSc up for the whole test binary (MPI is already initialised by the gtest main).
class PetscEnvironment : public ::testing::Environment {
 public:
  void SetUp() override { petsc_initialize({}); }
  void TearDown() override { petsc_finalize(); }
};

inline int comm_rank(MPI_Comm c) {
  int r = 0;
  MPI_Comm_rank(c, &r);
  return r;
}
inline int comm_size(MPI_Comm c) {
  int s = 1;
  MPI_Comm_size(c, &s);
  return s;
}

inline CellGrid make_grid(Vec3 lo, Vec3 hi, std::array<int, 3> n) {
  CellGrid g;
  g.lo = lo;
  g.hi = hi;
  g.n = n;
  return g;
}

// Slab partition along z: owner = k * size / nz.
inline Partition slab_partition(const CellGrid& g, MPI_Comm comm) {
  Partition p;
  p.grid = g;
  p.rank = comm_rank(comm);
  p.size = comm_size(comm);
  p.owner.resize(std::size_t(g.count()));
  for (std::int64_t c = 0; c < g.count(); ++c)
    p.owner[std::size_t(c)] = int(std::int64_t(g.ijk(c)[2]) * p.size / g.n[2]);
  return p;
}

// An irregular partition (blocks of 3 x 5 cells dealt round-robin, shuffled): no slabs, ranks
// with several disconnected pieces, as METIS may produce.
inline Partition irregular_partition(const CellGrid& g, MPI_Comm comm) {
  Partition p;
  p.grid = g;
  p.rank = comm_rank(comm);
  p.size = comm_size(comm);
  p.owner.resize(std::size_t(g.count()));
  for (std::int64_t c = 0; c < g.count(); ++c) {
    const auto ijk = g.ijk(c);
    const std::uint64_t blk =
        std::uint64_t(ijk[0] / 3) * 7919u + std::uint64_t(ijk[1] / 2) * 104729u + std::uint64_t(ijk[2] / 5) * 31u;
    p.owner[std::size_t(c)] = int((blk * 2654435761u >> 7) % std::uint64_t(p.size));
  }
  return p;
}

}  // namespace ccdm::gas::test
