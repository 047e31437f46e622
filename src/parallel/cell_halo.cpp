// CellHalo: local numbering (owned, then ghosts) and the PetscSF ghost pattern.
#include "ccdm/parallel/cell_halo.hpp"

#include <petscsf.h>

#include <algorithm>
#include <string>

#include "ccdm/core/error.hpp"

namespace ccdm::parallel {

namespace {
void petsc_check(PetscErrorCode rc, const char* what) {
  if (rc != 0) throw Error(ExitCode::other, std::string("PETSc call failed in CellHalo: ") + what);
}
}  // namespace

CellHalo::CellHalo(const Partition& partition, int width, MPI_Comm comm, std::array<bool, 3> periodic)
    : grid_(partition.grid), periodic_(periodic), width_(width), comm_(comm) {
  CCDM_CHECK(width >= 0, "CellHalo: width must be >= 0");
  MPI_Comm_rank(comm, &rank_);
  MPI_Comm_size(comm, &size_);
  const std::int64_t n = grid_.count();
  CCDM_CHECK(std::int64_t(partition.owner.size()) == n, "CellHalo: partition owner array does not match its grid");
  owner_ = partition.owner;
  owner_local_.assign(std::size_t(n), 0);
  offset_.assign(std::size_t(size_) + 1, 0);
  {
    std::vector<std::int64_t> count(std::size_t(size_), 0);
    for (std::int64_t g = 0; g < n; ++g) {
      const int o = owner_[std::size_t(g)];
      CCDM_CHECK(o >= 0 && o < size_, "CellHalo: owner rank out of range for cell " + std::to_string(g));
      owner_local_[std::size_t(g)] = int(count[std::size_t(o)]++);
    }
    for (int r = 0; r < size_; ++r) offset_[std::size_t(r) + 1] = offset_[std::size_t(r)] + count[std::size_t(r)];
  }

  // Owned cells in ascending global index, then mark the ghost block around each.
  std::vector<char> mark(std::size_t(n), 0);
  for (std::int64_t g = 0; g < n; ++g)
    if (owner_[std::size_t(g)] == rank_) global_.push_back(g);
  n_owned_ = int(global_.size());
  const auto& nn = grid_.n;
  std::array<int, 3> w{};
  for (int a = 0; a < 3; ++a) w[a] = std::min(width, nn[a] - 1);  // larger offsets only repeat cells
  for (int l = 0; l < n_owned_; ++l) {
    const auto c = grid_.ijk(global_[std::size_t(l)]);
    for (int dk = -w[2]; dk <= w[2]; ++dk) {
      int k = c[2] + dk;
      if (k < 0 || k >= nn[2]) {
        if (!periodic_[2]) continue;
        k = ((k % nn[2]) + nn[2]) % nn[2];
      }
      for (int dj = -w[1]; dj <= w[1]; ++dj) {
        int j = c[1] + dj;
        if (j < 0 || j >= nn[1]) {
          if (!periodic_[1]) continue;
          j = ((j % nn[1]) + nn[1]) % nn[1];
        }
        for (int di = -w[0]; di <= w[0]; ++di) {
          int i = c[0] + di;
          if (i < 0 || i >= nn[0]) {
            if (!periodic_[0]) continue;
            i = ((i % nn[0]) + nn[0]) % nn[0];
          }
          const std::int64_t gg = grid_.index(i, j, k);
          if (owner_[std::size_t(gg)] != rank_) mark[std::size_t(gg)] = 1;
        }
      }
    }
  }
  for (std::int64_t g = 0; g < n; ++g)
    if (mark[std::size_t(g)]) global_.push_back(g);
  local_.assign(std::size_t(n), -1);
  for (std::size_t l = 0; l < global_.size(); ++l) local_[std::size_t(global_[l])] = int(l);

  PetscBool up = PETSC_FALSE;
  petsc_check(PetscInitialized(&up), "PetscInitialized");
  CCDM_CHECK(up, "CellHalo: PETSc is not initialised (ccdm::gas::petsc_initialize first)");
  sf(1);  // the one-double forest now (collective); others on first use
}

CellHalo::~CellHalo() {
  PetscBool finalized = PETSC_FALSE;
  PetscFinalized(&finalized);
  for (_p_PetscSF* p : sf_)
    if (p && !finalized) {
      PetscSF f = p;
      PetscSFDestroy(&f);
    }
}

// The star forest of ncomp doubles per cell: leaf = one double of a ghost cell (local array
// index l * ncomp + c), root = the same double of its owner (owner rank, owner-local index *
// ncomp + c). Built from the replicated owner arrays (no communication besides PetscSFSetUp,
// collective: every rank asks for the same ncomp in the same call), then kept. (Measured: with
// MPI_DOUBLE units per forest the calls were no slower than a k-double derived unit on one forest.)
_p_PetscSF* CellHalo::sf(int ncomp) const {
  CCDM_CHECK(ncomp >= 1, "CellHalo: ncomp must be >= 1");
  if (sf_.size() <= std::size_t(ncomp)) sf_.resize(std::size_t(ncomp) + 1, nullptr);
  if (sf_[std::size_t(ncomp)]) return sf_[std::size_t(ncomp)];
  const PetscInt k = ncomp;
  const PetscInt n_leaves = PetscInt(n_local() - n_owned_) * k;
  std::vector<PetscInt> ilocal(static_cast<std::size_t>(n_leaves));
  std::vector<PetscSFNode> iremote(static_cast<std::size_t>(n_leaves));
  std::size_t e = 0;
  for (int l = n_owned_; l < n_local(); ++l) {
    const std::int64_t g = global_[std::size_t(l)];
    for (PetscInt c = 0; c < k; ++c, ++e) {
      ilocal[e] = PetscInt(l) * k + c;
      iremote[e].rank = owner_[std::size_t(g)];
      iremote[e].index = PetscInt(owner_local_[std::size_t(g)]) * k + c;
    }
  }
  PetscSF f = nullptr;
  petsc_check(PetscSFCreate(comm_, &f), "PetscSFCreate");
  sf_[std::size_t(ncomp)] = f;
  petsc_check(PetscSFSetGraph(f, PetscInt(n_owned_) * k, n_leaves, ilocal.data(), PETSC_COPY_VALUES, iremote.data(),
                              PETSC_COPY_VALUES),
              "PetscSFSetGraph");
  petsc_check(PetscSFSetFromOptions(f), "PetscSFSetFromOptions");  // -sf_type basic | neighbor | ...
  petsc_check(PetscSFSetUp(f), "PetscSFSetUp");
  return f;
}

double* CellHalo::checked(std::vector<double>& v, int ncomp) const {
  CCDM_CHECK(v.size() == std::size_t(n_local()) * std::size_t(ncomp), "CellHalo: array size is not n_local * ncomp");
  return v.data();
}

double* CellHalo::checked(std::vector<Vec3>& v) const {
  CCDM_CHECK(v.size() == std::size_t(n_local()), "CellHalo: array size is not n_local");
  static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 must be three packed doubles");
  return &v.data()->x;
}

// Owners -> ghosts: roots (owned, [0, n_owned)) broadcast to leaves (ghosts) of the same array.
void CellHalo::update_ghosts(double* data, int ncomp) const {
  if (size_ == 1) return;  // one rank holds every cell: no ghosts
  PetscSF f = sf(ncomp);
  petsc_check(PetscSFBcastBegin(f, MPI_DOUBLE, data, data, MPI_REPLACE), "PetscSFBcastBegin");
  petsc_check(PetscSFBcastEnd(f, MPI_DOUBLE, data, data, MPI_REPLACE), "PetscSFBcastEnd");
}

// Ghosts -> owners: leaves summed into their roots (MPI_SUM; PetscSF adds them in a fixed order,
// so results are deterministic), then the ghost values are set to 0.
void CellHalo::reduce_to_owners(double* data, int ncomp) const {
  if (size_ == 1) return;
  PetscSF f = sf(ncomp);
  petsc_check(PetscSFReduceBegin(f, MPI_DOUBLE, data, data, MPI_SUM), "PetscSFReduceBegin");
  petsc_check(PetscSFReduceEnd(f, MPI_DOUBLE, data, data, MPI_SUM), "PetscSFReduceEnd");
  for (int l = n_owned_; l < n_local(); ++l)
    for (int c = 0; c < ncomp; ++c) data[std::size_t(l) * std::size_t(ncomp) + std::size_t(c)] = 0.0;
}

}  // namespace ccdm::parallel
