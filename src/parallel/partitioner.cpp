// Partitioner (see partitioner.hpp): METIS k-way on the 6-neighbour cell graph, slab fallback,
// DEM partition grid, imbalance.
#include "ccdm/parallel/partitioner.hpp"

#include <metis.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "ccdm/core/error.hpp"

namespace ccdm::parallel {

namespace {

int longest_axis(const CellGrid& g) {
  int ax = 0;
  for (int a = 1; a < 3; ++a)
    if (g.hi[a] - g.lo[a] > g.hi[ax] - g.lo[ax]) ax = a;
  return ax;
}

}  // namespace

std::vector<double> part_weights(const std::vector<int>& owner, const std::vector<double>& cell_weight, int nparts) {
  std::vector<double> w(std::size_t(nparts), 0.0);
  for (std::size_t c = 0; c < owner.size(); ++c) w[std::size_t(owner[c])] += cell_weight[c];
  return w;
}

std::vector<int> slab_partition(const CellGrid& grid, const std::vector<double>& cell_weight, int nparts) {
  const std::int64_t nc = grid.count();
  CCDM_CHECK(std::int64_t(cell_weight.size()) == nc, "slab_partition: one weight per cell expected");
  CCDM_CHECK(nparts >= 1, "slab_partition: nparts must be positive");
  std::vector<int> owner(std::size_t(nc), 0);
  if (nparts == 1) return owner;
  // Cells in axis-major order: the longest axis slowest, so contiguous runs are slabs.
  const int ax = longest_axis(grid);
  const int a1 = (ax + 1) % 3, a2 = (ax + 2) % 3;
  std::vector<std::int64_t> order;
  order.reserve(std::size_t(nc));
  std::array<int, 3> ijk{};
  for (ijk[ax] = 0; ijk[ax] < grid.n[ax]; ++ijk[ax])
    for (ijk[a2] = 0; ijk[a2] < grid.n[a2]; ++ijk[a2])
      for (ijk[a1] = 0; ijk[a1] < grid.n[a1]; ++ijk[a1]) order.push_back(grid.index(ijk[0], ijk[1], ijk[2]));
  if (nc < nparts) {  // not enough cells: parts >= nc stay empty
    for (std::int64_t l = 0; l < nc; ++l) owner[std::size_t(order[std::size_t(l)])] = int(l);
    return owner;
  }
  double total = 0;
  for (double w : cell_weight) total += std::max(w, 0.0);
  double cum = 0;
  int prev = 0;
  for (std::int64_t l = 0; l < nc; ++l) {
    const double w = std::max(cell_weight[std::size_t(order[std::size_t(l)])], 0.0);
    const double mid = total > 0 ? (cum + 0.5 * w) / total : (double(l) + 0.5) / double(nc);
    int p = int(mid * nparts);
    // Monotone, no part skipped, enough cells left for the remaining parts.
    const std::int64_t lower = std::max<std::int64_t>(prev, nparts - nc + l);
    const std::int64_t upper = std::min<std::int64_t>({prev + 1, l, nparts - 1});
    p = int(std::clamp<std::int64_t>(p, lower, upper));
    owner[std::size_t(order[std::size_t(l)])] = p;
    prev = p;
    cum += w;
  }
  return owner;
}

std::vector<int> partition_cells(const CellGrid& grid, const std::vector<double>& cell_weight, int nparts) {
  const std::int64_t nc = grid.count();
  CCDM_CHECK(std::int64_t(cell_weight.size()) == nc, "partition_cells: one weight per cell expected");
  CCDM_CHECK(nparts >= 1, "partition_cells: nparts must be positive");
  if (nparts == 1) return std::vector<int>(std::size_t(nc), 0);
  if (nc <= nparts) return slab_partition(grid, cell_weight, nparts);
  CCDM_CHECK(nc < std::int64_t(INT32_MAX) / 8, "partition_cells: too many cells for 32-bit METIS");

  // 6-neighbour graph (CSR).
  std::vector<idx_t> xadj(std::size_t(nc) + 1, 0), adjncy;
  adjncy.reserve(std::size_t(nc) * 6);
  for (std::int64_t c = 0; c < nc; ++c) {
    const auto ijk = grid.ijk(c);
    for (int a = 0; a < 3; ++a)
      for (int d = -1; d <= 1; d += 2) {
        auto q = ijk;
        q[a] += d;
        if (q[a] < 0 || q[a] >= grid.n[a]) continue;
        adjncy.push_back(idx_t(grid.index(q[0], q[1], q[2])));
      }
    xadj[std::size_t(c) + 1] = idx_t(adjncy.size());
  }
  // Integer vertex weights: the largest weight maps to <= 1e6 and the sum stays < 2^30.
  double wmax = 0, wsum = 0;
  for (double w : cell_weight) {
    CCDM_CHECK(std::isfinite(w) && w >= 0, "partition_cells: cell weights must be finite and >= 0");
    wmax = std::max(wmax, w);
    wsum += w;
  }
  std::vector<idx_t> vwgt(std::size_t(nc), 1);
  if (wmax > 0) {
    const double scale = std::min(1e6 / wmax, 1.0e9 / wsum);
    for (std::size_t c = 0; c < vwgt.size(); ++c)
      vwgt[c] = std::max<idx_t>(1, idx_t(std::llround(cell_weight[c] * scale)));
  }

  idx_t nvtxs = idx_t(nc), ncon = 1, np = nparts, objval = 0;
  std::vector<idx_t> part(std::size_t(nc), 0);
  idx_t options[METIS_NOPTIONS];
  METIS_SetDefaultOptions(options);
  options[METIS_OPTION_NUMBERING] = 0;
  options[METIS_OPTION_SEED] = 1;
  options[METIS_OPTION_CONTIG] = 1;
  options[METIS_OPTION_UFACTOR] = 20;  // allowed imbalance 1.02
  int rc = METIS_PartGraphKway(&nvtxs, &ncon, xadj.data(), adjncy.data(), vwgt.data(), nullptr, nullptr, &np, nullptr,
                               nullptr, options, &objval, part.data());
  if (rc != METIS_OK) {  // contiguity can fail on awkward weights: retry without it
    options[METIS_OPTION_CONTIG] = 0;
    rc = METIS_PartGraphKway(&nvtxs, &ncon, xadj.data(), adjncy.data(), vwgt.data(), nullptr, nullptr, &np, nullptr,
                             nullptr, options, &objval, part.data());
  }
  if (rc != METIS_OK)
    throw Error(ExitCode::other, "METIS_PartGraphKway failed (status " + std::to_string(rc) + ") partitioning " +
                                     std::to_string(nc) + " cells into " + std::to_string(nparts) + " parts");
  std::vector<int> owner(part.begin(), part.end());
  std::vector<std::int64_t> cells_per_part(std::size_t(nparts), 0);
  for (int p : owner) {
    CCDM_CHECK(p >= 0 && p < nparts, "METIS returned a part number out of range");
    ++cells_per_part[std::size_t(p)];
  }
  if (std::count(cells_per_part.begin(), cells_per_part.end(), 0) > 0) return slab_partition(grid, cell_weight, nparts);
  // Coarse cells (few per part) can defeat METIS's balance: keep slabs if they balance better.
  auto imb = [&](const std::vector<int>& o) {
    const auto pw = part_weights(o, cell_weight, nparts);
    const double mean = wsum / nparts;
    return mean > 0 ? *std::max_element(pw.begin(), pw.end()) / mean : 1.0;
  };
  const double metis_imbalance = imb(owner);
  if (metis_imbalance > 1.1) {
    auto slabs = slab_partition(grid, cell_weight, nparts);
    if (imb(slabs) < metis_imbalance) return slabs;
  }
  return owner;
}

Partition make_partition(const CellGrid& grid, const std::vector<double>& cell_weight, MPI_Comm comm) {
  Partition p;
  p.grid = grid;
  MPI_Comm_rank(comm, &p.rank);
  MPI_Comm_size(comm, &p.size);
  p.owner.assign(std::size_t(grid.count()), 0);
  if (p.size == 1) return p;
  int status = 0;
  std::string message;
  if (p.rank == 0) {
    try {
      p.owner = partition_cells(grid, cell_weight, p.size);
    } catch (const std::exception& e) {
      status = 1;
      message = e.what();
    }
  }
  MPI_Bcast(&status, 1, MPI_INT, 0, comm);
  if (status != 0) {
    int len = int(message.size());
    MPI_Bcast(&len, 1, MPI_INT, 0, comm);
    message.resize(std::size_t(len));
    MPI_Bcast(message.data(), len, MPI_CHAR, 0, comm);
    throw Error(ExitCode::other, "partition: " + message);
  }
  MPI_Bcast(p.owner.data(), int(p.owner.size()), MPI_INT, 0, comm);
  return p;
}

CellGrid make_dem_grid(const Case& c, double cutoff) {
  double dmax = 0;
  for (const auto& s : c.species) dmax = std::max(dmax, s.diameter);
  double width = std::max(cutoff, 2.5 * dmax);
  CCDM_CHECK(width > 0, "make_dem_grid: cutoff or a particle diameter must be positive");
  CellGrid g;
  g.lo = c.domain.lo;
  g.hi = c.domain.hi;
  // Keep the replicated owner table small (<= 2^24 cells): widen cells if needed.
  for (;;) {
    for (int a = 0; a < 3; ++a) g.n[a] = std::max(1, int(std::floor((g.hi[a] - g.lo[a]) / width)));
    if (g.count() <= (std::int64_t(1) << 24)) break;
    width *= 1.25;
  }
  return g;
}

std::vector<double> particle_cell_weights(const CellGrid& grid, const ParticleStore& store, double cell_cost,
                                          MPI_Comm comm) {
  std::vector<double> w(std::size_t(grid.count()), 0.0);
  for (std::size_t i = 0; i < store.n_owned; ++i) w[std::size_t(grid.cell_of(store.x[i]))] += 1.0;
  if (!w.empty()) MPI_Allreduce(MPI_IN_PLACE, w.data(), int(w.size()), MPI_DOUBLE, MPI_SUM, comm);
  for (double& x : w) x += cell_cost;
  return w;
}

std::vector<double> redistribute_cells(const std::vector<int>& old_owner, const std::vector<int>& new_owner,
                                       const std::vector<double>& values, int width, MPI_Comm comm) {
  CCDM_CHECK(old_owner.size() == new_owner.size() && width > 0, "redistribute_cells: bad partitions or width");
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  const std::size_t w = std::size_t(width);
  // Every rank knows both owner maps, so each sends its old cells to their new owners in
  // ascending cell order and each receiver reads them back in the same order: no ids travel.
  std::vector<int> send_n(std::size_t(size), 0), recv_n(std::size_t(size), 0);
  std::size_t n_old = 0;
  for (std::size_t g = 0; g < old_owner.size(); ++g) {
    if (old_owner[g] == rank) {
      ++n_old;
      send_n[std::size_t(new_owner[g])] += width;
    }
    if (new_owner[g] == rank) recv_n[std::size_t(old_owner[g])] += width;
  }
  CCDM_CHECK(values.size() == n_old * w, "redistribute_cells: values do not match the old owned cells");
  std::vector<int> send_off(std::size_t(size) + 1, 0), recv_off(std::size_t(size) + 1, 0);
  for (int r = 0; r < size; ++r) {
    send_off[std::size_t(r) + 1] = send_off[std::size_t(r)] + send_n[std::size_t(r)];
    recv_off[std::size_t(r) + 1] = recv_off[std::size_t(r)] + recv_n[std::size_t(r)];
  }
  std::vector<double> send(values.size()), recv(std::size_t(recv_off.back()));
  {
    std::vector<int> pos(send_off.begin(), send_off.end() - 1);
    std::size_t k = 0;
    for (std::size_t g = 0; g < old_owner.size(); ++g) {
      if (old_owner[g] != rank) continue;
      int& at = pos[std::size_t(new_owner[g])];
      std::copy_n(values.begin() + std::ptrdiff_t(k * w), w, send.begin() + at);
      at += width;
      ++k;
    }
  }
  MPI_Alltoallv(send.data(), send_n.data(), send_off.data(), MPI_DOUBLE, recv.data(), recv_n.data(), recv_off.data(),
                MPI_DOUBLE, comm);
  std::vector<double> out;
  out.reserve(recv.size());
  std::vector<int> pos(recv_off.begin(), recv_off.end() - 1);
  for (std::size_t g = 0; g < new_owner.size(); ++g) {
    if (new_owner[g] != rank) continue;
    int& at = pos[std::size_t(old_owner[g])];
    out.insert(out.end(), recv.begin() + at, recv.begin() + at + width);
    at += width;
  }
  return out;
}

double imbalance(double local_work, MPI_Comm comm) {
  int size = 1;
  MPI_Comm_size(comm, &size);
  double mx = 0, sm = 0;
  MPI_Allreduce(&local_work, &mx, 1, MPI_DOUBLE, MPI_MAX, comm);
  MPI_Allreduce(&local_work, &sm, 1, MPI_DOUBLE, MPI_SUM, comm);
  const double mean = sm / size;
  return mean > 0 ? mx / mean : 1.0;
}

}  // namespace ccdm::parallel
