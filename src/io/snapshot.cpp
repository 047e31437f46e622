// Parallel HDF5 snapshots: particles_NNNNNN.h5 and fields_NNNNNN.h5 (see snapshot.hpp).
#include "ccdm/io/snapshot.hpp"

#include <fmt/format.h>

#include "h5_util.hpp"

namespace ccdm::io {

using namespace detail;

std::string particles_file_name(const std::string& dir, std::int64_t step) {
  return fmt::format("{}/particles_{:06d}.h5", dir, step);
}
std::string fields_file_name(const std::string& dir, std::int64_t step) {
  return fmt::format("{}/fields_{:06d}.h5", dir, step);
}

namespace {
void write_time_step(hid_t file, double time, std::int64_t step) {
  write_attr_scalar(file, "time", time);
  write_attr_scalar(file, "step", step);
}
}  // namespace

SnapshotInfo write_particles(const std::string& path, ParticleStore& store, double time, std::int64_t step,
                             MPI_Comm comm) {
  return guarded_write(path, comm, [&] {
    const auto n = std::int64_t(store.n_owned);
    const auto [offset, total] = offset_and_total(n, comm);
    SnapshotInfo info;
    info.file = path;
    info.time = time;
    info.step = step;
    info.n_particles = total;
    H5 file = create_file(path, comm);
    write_time_step(file, time, step);
    store.for_each_field([&](const char* name, auto& vec, unsigned roles) {
      if (!(roles & field_output)) return;
      using T = typename std::remove_reference_t<decltype(vec)>::value_type;
      write_rows(file, name, H5Elem<T>::type(), vec.data(), n, offset, total, H5Elem<T>::inner());
      auto inner = H5Elem<T>::inner();
      info.datasets.push_back(
          {name, {inner.begin(), inner.end()}, H5Elem<T>::integer, int(H5Tget_size(H5Elem<T>::type()))});
    });
    std::vector<double> d(store.n_owned);
    for (std::size_t i = 0; i < store.n_owned; ++i) d[i] = 2 * store.radius[i];
    write_rows(file, "diameter", H5T_NATIVE_DOUBLE, d.data(), n, offset, total, {});
    info.datasets.push_back({"diameter", {}, false, 8});
    return info;
  });
}

namespace {
// Select the flat range [a, b) of the C-order index space (nz, ny, nx) (with a trailing
// dimension of `comp` components when the dataspace has rank 4; H5Sselect_hyperslab reads only
// as many start/count entries as the dataspace has dimensions) as a union of at most five
// hyperslabs.
void select_flat_range(hid_t fspace, std::int64_t a, std::int64_t b, const std::array<int, 3>& n, int comp) {
  h5_check_err(H5Sselect_none(fspace), "H5Sselect_none");
  const std::int64_t nx = n[0], ny = n[1];
  while (a < b) {
    const std::int64_t i = a % nx, j = (a / nx) % ny, k = a / (nx * ny);
    hsize_t start[4] = {hsize_t(k), hsize_t(j), hsize_t(i), 0};
    hsize_t count[4] = {1, 1, 1, hsize_t(comp)};
    std::int64_t len;
    if (i != 0 || b - a < nx) {  // part of one x-row
      len = std::min(nx - i, b - a);
      count[2] = hsize_t(len);
    } else if (j != 0 || b - a < nx * ny) {  // whole x-rows of one plane
      const std::int64_t rows = std::min(ny - j, (b - a) / nx);
      count[1] = hsize_t(rows);
      count[2] = hsize_t(nx);
      len = rows * nx;
    } else {  // whole planes
      const std::int64_t planes = (b - a) / (nx * ny);
      count[0] = hsize_t(planes);
      count[1] = hsize_t(ny);
      count[2] = hsize_t(nx);
      len = planes * nx * ny;
    }
    h5_check_err(H5Sselect_hyperslab(fspace, H5S_SELECT_OR, start, nullptr, count, nullptr), "H5Sselect_hyperslab");
    a += len;
  }
}
}  // namespace

SnapshotInfo write_fields(const std::string& path, const CellGrid& grid, std::span<const std::int64_t> owned_cells,
                          std::span<const CellField> fields, double time, std::int64_t step, MPI_Comm comm) {
  return guarded_write(path, comm, [&] {
    const int size = comm_size(comm), rank = comm_rank(comm);
    const std::int64_t n_cells = grid.count();
    // Pack all fields per cell, so one exchange moves everything.
    int width = 0;
    for (const auto& f : fields) {
      CCDM_CHECK(f.components == 1 || f.components == 3, "cell field " + f.name + ": components must be 1 or 3");
      width += f.components;
    }
    std::vector<double> packed(owned_cells.size() * std::size_t(width));
    for (std::size_t i = 0; i < owned_cells.size(); ++i) {
      std::size_t w = 0;
      for (const auto& f : fields)
        for (int c = 0; c < f.components; ++c)
          packed[i * std::size_t(width) + w++] = f.values[i * std::size_t(f.components) + std::size_t(c)];
    }
    const std::vector<double> block = cells_to_blocks(owned_cells, packed.data(), width, n_cells, comm);
    const std::int64_t lo = block_lo(n_cells, size, rank), hi = block_lo(n_cells, size, rank + 1);

    SnapshotInfo info;
    info.file = path;
    info.time = time;
    info.step = step;
    info.cells = grid.n;
    info.origin = grid.lo;
    info.spacing = grid.spacing();
    H5 file = create_file(path, comm);
    write_time_step(file, time, step);
    const Vec3 h = grid.spacing();
    const double origin[3] = {grid.lo.x, grid.lo.y, grid.lo.z}, spacing[3] = {h.x, h.y, h.z};
    const std::int64_t cells[3] = {grid.n[0], grid.n[1], grid.n[2]};
    write_attr(file, "origin", std::span<const double>(origin, 3));
    write_attr(file, "spacing", std::span<const double>(spacing, 3));
    write_attr(file, "cells", std::span<const std::int64_t>(cells, 3));
    H5 dxpl = collective_dxpl();
    std::size_t w0 = 0;
    std::vector<double> mine(std::size_t(hi - lo) * 3 + 1);
    for (const auto& f : fields) {
      const int nc = f.components;
      for (std::int64_t c = lo; c < hi; ++c)
        for (int q = 0; q < nc; ++q)
          mine[std::size_t(c - lo) * std::size_t(nc) + std::size_t(q)] =
              block[std::size_t(c - lo) * std::size_t(width) + w0 + std::size_t(q)];
      w0 += std::size_t(nc);
      hsize_t dims[4] = {hsize_t(grid.n[2]), hsize_t(grid.n[1]), hsize_t(grid.n[0]), 3};
      H5 fspace(H5Screate_simple(nc == 3 ? 4 : 3, dims, nullptr), H5Sclose, "H5Screate_simple");
      H5 dset(H5Dcreate2(file, f.name.c_str(), H5T_NATIVE_DOUBLE, fspace, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
              H5Dclose, ("cannot create dataset " + f.name).c_str());
      select_flat_range(fspace, lo, hi, grid.n, nc);
      hsize_t m = hsize_t(std::max<std::int64_t>(hi - lo, 1)) * hsize_t(nc);
      H5 mspace(H5Screate_simple(1, &m, nullptr), H5Sclose, "H5Screate_simple(mem)");
      if (hi == lo) H5Sselect_none(mspace);
      h5_check_err(H5Dwrite(dset, H5T_NATIVE_DOUBLE, mspace, fspace, dxpl, mine.data()),
                   ("cannot write dataset " + f.name).c_str());
      info.datasets.push_back(
          {f.name, nc == 3 ? std::vector<std::uint64_t>{3} : std::vector<std::uint64_t>{}, false, 8});
    }
    return info;
  });
}

}  // namespace ccdm::io
