// CellHalo: local numbering (owned, then ghosts) and the neighbour-only MPI ghost pattern.
#include "ccdm/parallel/cell_halo.hpp"

#include <algorithm>
#include <string>

#include "ccdm/core/error.hpp"

namespace ccdm::parallel {

namespace {
void mpi_check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) throw Error(ExitCode::other, std::string("MPI call failed in CellHalo: ") + what);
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

  // Receive side: ghosts grouped by owner rank (ascending global index inside each group).
  std::vector<int> req_count(std::size_t(size_), 0);
  for (int l = n_owned_; l < n_local(); ++l) ++req_count[std::size_t(owner_[std::size_t(global_[std::size_t(l)])])];
  std::vector<std::vector<int>> by_rank(static_cast<std::size_t>(size_));
  for (int l = n_owned_; l < n_local(); ++l)
    by_rank[std::size_t(owner_[std::size_t(global_[std::size_t(l)])])].push_back(l);
  recv_ptr_.push_back(0);
  for (int r = 0; r < size_; ++r) {
    if (by_rank[std::size_t(r)].empty()) continue;
    recv_rank_.push_back(r);
    recv_idx_.insert(recv_idx_.end(), by_rank[std::size_t(r)].begin(), by_rank[std::size_t(r)].end());
    recv_ptr_.push_back(int(recv_idx_.size()));
  }

  // Tell each owner which of its cells we need (owner-local indices, in our order).
  std::vector<int> give_count(std::size_t(size_), 0);
  mpi_check(MPI_Alltoall(req_count.data(), 1, MPI_INT, give_count.data(), 1, MPI_INT, comm_), "Alltoall");
  std::vector<int> sdispl(std::size_t(size_) + 1, 0), rdispl(std::size_t(size_) + 1, 0);
  for (int r = 0; r < size_; ++r) {
    sdispl[std::size_t(r) + 1] = sdispl[std::size_t(r)] + req_count[std::size_t(r)];
    rdispl[std::size_t(r) + 1] = rdispl[std::size_t(r)] + give_count[std::size_t(r)];
  }
  std::vector<int> req(std::size_t(sdispl[std::size_t(size_)]));
  for (int r = 0, p = 0; r < size_; ++r)
    for (int l : by_rank[std::size_t(r)]) req[std::size_t(p++)] = owner_local_[std::size_t(global_[std::size_t(l)])];
  std::vector<int> give(std::size_t(rdispl[std::size_t(size_)]));
  mpi_check(MPI_Alltoallv(req.data(), req_count.data(), sdispl.data(), MPI_INT, give.data(), give_count.data(),
                          rdispl.data(), MPI_INT, comm_),
            "Alltoallv");
  send_ptr_.push_back(0);
  for (int r = 0; r < size_; ++r) {
    if (give_count[std::size_t(r)] == 0) continue;
    send_rank_.push_back(r);
    for (int p = rdispl[std::size_t(r)]; p < rdispl[std::size_t(r) + 1]; ++p) {
      const int l = give[std::size_t(p)];  // owned cells are in ascending global order = owner-local order
      CCDM_CHECK(l >= 0 && l < n_owned_, "CellHalo: inconsistent ghost request");
      send_idx_.push_back(l);
    }
    send_ptr_.push_back(int(send_idx_.size()));
  }
  requests_.resize(recv_rank_.size() + send_rank_.size());
}

CellHalo::~CellHalo() = default;

double* CellHalo::checked(std::vector<double>& v, int ncomp) const {
  CCDM_CHECK(v.size() == std::size_t(n_local()) * std::size_t(ncomp), "CellHalo: array size is not n_local * ncomp");
  return v.data();
}

double* CellHalo::checked(std::vector<Vec3>& v) const {
  CCDM_CHECK(v.size() == std::size_t(n_local()), "CellHalo: array size is not n_local");
  static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 must be three packed doubles");
  return &v.data()->x;
}

// Forward (owners -> ghosts) or reverse (ghosts added into owners) through the same pattern.
void CellHalo::exchange(double* data, int ncomp, bool reverse) const {
  if (send_rank_.empty() && recv_rank_.empty()) return;
  const int tag = reverse ? 7102 : 7101;
  // Forward: owners pack send_idx_ and ghosts receive recv_idx_. Reverse: ghosts pack recv_idx_
  // and owners receive into send_idx_ (added).
  const auto& out_rank = reverse ? recv_rank_ : send_rank_;
  const auto& out_ptr = reverse ? recv_ptr_ : send_ptr_;
  const auto& out_idx = reverse ? recv_idx_ : send_idx_;
  const auto& in_rank = reverse ? send_rank_ : recv_rank_;
  const auto& in_ptr = reverse ? send_ptr_ : recv_ptr_;
  const auto& in_idx = reverse ? send_idx_ : recv_idx_;
  send_buf_.resize(out_idx.size() * std::size_t(ncomp));
  recv_buf_.resize(in_idx.size() * std::size_t(ncomp));
  int nreq = 0;
  for (std::size_t i = 0; i < in_rank.size(); ++i) {
    const int b = in_ptr[i] * ncomp, cnt = (in_ptr[i + 1] - in_ptr[i]) * ncomp;
    mpi_check(MPI_Irecv(recv_buf_.data() + b, cnt, MPI_DOUBLE, in_rank[i], tag, comm_, &requests_[std::size_t(nreq++)]),
              "Irecv");
  }
  for (std::size_t p = 0; p < out_idx.size(); ++p)
    for (int c = 0; c < ncomp; ++c)
      send_buf_[p * std::size_t(ncomp) + std::size_t(c)] =
          data[std::size_t(out_idx[p]) * std::size_t(ncomp) + std::size_t(c)];
  for (std::size_t i = 0; i < out_rank.size(); ++i) {
    const int b = out_ptr[i] * ncomp, cnt = (out_ptr[i + 1] - out_ptr[i]) * ncomp;
    mpi_check(
        MPI_Isend(send_buf_.data() + b, cnt, MPI_DOUBLE, out_rank[i], tag, comm_, &requests_[std::size_t(nreq++)]),
        "Isend");
  }
  mpi_check(MPI_Waitall(nreq, requests_.data(), MPI_STATUSES_IGNORE), "Waitall");
  if (!reverse) {
    for (std::size_t p = 0; p < in_idx.size(); ++p)
      for (int c = 0; c < ncomp; ++c)
        data[std::size_t(in_idx[p]) * std::size_t(ncomp) + std::size_t(c)] =
            recv_buf_[p * std::size_t(ncomp) + std::size_t(c)];
  } else {
    // Sum in a fixed order (by sending rank, then request order): deterministic results.
    for (std::size_t p = 0; p < in_idx.size(); ++p)
      for (int c = 0; c < ncomp; ++c)
        data[std::size_t(in_idx[p]) * std::size_t(ncomp) + std::size_t(c)] +=
            recv_buf_[p * std::size_t(ncomp) + std::size_t(c)];
  }
}

void CellHalo::update_ghosts(double* data, int ncomp) const { exchange(data, ncomp, false); }

void CellHalo::reduce_to_owners(double* data, int ncomp) const {
  exchange(data, ncomp, true);
  for (int l = n_owned_; l < n_local(); ++l)
    for (int c = 0; c < ncomp; ++c) data[std::size_t(l) * std::size_t(ncomp) + std::size_t(c)] = 0.0;
}

}  // namespace ccdm::parallel
