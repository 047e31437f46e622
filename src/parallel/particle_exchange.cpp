// ParticleExchange (see particle_exchange.hpp): migration with contact history, ghost build
// with periodic images, neighbour-only persistent forward exchange.
#include "ccdm/parallel/particle_exchange.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <type_traits>
#include <unordered_map>

#include "ccdm/core/error.hpp"
#include "ccdm/parallel/partitioner.hpp"

namespace ccdm::parallel {

namespace {

constexpr int tag_count = 7101;
constexpr int tag_ghost = 7102;
constexpr int tag_forward = 7103;
constexpr int tag_migrate = 7104;
constexpr int tag_history = 7105;
constexpr int tag_reverse = 7106;

bool finite(const Vec3& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z); }

bool mpi_alive() {
  int fin = 0;
  MPI_Finalized(&fin);
  return fin == 0;
}

int floor_div(int u, int n) { return u >= 0 ? u / n : -((-u + n - 1) / n); }

// Field-major packing of the `role` fields of particles idx[k] (the position gets shift[k]).
// One memcpy per element; a field's block is contiguous so unpacking is one memcpy per field.
void pack_fields(ParticleStore& s, unsigned role, const std::vector<std::uint32_t>& idx, const std::vector<Vec3>& shift,
                 char* out) {
  const std::size_t n = idx.size();
  s.for_each_field([&](const char*, auto& vec, unsigned r) {
    if (!(r & role)) return;
    using T = typename std::remove_reference_t<decltype(vec)>::value_type;
    if constexpr (std::is_same_v<T, Vec3>) {
      if (static_cast<const void*>(&vec) == static_cast<const void*>(&s.x)) {
        for (std::size_t k = 0; k < n; ++k) {
          const Vec3 p = vec[idx[k]] + shift[k];
          std::memcpy(out + k * sizeof(T), &p, sizeof(T));
        }
        out += n * sizeof(T);
        return;
      }
    }
    for (std::size_t k = 0; k < n; ++k) std::memcpy(out + k * sizeof(T), &vec[idx[k]], sizeof(T));
    out += n * sizeof(T);
  });
}

void unpack_fields(ParticleStore& s, unsigned role, std::size_t first, std::size_t n, const char* in) {
  s.for_each_field([&](const char*, auto& vec, unsigned r) {
    if (!(r & role)) return;
    using T = typename std::remove_reference_t<decltype(vec)>::value_type;
    if (n > 0) std::memcpy(static_cast<void*>(&vec[first]), in, n * sizeof(T));
    in += n * sizeof(T);
  });
}

// A contact-history entry in flight, tagged with whether it comes from the old owner of id_lo.
struct RoutedEntry {
  std::int64_t id_lo;
  std::int64_t id_hi;
  double dt[3];
  std::int64_t from_lo;
};

int checked_int(std::size_t bytes) {
  CCDM_CHECK(bytes < std::size_t(1) << 31, "particle exchange: message larger than 2 GiB");
  return int(bytes);
}

}  // namespace

ParticleExchange::ParticleExchange(Partition partition, const Vec3& domain_lo, const Vec3& domain_hi,
                                   std::array<bool, 3> periodic, MPI_Comm comm)
    : part_(std::move(partition)), lo_(domain_lo), hi_(domain_hi), len_(domain_hi - domain_lo), periodic_(periodic) {
  MPI_Comm_dup(comm, &comm_);
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
  set_partition(std::move(part_));
}

ParticleExchange::~ParticleExchange() {
  if (!mpi_alive()) return;
  free_requests();
  if (comm_ != MPI_COMM_NULL) MPI_Comm_free(&comm_);
}

void ParticleExchange::set_partition(Partition partition) {
  invalidate();
  part_ = std::move(partition);
  part_.rank = rank_;
  part_.size = size_;
  CCDM_CHECK(std::int64_t(part_.owner.size()) == part_.grid.count(), "partition: one owner per cell expected");
  for (int o : part_.owner) CCDM_CHECK(o >= 0 && o < size_, "partition: owner rank out of range");
  for (int a = 0; a < 3; ++a) {
    CCDM_CHECK(len_[a] > 0, "particle exchange: empty domain");
    if (periodic_[a])
      CCDM_CHECK(std::abs(part_.grid.lo[a] - lo_[a]) <= 1e-12 * len_[a] &&
                     std::abs(part_.grid.hi[a] - hi_[a]) <= 1e-12 * len_[a],
                 "particle exchange: the partition grid must span the domain along periodic axes");
  }
  window_cutoff_ = -1;
  boundary_cell_.clear();
  nbrs_.clear();
}

