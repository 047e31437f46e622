// Parallel HDF5 snapshots of the run folder (SPEC.md): particles_NNNNNN.h5 and
// fields_NNNNNN.h5. Every rank writes its own part collectively (MPI-IO); nothing is gathered
// to rank 0. The particle datasets are the ParticleStore fields with role field_output
// (plus `diameter` = 2 radius), so a new output field needs no change here.
// Raw data goes through collective MPI-IO transfers; setting the environment variable
// CCDM_IO_INDEPENDENT makes them independent (a tuning knob for file systems where that is
// faster; every rank's part is one contiguous block, or a few for fields). With Open MPI,
// ROMIO (`OMPI_MCA_io=romio321`) was measured faster than the default OMPIO (tools/bench_io.cpp).
#pragma once
#include <mpi.h>

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "ccdm/core/cell_grid.hpp"
#include "ccdm/core/vec3.hpp"
#include "ccdm/particles/particle_store.hpp"

namespace ccdm::io {

// One per-cell field of the owned cells: values[i * components + c] belongs to the global cell
// owned_cells[i] (the order of the owned_cells list passed along with it).
struct CellField {
  std::string name;
  int components = 1;  // 1 (scalar) or 3 (Vec3)
  const double* values = nullptr;

  static CellField scalar(std::string n, std::span<const double> v) { return {std::move(n), 1, v.data()}; }
  static CellField vector(std::string n, std::span<const Vec3> v) {
    static_assert(sizeof(Vec3) == 3 * sizeof(double));
    return {std::move(n), 3, reinterpret_cast<const double*>(v.data())};
  }
};

// What one snapshot file holds (returned on every rank), for the XDMF index.
struct DatasetInfo {
  std::string name;
  std::vector<std::uint64_t> inner;  // dimensions after the first (particles) or after (nz,ny,nx)
  bool integer = false;              // integer or floating point
  int precision = 8;                 // bytes per number
};
struct SnapshotInfo {
  std::string file;  // path as written
  double time = 0;
  std::int64_t step = 0;
  std::int64_t n_particles = 0;       // particles files
  std::array<int, 3> cells{0, 0, 0};  // fields files: nx, ny, nz
  Vec3 origin, spacing;               // fields files
  std::vector<DatasetInfo> datasets;
};

// `<dir>/particles_NNNNNN.h5` and `<dir>/fields_NNNNNN.h5` (NNNNNN: the step, zero padded).
std::string particles_file_name(const std::string& dir, std::int64_t step);
std::string fields_file_name(const std::string& dir, std::int64_t step);

// Collective over comm. Writes the owned particles [0, n_owned) of every rank, rank r's block
// after those of ranks < r: datasets id (int64), species (int32), diameter, position (N x 3),
// velocity, angular_velocity, fluid_force (N x 3) (= the field_output fields + diameter);
// attributes time, step. The store is not modified (non-const only for for_each_field).
SnapshotInfo write_particles(const std::string& path, ParticleStore& store, double time, std::int64_t step,
                             MPI_Comm comm);

// Collective over comm. Every global cell must be owned by exactly one rank (checked).
// Each dataset is shaped (nz, ny, nx) or (nz, ny, nx, 3), x fastest; attributes origin,
// spacing, cells ([nx, ny, nz]), time, step. Cells are redistributed to contiguous blocks of
// the global numbering (one MPI_Alltoallv), then every rank writes its block collectively.
SnapshotInfo write_fields(const std::string& path, const CellGrid& grid, std::span<const std::int64_t> owned_cells,
                          std::span<const CellField> fields, double time, std::int64_t step, MPI_Comm comm);

}  // namespace ccdm::io
