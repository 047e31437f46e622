// Checkpoint / restart (checkpoint_NNNNNN.h5): the whole state of a run in one parallel HDF5
// file. Partition-independent: particles and contact history are stored in one global list
// (rank blocks in rank order, each in the rank-local order), gas fields by global cell index,
// so a restart may use another rank count. On the same rank count with the same ownership
// every rank gets back exactly its own particles and history in the same order, and doubles
// are stored as native doubles, so a restart continues bit-identically.
// Every ParticleStore field with role field_state is saved (walked with for_each_field, so a
// new field cannot be forgotten), including wall_history when it is enabled.
// Crash safety: the file is written to `<path>.tmp`, flushed and closed; after a barrier rank 0
// renames it to `<path>` (atomic on POSIX), so `<path>` is always complete or absent.
#pragma once
#include <mpi.h>

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "ccdm/core/cell_grid.hpp"
#include "ccdm/dem/contact_history_entry.hpp"
#include "ccdm/io/snapshot.hpp"
#include "ccdm/particles/particle_store.hpp"

namespace ccdm::io {

// Replicated simulation state (the same on every rank; written by rank 0).
struct SimState {
  int phase_index = 0;
  double time_in_phase = 0;
  double total_time = 0;
  std::int64_t step = 0;
  std::string rng_state;  // e.g. `os << std::mt19937_64`
  double next_timeseries_time = 0;
  double next_snapshot_time = 0;
  double next_checkpoint_time = 0;
  std::string case_yaml;                // the resolved case
  std::vector<int> partition_owner;     // optional: owner rank of every partition cell
  std::map<std::string, double> extra;  // anything else the driver wants back
};

// `<dir>/checkpoint_NNNNNN.h5`.
std::string checkpoint_file_name(const std::string& dir, std::int64_t step);

// Collective. Writes the owned particles [0, n_owned) of `store` (ghosts ignored), the local
// history entries, the gas state fields of the owned cells (global indices `owned_cells`,
// every cell of `grid` owned by exactly one rank; may be empty when there is no gas) and the
// state. Throws ccdm::Error on failure (then `<path>` is unchanged).
void write_checkpoint(const std::string& path, const ParticleStore& store,
                      const std::vector<ContactHistoryEntry>& history, const CellGrid& grid,
                      std::span<const std::int64_t> owned_cells, std::span<const CellField> gas_fields,
                      const SimState& state, MPI_Comm comm);

// One gas field read back, values in the order of the owned_cells passed to read_checkpoint.
struct GasFieldValues {
  std::string name;
  int components = 1;
  std::vector<double> values;  // values[i * components + c] of owned_cells[i]
};

// Which rank owns a particle at position x (the restart partition). Called once per particle
// at read time (not in a time-step loop).
using OwnerFn = std::function<int(const Vec3&)>;

struct CheckpointReadInfo {
  int ranks_written = 0;
  bool same_layout = false;  // each rank read back exactly its own block (bit-identical restart)
  std::int64_t n_particles = 0;
  std::int64_t n_history = 0;             // entries in the file (before dedupe)
  std::array<int, 3> gas_cells{0, 0, 0};  // the grid the gas fields were written on (nx, ny, nz):
                                          // compare with this run's grid before using them
};

// Collective. `store` must be set up as for the run (has_wall_history decides whether the
// wall history is read; when the file has none it is zeroed). On return the store holds the
// owned particles of this rank (no ghosts) and `history`:
//  - same layout (info.same_layout: same rank count and owner_of keeps every particle on the
//    rank that wrote it): exactly the particles and entries this rank wrote, in the same order;
//  - otherwise: the entries that involve at least one owned particle, each key once (an entry
//    whose particles have different owners goes to both; duplicates in the file are dropped,
//    the first in file order kept), and the particles in file order.
// Gas fields: every field in the file, for `owned_cells` (check info.gas_cells first).
CheckpointReadInfo read_checkpoint(const std::string& path, MPI_Comm comm, const OwnerFn& owner_of,
                                   ParticleStore& store, std::vector<ContactHistoryEntry>& history,
                                   std::span<const std::int64_t> owned_cells, std::vector<GasFieldValues>& gas_fields,
                                   SimState& state);

// Collective, cheap: the replicated state and the counts of a checkpoint without reading the
// particles (e.g. to take state.partition_owner before choosing the restart partition).
// same_layout is false here (unknown until read_checkpoint).
CheckpointReadInfo read_checkpoint_header(const std::string& path, MPI_Comm comm, SimState& state);

// Sorted list of the complete checkpoints `<dir>/checkpoint_*.h5` (never a .tmp).
std::vector<std::string> list_checkpoints(const std::string& dir);
// The newest complete checkpoint of dir, or "" when there is none.
std::string latest_checkpoint(const std::string& dir);
// Keep the `keep` newest checkpoints of dir, delete older ones and any stale `.tmp` left by a
// crash. Serial: call on rank 0 after write_checkpoint returned.
void keep_last_checkpoints(const std::string& dir, int keep);

}  // namespace ccdm::io