void ParticleExchange::free_requests() {
  for (auto* v : {&fwd_requests_, &rev_requests_}) {
    for (auto& r : *v)
      if (r != MPI_REQUEST_NULL) MPI_Request_free(&r);
    v->clear();
  }
}

void ParticleExchange::invalidate() {
  free_requests();
  ghosts_valid_ = false;
  send_.clear();
  recv_.clear();
  self_send_ = {};
  self_recv_ = {};
}

int ParticleExchange::ghost_source(std::size_t g) const {
  if (g >= self_recv_.first && g < self_recv_.first + self_recv_.count) return rank_;
  for (const auto& l : recv_)
    if (g >= l.first && g < l.first + l.count) return l.rank;
  return -1;
}

// Cell window of the cutoff: m_[a] cells each side; per owned cell, whether a particle in it
// can need a ghost (a window cell owned by another rank, or a periodic image); neighbour
// ranks. Symmetric by construction (integer cell offsets), so both sides of a link agree.
void ParticleExchange::prepare_window(double cutoff) {
  if (cutoff == window_cutoff_ && !boundary_cell_.empty()) return;
  CCDM_CHECK(std::isfinite(cutoff) && cutoff >= 0, "build_ghosts: cutoff must be finite and >= 0");
  const CellGrid& g = part_.grid;
  const Vec3 h = g.spacing();
  double scale = 0;
  for (int a = 0; a < 3; ++a) scale = std::max(scale, std::abs(lo_[a]) + std::abs(hi_[a]) + len_[a]);
  // A little margin so that round-off never loses a pair at exactly the cutoff.
  cutoff_eff_ = cutoff + 1e-10 * scale;
  for (int a = 0; a < 3; ++a) {
    const double m = std::ceil(cutoff_eff_ / h[a]);
    CCDM_CHECK(m < 1000, "build_ghosts: cutoff spans more than 1000 partition cells");
    m_[a] = int(m);
    if (!periodic_[a]) m_[a] = std::min(m_[a], g.n[a] - 1);
  }
  boundary_cell_.assign(std::size_t(g.count()), 0);
  std::vector<char> is_nbr(std::size_t(size_), 0);
  for (std::int64_t c = 0; c < g.count(); ++c) {
    if (part_.owner[std::size_t(c)] != rank_) continue;
    const auto ijk = g.ijk(c);
    bool bnd = false;
    for (int dw = -m_[2]; dw <= m_[2]; ++dw) {
      const int w = ijk[2] + dw;
      if (!periodic_[2] && (w < 0 || w >= g.n[2])) continue;
      const int kw = floor_div(w, g.n[2]);
      for (int dv = -m_[1]; dv <= m_[1]; ++dv) {
        const int v = ijk[1] + dv;
        if (!periodic_[1] && (v < 0 || v >= g.n[1])) continue;
        const int kv = floor_div(v, g.n[1]);
        for (int du = -m_[0]; du <= m_[0]; ++du) {
          const int u = ijk[0] + du;
          if (!periodic_[0] && (u < 0 || u >= g.n[0])) continue;
          const int ku = floor_div(u, g.n[0]);
          const int r = part_.owner[std::size_t(g.index(u - ku * g.n[0], v - kv * g.n[1], w - kw * g.n[2]))];
          if (r != rank_) {
            bnd = true;
            is_nbr[std::size_t(r)] = 1;
          } else if (ku != 0 || kv != 0 || kw != 0) {
            bnd = true;
          }
        }
      }
    }
    boundary_cell_[std::size_t(c)] = bnd ? 1 : 0;
  }
  nbrs_.clear();
  for (int r = 0; r < size_; ++r)
    if (is_nbr[std::size_t(r)]) nbrs_.push_back(r);
  window_cutoff_ = cutoff;
}

