// CellHalo: the local cell numbering of one rank (owned cells, then ghost cells) and the
// ghost pattern, a PetscSF built once, that copies owner values to ghost copies (update_ghosts:
// PetscSFBcast) and sums ghost contributions into their owners (reduce_to_owners:
// PetscSFReduce with MPI_SUM).
//
// Vocabulary (Cabana's): owned = cells whose owner (Partition::owner) is this rank, in
// ascending global index; ghost = cells owned by another rank that lie within `width` cells
// (the (2 width + 1)^3 block, i.e. the 26-neighbourhood for width 1; wrapped across periodic
// axes) of an owned cell, in ascending global index. Local index: owned 0..n_owned-1, then
// ghosts n_owned..n_local-1. A ghost is never a cell owned by this rank: on a periodic axis the
// wrapped neighbour of an owned cell may be owned here too, and then it is simply that owned cell.
//
// The star forest: roots = this rank's owned cells (local 0..n_owned-1), leaves = its ghost
// cells (local n_owned..n_local-1), each leaf pointing at (owner rank, index among the owner's
// cells), expanded to ncomp doubles per cell. It is built from the replicated owner arrays (no
// communication besides PetscSFSetUp), once per ncomp, and kept. PETSc must be initialised before a CellHalo is built
// (the driver does it whenever the case has gas; the tests' PETSc environment otherwise); the constructor checks it.
// The "packed" numbering (rank 0's owned cells, then rank 1's, ...) is the contiguous row
// numbering a distributed matrix needs (PETSc MPIAIJ): packed_of_global(g).
#pragma once
#include <mpi.h>

#include <array>
#include <cstdint>
#include <vector>

#include "ccdm/core/vec3.hpp"
#include "ccdm/parallel/partition.hpp"

struct _p_PetscSF;  // PETSc's PetscSF is a pointer to this

namespace ccdm::parallel {

class CellHalo {
 public:
  // Collective over comm. periodic[a]: axis a wraps (domain.boundaries periodic). PETSc must be
  // initialised (throws otherwise).
  CellHalo(const Partition& partition, int width, MPI_Comm comm, std::array<bool, 3> periodic = {false, false, false});
  CellHalo(const CellHalo&) = delete;
  CellHalo& operator=(const CellHalo&) = delete;
  ~CellHalo();

  const CellGrid& grid() const { return grid_; }
  const std::array<bool, 3>& periodic() const { return periodic_; }
  int width() const { return width_; }
  MPI_Comm comm() const { return comm_; }
  int rank() const { return rank_; }
  int size() const { return size_; }

  int n_owned() const { return n_owned_; }
  int n_local() const { return int(global_.size()); }
  std::int64_t n_global() const { return grid_.count(); }
  // Global cell index of local cell l (0 <= l < n_local).
  const std::vector<std::int64_t>& global_of_local() const { return global_; }
  std::int64_t global_of_local(int l) const { return global_[std::size_t(l)]; }
  // Local index of global cell g on this rank, or -1 if it is neither owned nor a ghost here.
  int local_of_global(std::int64_t g) const { return local_[std::size_t(g)]; }
  // Owner rank of global cell g.
  int owner_of_global(std::int64_t g) const { return owner_[std::size_t(g)]; }
  // Contiguous rank-major numbering: rank r's owned cells are
  // [packed_offset(r), packed_offset(r + 1)), in ascending global index.
  std::int64_t packed_of_global(std::int64_t g) const {
    return offset_[std::size_t(owner_[std::size_t(g)])] + owner_local_[std::size_t(g)];
  }
  std::int64_t packed_offset(int r) const { return offset_[std::size_t(r)]; }

  // Owner values -> ghost copies, ncomp doubles per cell (data has n_local * ncomp entries,
  // cell-major: data[l * ncomp + c]). Collective over the neighbour ranks.
  void update_ghosts(double* data, int ncomp) const;
  // Ghost contributions are added into their owners, then ghost values are set to 0.
  void reduce_to_owners(double* data, int ncomp) const;

  void update_ghosts(std::vector<double>& v) const { update_ghosts(checked(v, 1), 1); }
  void update_ghosts(std::vector<Vec3>& v) const { update_ghosts(checked(v), 3); }
  void reduce_to_owners(std::vector<double>& v) const { reduce_to_owners(checked(v, 1), 1); }
  void reduce_to_owners(std::vector<Vec3>& v) const { reduce_to_owners(checked(v), 3); }
  // n_local * ncomp doubles.
  void update_ghosts(std::vector<double>& v, int ncomp) const { update_ghosts(checked(v, ncomp), ncomp); }
  void reduce_to_owners(std::vector<double>& v, int ncomp) const { reduce_to_owners(checked(v, ncomp), ncomp); }

 private:
  double* checked(std::vector<double>& v, int ncomp) const;
  double* checked(std::vector<Vec3>& v) const;

  CellGrid grid_;
  std::array<bool, 3> periodic_{};
  int width_ = 1;
  MPI_Comm comm_ = MPI_COMM_NULL;
  int rank_ = 0, size_ = 1;
  int n_owned_ = 0;
  std::vector<std::int64_t> global_;  // local -> global
  std::vector<int> local_;            // global -> local or -1 (replicated)
  std::vector<int> owner_;            // global -> owner rank (replicated)
  std::vector<int> owner_local_;      // global -> index among its owner's cells (replicated)
  std::vector<std::int64_t> offset_;  // size + 1 packed offsets

  // The ghost pattern: one PETSc star forest (PetscSF, an opaque pointer here) per number of
  // doubles per cell, built on first use and kept (cell_halo.cpp).
  mutable std::vector<_p_PetscSF*> sf_;
  _p_PetscSF* sf(int ncomp) const;
};

}  // namespace ccdm::parallel
