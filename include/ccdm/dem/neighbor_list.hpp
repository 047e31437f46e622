// NeighborList: cell bins + Verlet half list with a skin, and the per-pair tangential
// contact history.
//
// Bins have an edge >= (2 r_max + skin) / 2; a particle's candidates are the particles of the
// bins its box of half-width r_i + r_max + skin overlaps (correct for any size ratio; a small
// sphere among large ones searches a smaller box than a large one). The list holds every
// pair closer than R_i + R_j + skin: owned-owned pairs once (j > i), and owned-ghost pairs
// once from the owned side (ghost-ghost never). Each row is sorted by index, so owned
// neighbours come before ghost ones (split point kept per row). The list stays valid while
// no particle has moved more than skin/2 since the build (needs_rebuild, local; the driver
// reduces it across ranks). Between rebuilds the set and order of particles (owned and ghost)
// must not change; only their positions/velocities may.
//
// History: one Vec3 per listed pair, in canonical orientation (the displacement of the
// particle with the lower id relative to the other), keyed by (id_lo, id_hi) when it
// leaves the list (extract_history) and looked up again by build(). Zero when the pair is
// not touching. Not allocated when the law has no friction.
//
// Rebuild sequence: h = nl.extract_history(); [nl.sort_by_bin(store);] refill ghosts;
// nl.build(store, h).
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "ccdm/core/vec3.hpp"
#include "ccdm/dem/contact_history_entry.hpp"
#include "ccdm/particles/particle_store.hpp"

namespace ccdm::dem {

class NeighborList {
 public:
  explicit NeighborList(double skin = 0.0, bool tangential_history = true)
      : skin_(skin), keep_history_(tangential_history) {}

  double skin() const { return skin_; }
  bool keeps_history() const { return keep_history_; }
  void set_skin(double s) { skin_ = s; }
  void set_keep_history(bool k) { keep_history_ = k; }

  // Build from the current positions (owned + ghosts); history entries of listed pairs are
  // restored from `history` (keys (id_lo, id_hi); unmatched entries are dropped).
  // history_is_extract: `history` is this list's own extract_history() (not a restart's or a
  // rollback's); then, when the store holds the same particles in the same order as at the
  // last build and no ghosts (a serial run between re-sorts), each new row takes its history
  // from the old row by a merge over the sorted neighbour indices instead of a search by id
  // per pair: the same values, since such a pair's old slot is the entry it was extracted from.
  void build(const ParticleStore& s, const std::vector<ContactHistoryEntry>& history = {},
             bool history_is_extract = false);

  // build(s, extract_history(), true) without extracting the histories when the rows match by
  // index (then they are not read): for a caller whose store has not left this rank since the
  // last build (a single-rank run). The same result.
  void rebuild_keep_history(const ParticleStore& s);

  // True when some owned particle moved more than skin/2 since the build, or the number of
  // owned particles changed (local answer; reduce with MPI_LOR across ranks).
  bool needs_rebuild(const ParticleStore& s) const;
  // needs_rebuild in two parts, for a caller that tests the displacements while it moves the
  // particles (dem::integrate_first_half_moved): the particle count part, and the limit on
  // |x - x0|^2 (x0 = build_positions()).
  bool layout_changed(const ParticleStore& s) const {
    return s.n_owned != n_owned_ || s.size() != n_total_ || n_builds_ == 0;
  }
  double rebuild_limit2() const { return 0.25 * skin_ * skin_; }

  // All listed pairs with non-zero history, sorted by (id_lo, id_hi), duplicates removed
  // (a pair seen through two periodic images on one rank is listed twice).
  std::vector<ContactHistoryEntry> extract_history() const;

  // Reorder the OWNED particles by bin (x fastest) for memory locality (store.permute).
  // Invalidates the list: call only right before a rebuild (after extract_history).
  void sort_by_bin(ParticleStore& s) const;

  // ---- access for the force sweep ----
  std::size_t n_rows() const { return n_owned_; }
  std::size_t n_pairs() const { return nbr_.size(); }
  const std::vector<std::uint32_t>& offsets() const { return offsets_; }          // n_rows + 1
  const std::vector<std::uint32_t>& ghost_begin() const { return ghost_begin_; }  // per row
  const std::vector<std::uint32_t>& neighbors() const { return nbr_; }
  std::vector<Vec3>& history() { return hist_; }  // per pair (empty without history)
  const std::vector<Vec3>& history() const { return hist_; }
  std::size_t builds() const { return n_builds_; }
  const std::vector<Vec3>& build_positions() const { return x0_; }  // owned, at the build

  // Wall rows: the owned particles that were within `skin` of an active wall face at the
  // build, each with one bit per such face (bit w = face w of dem::Walls). Only they can
  // touch a wall before the next build (none moves more than skin/2 in between), so the
  // contact sweep visits only them. Filled by the sweep on its first call after a build
  // (the list does not know the walls); `build` is the build it belongs to (0 = none).
  struct WallRows {
    std::size_t build = 0;
    std::array<double, 6> plane{};  // wall positions it was made for
    std::array<bool, 6> active{};
    std::vector<std::uint32_t> row;      // owned particle index, increasing
    std::vector<std::uint8_t> faces;     // face bits per row
    std::vector<std::uint32_t> entries;  // row << 3 | face, one per set bit, in order (lane kernel)
    std::vector<std::uint8_t> touching;  // per entry: touched at the last lane sweep (if touch_valid)
    bool touch_valid = false;
    std::vector<std::uint32_t> work;  // the lane kernel's touching entries of a sweep
  };
  WallRows& wall_rows() { return wall_rows_; }

  // Scratch of the contact sweep's lane kernels (contact_lanes.hpp), kept between sweeps:
  // row_of[k] = the row of pair k for build `build` (0 = none), rs2[k] its squared radius
  // sum, i_lo[k] its orientation; touching[k] != 0 when pair k touched at the last lane
  // sweep, valid only while touch_valid (a build or a scalar sweep clears it): a pair apart
  // now whose flag is 0 already holds a zero history. The rest are per-batch buffers.
  struct LaneScratch {
    std::size_t build = 0;
    bool touch_valid = false;
    std::vector<std::uint32_t> row_of;
    std::vector<double> rs2;         // (r_i + r_j)^2 per pair (radii do not change within a build)
    std::vector<std::uint8_t> i_lo;  // 1 when the row's particle has the lower global id
    std::vector<std::uint8_t> touching;
    std::vector<std::uint32_t> ck, ci, cj;  // touching pairs of a batch: pair, row, neighbour
    std::vector<double> out;                // per-contact results of a batch
  };
  LaneScratch& lane_scratch() { return lane_scratch_; }

 private:
  // The store holds the particles of the last build in the same order, without ghosts.
  bool rows_match(const ParticleStore& s) const;

  double skin_ = 0.0;
  bool keep_history_ = true;
  std::size_t n_owned_ = 0;
  std::size_t n_total_ = 0;
  std::size_t n_builds_ = 0;
  std::vector<std::uint32_t> offsets_, ghost_begin_, nbr_;
  std::vector<Vec3> hist_;
  std::vector<std::int64_t> ids_;  // ids at build time (for extract_history)
  std::vector<Vec3> x0_;           // owned positions at build time
  WallRows wall_rows_;
  LaneScratch lane_scratch_;
  // scratch kept between builds (no reallocation)
  std::vector<std::uint32_t> bin_start_, bin_items_, bin_of_;
  std::vector<std::uint32_t> old_offsets_, old_nbr_;  // the previous build (history by index)
  std::vector<Vec3> old_hist_;
};

}  // namespace ccdm::dem