void ParticleExchange::build_ghosts(ParticleStore& s, double cutoff) {
  invalidate();
  s.clear_ghosts();
  prepare_window(cutoff);
  const CellGrid& g = part_.grid;
  const Vec3 h = g.spacing();
  const std::size_t nn = nbrs_.size();
  std::vector<int> link_of(std::size_t(size_), -1);
  send_.assign(nn, {});
  for (std::size_t k = 0; k < nn; ++k) {
    link_of[std::size_t(nbrs_[k])] = int(k);
    send_[k].rank = nbrs_[k];
  }
  self_send_.rank = rank_;

  // Send lists: for each owned particle near the boundary, every (rank, image) owning a cell
  // met by the box [x - cutoff, x + cutoff] in unwrapped cell coordinates.
  struct Target {
    int rank;
    std::array<int, 3> k;
    bool operator<(const Target& o) const { return rank != o.rank ? rank < o.rank : k < o.k; }
    bool operator==(const Target& o) const { return rank == o.rank && k == o.k; }
  };
  std::vector<Target> targets;
  std::int64_t misplaced = -1;  // a particle outside this rank's cells (collective error below)
  for (std::size_t i = 0; i < s.n_owned; ++i) {
    const Vec3& x = s.x[i];
    if (!finite(x)) continue;  // left to the health check
    const auto ic = g.ijk_of(x);
    const std::int64_t c = g.index(ic[0], ic[1], ic[2]);
    if (part_.owner[std::size_t(c)] != rank_) {
      misplaced = s.id[i];
      continue;
    }
    if (!boundary_cell_[std::size_t(c)]) continue;
    std::array<int, 3> u0{}, u1{};
    for (int a = 0; a < 3; ++a) {
      const double lo_lim = ic[a] - m_[a], hi_lim = ic[a] + m_[a];
      u0[a] = int(std::clamp(std::floor((x[a] - cutoff_eff_ - g.lo[a]) / h[a]), lo_lim, hi_lim));
      u1[a] = int(std::clamp(std::floor((x[a] + cutoff_eff_ - g.lo[a]) / h[a]), lo_lim, hi_lim));
      if (!periodic_[a]) {
        u0[a] = std::max(u0[a], 0);
        u1[a] = std::min(u1[a], g.n[a] - 1);
      }
    }
    targets.clear();
    for (int w = u0[2]; w <= u1[2]; ++w) {
      const int kw = floor_div(w, g.n[2]);
      for (int v = u0[1]; v <= u1[1]; ++v) {
        const int kv = floor_div(v, g.n[1]);
        for (int u = u0[0]; u <= u1[0]; ++u) {
          const int ku = floor_div(u, g.n[0]);
          const int r = part_.owner[std::size_t(g.index(u - ku * g.n[0], v - kv * g.n[1], w - kw * g.n[2]))];
          if (r == rank_ && ku == 0 && kv == 0 && kw == 0) continue;
          targets.push_back({r, {ku, kv, kw}});
        }
      }
    }
    std::sort(targets.begin(), targets.end());
    targets.erase(std::unique(targets.begin(), targets.end()), targets.end());
    for (const auto& t : targets) {
      // A particle seen in unwrapped cell u = wrapped + k n sits at x - k L on the owner of the
      // wrapped cell.
      Vec3 shift;
      for (int a = 0; a < 3; ++a) shift[a] = t.k[a] == 0 ? 0.0 : -double(t.k[a]) * len_[a];
      SendLink& l = t.rank == rank_ ? self_send_ : send_[std::size_t(link_of[std::size_t(t.rank)])];
      l.idx.push_back(std::uint32_t(i));
      l.shift.push_back(shift);
    }
  }

  {
    std::int64_t worst = -1;
    MPI_Allreduce(&misplaced, &worst, 1, MPI_INT64_T, MPI_MAX, comm_);
    if (worst >= 0) {
      invalidate();
      throw Error(ExitCode::other, "build_ghosts: owned particle " + std::to_string(worst) +
                                       " lies outside its rank's cells (call migrate before build_ghosts)");
    }
  }

  // Counts with every neighbour (the neighbour relation is symmetric).
  std::vector<std::uint64_t> send_count(nn), recv_count(nn);
  std::vector<MPI_Request> reqs(2 * nn, MPI_REQUEST_NULL);
  for (std::size_t k = 0; k < nn; ++k) MPI_Irecv(&recv_count[k], 1, MPI_UINT64_T, nbrs_[k], tag_count, comm_, &reqs[k]);
  for (std::size_t k = 0; k < nn; ++k) {
    send_count[k] = send_[k].idx.size();
    MPI_Isend(&send_count[k], 1, MPI_UINT64_T, nbrs_[k], tag_count, comm_, &reqs[nn + k]);
  }
  MPI_Waitall(int(reqs.size()), reqs.data(), MPI_STATUSES_IGNORE);
  stats_.messages_sent += nn;
  stats_.bytes_sent += nn * sizeof(std::uint64_t);
  stats_.ghost_bytes += nn * sizeof(std::uint64_t);

  // Ghost slots in increasing source rank order (this rank's own periodic images included).
  std::size_t off = 0;
  bool self_placed = false;
  auto place_self = [&] {
    self_recv_.rank = rank_;
    self_recv_.first = off;
    self_recv_.count = self_send_.idx.size();
    off += self_recv_.count;
    self_placed = true;
  };
  for (std::size_t k = 0; k < nn; ++k) {
    if (!self_placed && nbrs_[k] > rank_) place_self();
    if (recv_count[k] == 0) continue;
    RecvLink l;
    l.rank = nbrs_[k];
    l.first = off;
    l.count = std::size_t(recv_count[k]);
    off += l.count;
    recv_.push_back(std::move(l));
  }
  if (!self_placed) place_self();
  send_.erase(std::remove_if(send_.begin(), send_.end(), [](const SendLink& l) { return l.idx.empty(); }), send_.end());

  const std::size_t n_owned = s.n_owned;
  s.resize(n_owned + off);

  // Ghost data (field_ghost, field-major).
  const std::size_t gbpp = s.bytes_per_particle(field_ghost);
  std::vector<std::vector<char>> rbuf(recv_.size()), sbuf(send_.size());
  reqs.assign(recv_.size() + send_.size(), MPI_REQUEST_NULL);
  for (std::size_t k = 0; k < recv_.size(); ++k) {
    rbuf[k].resize(recv_[k].count * gbpp);
    MPI_Irecv(rbuf[k].data(), checked_int(rbuf[k].size()), MPI_BYTE, recv_[k].rank, tag_ghost, comm_, &reqs[k]);
  }
  for (std::size_t k = 0; k < send_.size(); ++k) {
    sbuf[k].resize(send_[k].idx.size() * gbpp);
    pack_fields(s, field_ghost, send_[k].idx, send_[k].shift, sbuf[k].data());
    MPI_Isend(sbuf[k].data(), checked_int(sbuf[k].size()), MPI_BYTE, send_[k].rank, tag_ghost, comm_,
              &reqs[recv_.size() + k]);
    stats_.messages_sent += 1;
    stats_.bytes_sent += sbuf[k].size();
    stats_.ghost_bytes += sbuf[k].size();
  }
  {
    std::vector<char> self_buf(self_send_.idx.size() * gbpp);
    pack_fields(s, field_ghost, self_send_.idx, self_send_.shift, self_buf.data());
    unpack_fields(s, field_ghost, n_owned + self_recv_.first, self_recv_.count, self_buf.data());
  }
  MPI_Waitall(int(reqs.size()), reqs.data(), MPI_STATUSES_IGNORE);
  for (std::size_t k = 0; k < recv_.size(); ++k)
    unpack_fields(s, field_ghost, n_owned + recv_[k].first, recv_[k].count, rbuf[k].data());

  // Persistent forward requests (receives first, then sends) and reverse requests (the same
  // buffers, opposite direction: ghost force and torque back to the owner).
  const std::size_t fbpp = std::max(s.bytes_per_particle(field_forward), 2 * sizeof(Vec3));
  fwd_requests_.assign(recv_.size() + send_.size(), MPI_REQUEST_NULL);
  for (std::size_t k = 0; k < recv_.size(); ++k) {
    recv_[k].buf.resize(recv_[k].count * fbpp);
    MPI_Recv_init(recv_[k].buf.data(), checked_int(recv_[k].buf.size()), MPI_BYTE, recv_[k].rank, tag_forward, comm_,
                  &fwd_requests_[k]);
  }
  for (std::size_t k = 0; k < send_.size(); ++k) {
    send_[k].buf.resize(send_[k].idx.size() * fbpp);
    MPI_Send_init(send_[k].buf.data(), checked_int(send_[k].buf.size()), MPI_BYTE, send_[k].rank, tag_forward, comm_,
                  &fwd_requests_[recv_.size() + k]);
  }
  self_send_.buf.resize(self_send_.idx.size() * fbpp);
  rev_requests_.assign(send_.size() + recv_.size(), MPI_REQUEST_NULL);
  for (std::size_t k = 0; k < send_.size(); ++k)
    MPI_Recv_init(send_[k].buf.data(), checked_int(send_[k].idx.size() * 2 * sizeof(Vec3)), MPI_BYTE, send_[k].rank,
                  tag_reverse, comm_, &rev_requests_[k]);
  for (std::size_t k = 0; k < recv_.size(); ++k)
    MPI_Send_init(recv_[k].buf.data(), checked_int(recv_[k].count * 2 * sizeof(Vec3)), MPI_BYTE, recv_[k].rank,
                  tag_reverse, comm_, &rev_requests_[send_.size() + k]);

  n_owned_at_build_ = n_owned;
  n_ghost_at_build_ = off;
  ghosts_valid_ = true;
  stats_.ghosts_last_build = off;
  stats_.n_build += 1;
}

