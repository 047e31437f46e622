// ParticleExchange: the particle side of the parallel layer. Ownership follows the Partition
// (a rank owns the particles whose centres lie in its cells). At neighbour-list rebuilds:
// migrate() moves particles (field_state fields) and their contact history to their owners,
// build_ghosts() sends ghost copies (field_ghost fields, periodic images shifted) to every rank
// owning a cell within the cutoff. Between rebuilds forward() refreshes the field_forward
// fields of the ghosts with persistent non-blocking messages to neighbour ranks only.
// The DEM kernels never call MPI; they see owned particles then ghosts in one ParticleStore.
//
// Sequence per neighbour-list rebuild and per step:
//   ex.migrate(store, history);        // owners + history; ghosts dropped
//   (optionally reorder owned particles here, e.g. sort by bin)
//   ex.build_ghosts(store, cutoff);    // ghosts appended; send lists remembered
//   each step until the next rebuild:  ex.forward(store);  [ex.reverse_forces(store) for half lists]
// Owned particles must not be reordered and ghosts not touched between build_ghosts and the
// last forward. Repartition: repartition(ex, store, history, weights), then build_ghosts.
// Known limit: with a periodic length below 2 * cutoff one pair (or a particle and itself) can
// meet through several images; each image is its own ghost, but their contact-history keys
// (id_lo, id_hi) coincide, which the DEM history must handle.
#pragma once
#include <mpi.h>

#include <array>
#include <cstdint>
#include <vector>

#include "ccdm/dem/contact_history_entry.hpp"
#include "ccdm/parallel/partition.hpp"
#include "ccdm/particles/particle_store.hpp"

namespace ccdm::parallel {

// Cumulative communication counters of one ParticleExchange (for run.json; the caller times).
struct ExchangeStats {
  std::uint64_t bytes_sent = 0;  // all messages below (self copies not counted)
  std::uint64_t messages_sent = 0;
  std::uint64_t migrate_bytes = 0;       // particles + contact history
  std::uint64_t ghost_bytes = 0;         // build_ghosts
  std::uint64_t forward_bytes = 0;       // forward
  std::uint64_t reverse_bytes = 0;       // reverse_forces
  std::uint64_t particles_migrated = 0;  // particles this rank sent away
  std::uint64_t ghosts_last_build = 0;   // ghosts received at the last build (incl. self images)
  std::uint64_t n_migrate = 0, n_build = 0, n_forward = 0;
};

class ParticleExchange {
 public:
  // Collective (duplicates comm). periodic[a]: axis a is periodic with length hi[a] - lo[a];
  // the partition grid must then span [lo[a], hi[a]].
  ParticleExchange(Partition partition, const Vec3& domain_lo, const Vec3& domain_hi, std::array<bool, 3> periodic,
                   MPI_Comm comm);
  ~ParticleExchange();
  ParticleExchange(const ParticleExchange&) = delete;
  ParticleExchange& operator=(const ParticleExchange&) = delete;

  // Collective. Drops ghosts, wraps owned positions into the box along periodic axes, sends
  // every owned particle to the owner of its cell (all field_state fields, bit-exact). Staying
  // particles keep their order; received ones are appended in increasing source rank order.
  // Contact history: on input each rank holds (at least) the entries whose id_lo or id_hi it
  // owns; on output it holds exactly the entries whose id_lo or id_hi it owns after migration,
  // sorted by (id_lo, id_hi), no duplicates (the copy from the old owner of id_lo wins).
  void migrate(ParticleStore& store, std::vector<ContactHistoryEntry>& history);

  // Collective. Call right after migrate (owned particles must lie in owned cells, else
  // ccdm::Error on all ranks; non-finite positions are skipped). Appends a
  // ghost (field_ghost fields) for every (particle, periodic shift) whose shifted position's
  // box [x - cutoff, x + cutoff] meets a cell of this rank, excluding the unshifted owned
  // particles; ghosts are ordered by source rank, then source order. n_owned is unchanged.
  void build_ghosts(ParticleStore& store, double cutoff);

  // Collective over neighbours. Refreshes field_forward fields (position with the same shift,
  // velocity, angular velocity) of the ghosts of the last build_ghosts. Neighbour-only,
  // persistent requests, O(ghosts).
  void forward(ParticleStore& store);

  // Collective over neighbours, for half neighbour lists. Adds the force `f` and torque of every
  // ghost of the last build_ghosts to its owned particle (periodic images included), summed in
  // increasing source rank order (deterministic). Ghost values are left as they are.
  void reverse_forces(ParticleStore& store);

  // Replace the partition (same comm). Invalidates the ghosts; call migrate next.
  void set_partition(Partition partition);

  const Partition& partition() const { return part_; }
  // Ranks (other than this one) owning a cell within the last build_ghosts cutoff of a cell of
  // this rank, ascending; forward() talks only to these.
  const std::vector<int>& neighbour_ranks() const { return nbrs_; }
  // Rank that owns the ghost in slot n_owned + g (g < n_ghost), from the last build.
  int ghost_source(std::size_t g) const;
  const ExchangeStats& stats() const { return stats_; }
  void reset_stats() { stats_ = {}; }
  MPI_Comm comm() const { return comm_; }

 private:
  struct SendLink {
    int rank = 0;
    std::vector<std::uint32_t> idx;  // owned particle index
    std::vector<Vec3> shift;         // added to the position
    std::vector<char> buf;           // persistent forward buffer
  };
  struct RecvLink {
    int rank = 0;
    std::size_t first = 0;  // ghost slot offset from n_owned
    std::size_t count = 0;
    std::vector<char> buf;
  };

  void prepare_window(double cutoff);
  void free_requests();
  void invalidate();

  Partition part_;
  Vec3 lo_, hi_, len_;
  std::array<bool, 3> periodic_{};
  MPI_Comm comm_ = MPI_COMM_NULL;
  int rank_ = 0, size_ = 1;

  // Cell window for the current cutoff (recomputed when the cutoff or partition changes).
  double window_cutoff_ = -1;
  double cutoff_eff_ = 0;
  std::array<int, 3> m_{0, 0, 0};    // neighbour cells searched per axis
  std::vector<char> boundary_cell_;  // per global cell: needs ghost search (owned cells only)
  std::vector<int> nbrs_;

  // Ghost plan of the last build.
  bool ghosts_valid_ = false;
  std::size_t n_owned_at_build_ = 0, n_ghost_at_build_ = 0;
  std::vector<SendLink> send_;  // neighbours, ascending rank (empty lists kept out)
  std::vector<RecvLink> recv_;
  SendLink self_send_;
  RecvLink self_recv_;
  std::vector<MPI_Request> fwd_requests_;
  std::vector<MPI_Request> rev_requests_;  // reverse_forces: recv from send_, send to recv_

  ExchangeStats stats_;
};

// Collective. New partition from `cell_weight` (see make_partition) on the same grid, then
// migrate. Ghosts are dropped: call build_ghosts next. Returns the new partition.
const Partition& repartition(ParticleExchange& ex, ParticleStore& store, std::vector<ContactHistoryEntry>& history,
                             const std::vector<double>& cell_weight);

}  // namespace ccdm::parallel