void ParticleExchange::forward(ParticleStore& s) {
  CCDM_CHECK(ghosts_valid_, "forward: no ghosts (call build_ghosts after migrate)");
  CCDM_CHECK(s.n_owned == n_owned_at_build_ && s.size() == n_owned_at_build_ + n_ghost_at_build_,
             "forward: the particle store changed since build_ghosts");
  const int nr = int(recv_.size()), ns = int(send_.size());
  if (nr > 0) MPI_Startall(nr, fwd_requests_.data());
  for (auto& l : send_) {
    pack_fields(s, field_forward, l.idx, l.shift, l.buf.data());
    stats_.bytes_sent += l.buf.size();
    stats_.forward_bytes += l.buf.size();
  }
  stats_.messages_sent += std::uint64_t(ns);
  if (ns > 0) MPI_Startall(ns, fwd_requests_.data() + nr);
  pack_fields(s, field_forward, self_send_.idx, self_send_.shift, self_send_.buf.data());
  unpack_fields(s, field_forward, s.n_owned + self_recv_.first, self_recv_.count, self_send_.buf.data());
  if (nr + ns > 0) MPI_Waitall(nr + ns, fwd_requests_.data(), MPI_STATUSES_IGNORE);
  for (const auto& l : recv_) unpack_fields(s, field_forward, s.n_owned + l.first, l.count, l.buf.data());
  stats_.n_forward += 1;
}

void ParticleExchange::reverse_forces(ParticleStore& s) {
  CCDM_CHECK(ghosts_valid_, "reverse_forces: no ghosts (call build_ghosts after migrate)");
  CCDM_CHECK(s.n_owned == n_owned_at_build_ && s.size() == n_owned_at_build_ + n_ghost_at_build_,
             "reverse_forces: the particle store changed since build_ghosts");
  const std::size_t n_owned = s.n_owned;
  const int nr = int(send_.size()), ns = int(recv_.size());
  if (nr > 0) MPI_Startall(nr, rev_requests_.data());
  for (auto& l : recv_) {
    const std::size_t b = l.count * sizeof(Vec3);
    if (l.count == 0) continue;
    std::memcpy(l.buf.data(), &s.f[n_owned + l.first], b);
    std::memcpy(l.buf.data() + b, &s.torque[n_owned + l.first], b);
    stats_.bytes_sent += 2 * b;
    stats_.reverse_bytes += 2 * b;
  }
  stats_.messages_sent += std::uint64_t(ns);
  if (ns > 0) MPI_Startall(ns, rev_requests_.data() + nr);
  if (nr + ns > 0) MPI_Waitall(nr + ns, rev_requests_.data(), MPI_STATUSES_IGNORE);
  // Sum in increasing source rank order (this rank's periodic images at its place).
  auto add_self = [&] {
    for (std::size_t k = 0; k < self_send_.idx.size(); ++k) {
      const std::size_t i = self_send_.idx[k], gs = n_owned + self_recv_.first + k;
      s.f[i] += s.f[gs];
      s.torque[i] += s.torque[gs];
    }
  };
  bool self_done = false;
  for (const auto& l : send_) {
    if (!self_done && l.rank > rank_) {
      add_self();
      self_done = true;
    }
    const std::size_t n = l.idx.size();
    for (std::size_t k = 0; k < n; ++k) {
      Vec3 f, t;
      std::memcpy(&f, l.buf.data() + k * sizeof(Vec3), sizeof(Vec3));
      std::memcpy(&t, l.buf.data() + (n + k) * sizeof(Vec3), sizeof(Vec3));
      s.f[l.idx[k]] += f;
      s.torque[l.idx[k]] += t;
    }
  }
  if (!self_done) add_self();
}

void ParticleExchange::migrate(ParticleStore& s, std::vector<ContactHistoryEntry>& history) {
  invalidate();
  s.clear_ghosts();
  const std::size_t n = s.n_owned;
  // Wrap into the box along periodic axes (particles inside are left bit-identical).
  for (int a = 0; a < 3; ++a) {
    if (!periodic_[a]) continue;
    const double lo = lo_[a], hi = hi_[a], len = len_[a];
    for (std::size_t i = 0; i < n; ++i) {
      double& xa = s.x[i][a];
      if (xa >= lo && xa < hi) continue;
      xa -= len * std::floor((xa - lo) / len);
      if (xa >= hi || xa < lo) xa = lo;  // round-off at the seam: hi is the same point as lo
    }
  }

  // Destinations and particle buffers (particle-major, field_state).
  const std::size_t bpp = s.bytes_per_particle(field_state);
  std::vector<int> dest(n);
  std::vector<int> counts(2 * std::size_t(size_), 0);
  std::vector<std::vector<char>> pout(static_cast<std::size_t>(size_));
  std::vector<std::size_t> stay;
  stay.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    // A non-finite position stays where it is, for the health check to report.
    const int d = finite(s.x[i]) ? part_.owner_of_point(s.x[i]) : rank_;
    dest[i] = d;
    if (d == rank_) {
      stay.push_back(i);
    } else {
      counts[2 * std::size_t(d)] += 1;
      s.pack(i, field_state, pout[std::size_t(d)]);
    }
  }

  // Contact history: each entry goes to the new owner of every id this rank owned.
  std::vector<RoutedEntry> kept;
  std::vector<std::vector<RoutedEntry>> hout(static_cast<std::size_t>(size_));
  if (!history.empty()) {
    std::unordered_map<std::int64_t, int> where;
    where.reserve(2 * n + 1);
    for (std::size_t i = 0; i < n; ++i) where.emplace(s.id[i], dest[i]);
    auto route = [&](int d, const ContactHistoryEntry& e, bool from_lo) {
      RoutedEntry r{e.id_lo, e.id_hi, {e.delta_t.x, e.delta_t.y, e.delta_t.z}, from_lo ? 1 : 0};
      if (d == rank_)
        kept.push_back(r);
      else
        hout[std::size_t(d)].push_back(r);
    };
    for (const auto& e : history) {
      const auto il = where.find(e.id_lo);
      const auto ih = where.find(e.id_hi);
      if (il != where.end()) route(il->second, e, true);
      if (ih != where.end() && (il == where.end() || ih->second != il->second)) route(ih->second, e, false);
    }
    for (int d = 0; d < size_; ++d) counts[2 * std::size_t(d) + 1] = int(hout[std::size_t(d)].size());
  }

  std::vector<int> rcounts(2 * std::size_t(size_), 0);
  MPI_Alltoall(counts.data(), 2, MPI_INT, rcounts.data(), 2, MPI_INT, comm_);

  std::vector<MPI_Request> reqs;
  std::vector<std::vector<char>> pin(static_cast<std::size_t>(size_));
  std::vector<std::vector<RoutedEntry>> hin(static_cast<std::size_t>(size_));
  for (int r = 0; r < size_; ++r) {
    const auto ur = std::size_t(r);
    if (rcounts[2 * ur] > 0) {
      pin[ur].resize(std::size_t(rcounts[2 * ur]) * bpp);
      reqs.emplace_back();
      MPI_Irecv(pin[ur].data(), checked_int(pin[ur].size()), MPI_BYTE, r, tag_migrate, comm_, &reqs.back());
    }
    if (rcounts[2 * ur + 1] > 0) {
      hin[ur].resize(std::size_t(rcounts[2 * ur + 1]));
      reqs.emplace_back();
      MPI_Irecv(hin[ur].data(), checked_int(hin[ur].size() * sizeof(RoutedEntry)), MPI_BYTE, r, tag_history, comm_,
                &reqs.back());
    }
  }
  std::uint64_t sent_particles = 0;
  for (int r = 0; r < size_; ++r) {
    const auto ur = std::size_t(r);
    if (!pout[ur].empty()) {
      reqs.emplace_back();
      MPI_Isend(pout[ur].data(), checked_int(pout[ur].size()), MPI_BYTE, r, tag_migrate, comm_, &reqs.back());
      stats_.messages_sent += 1;
      stats_.bytes_sent += pout[ur].size();
      stats_.migrate_bytes += pout[ur].size();
      sent_particles += std::uint64_t(counts[2 * ur]);
    }
    if (!hout[ur].empty()) {
      const std::size_t b = hout[ur].size() * sizeof(RoutedEntry);
      reqs.emplace_back();
      MPI_Isend(hout[ur].data(), checked_int(b), MPI_BYTE, r, tag_history, comm_, &reqs.back());
      stats_.messages_sent += 1;
      stats_.bytes_sent += b;
      stats_.migrate_bytes += b;
    }
  }

  // Compact the staying particles (in order) while messages are in flight.
  s.for_each_field([&](const char*, auto& vec, unsigned) {
    for (std::size_t k = 0; k < stay.size(); ++k)
      if (stay[k] != k) vec[k] = vec[stay[k]];
  });
  if (!reqs.empty()) MPI_Waitall(int(reqs.size()), reqs.data(), MPI_STATUSES_IGNORE);

  std::size_t n_recv = 0;
  for (int r = 0; r < size_; ++r) n_recv += std::size_t(rcounts[2 * std::size_t(r)]);
  const std::size_t n_stay = stay.size();
  s.resize(n_stay + n_recv);
  std::size_t slot = n_stay;
  for (int r = 0; r < size_; ++r) {
    const auto& buf = pin[std::size_t(r)];
    std::size_t pos = 0;
    for (int k = 0; k < rcounts[2 * std::size_t(r)]; ++k) s.unpack(slot++, field_state, buf.data(), pos);
  }
  s.n_owned = n_stay + n_recv;

  // History: kept + received, sorted, one entry per pair (old owner of id_lo wins).
  {
    for (const auto& v : hin) kept.insert(kept.end(), v.begin(), v.end());
    std::sort(kept.begin(), kept.end(), [](const RoutedEntry& a, const RoutedEntry& b) {
      if (a.id_lo != b.id_lo) return a.id_lo < b.id_lo;
      if (a.id_hi != b.id_hi) return a.id_hi < b.id_hi;
      return a.from_lo > b.from_lo;
    });
    history.clear();
    for (std::size_t k = 0; k < kept.size(); ++k) {
      if (k > 0 && kept[k].id_lo == kept[k - 1].id_lo && kept[k].id_hi == kept[k - 1].id_hi) continue;
      history.push_back({kept[k].id_lo, kept[k].id_hi, Vec3{kept[k].dt[0], kept[k].dt[1], kept[k].dt[2]}});
    }
  }
  stats_.particles_migrated += sent_particles;
  stats_.n_migrate += 1;
}

const Partition& repartition(ParticleExchange& ex, ParticleStore& store, std::vector<ContactHistoryEntry>& history,
                             const std::vector<double>& cell_weight) {
  ex.set_partition(make_partition(ex.partition().grid, cell_weight, ex.comm()));
  ex.migrate(store, history);
  return ex.partition();
}

}  // namespace ccdm::parallel
