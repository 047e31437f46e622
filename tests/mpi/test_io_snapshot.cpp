// Parallel snapshots: on 1, 2 and 4 ranks the particles file holds every particle exactly once
// (by id) with its exact values, the fields file holds every cell at its (k, j, i) place, and
// the XDMF index is written (its XML and paths are checked by tests/check_xdmf.py).
// Read back with the serial HDF5 C API on rank 0.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <fmt/format.h>

#include "ccdm/core/error.hpp"
#include "ccdm/io/snapshot.hpp"
#include "ccdm/io/xdmf.hpp"
#include "test_io_common.hpp"

using namespace io_test;
using namespace ccdm;

namespace {
template <class T>
std::vector<T> read_all(hid_t file, const char* name, hid_t type, std::vector<hsize_t>* dims_out = nullptr) {
  hid_t d = H5Dopen2(file, name, H5P_DEFAULT);
  EXPECT_GE(d, 0) << name;
  hid_t s = H5Dget_space(d);
  std::vector<hsize_t> dims(std::size_t(H5Sget_simple_extent_ndims(s)));
  H5Sget_simple_extent_dims(s, dims.data(), nullptr);
  hsize_t n = 1;
  for (auto x : dims) n *= x;
  std::vector<T> v(n);
  if (n) {
    EXPECT_GE(H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), 0);
  }
  H5Sclose(s);
  H5Dclose(d);
  if (dims_out) *dims_out = dims;
  return v;
}
// A scalar attribute (SPEC: attributes time, step; h5py reads them as numbers).
double attr1(hid_t obj, const char* name, hid_t type) {
  hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  hid_t sp = H5Aget_space(a);
  EXPECT_EQ(H5Sget_simple_extent_type(sp), H5S_SCALAR) << name;
  H5Sclose(sp);
  double v = 0;
  if (type == H5T_NATIVE_INT64) {
    std::int64_t i = 0;
    H5Aread(a, type, &i);
    v = double(i);
  } else {
    H5Aread(a, type, &v);
  }
  H5Aclose(a);
  return v;
}
std::string dir_for(MPI_Comm c) { return fmt::format("io_snapshot_np{}", size_of(c)); }
}  // namespace

TEST(IoSnapshot, ParticlesByIdOnAnyRankCount) {
  const MPI_Comm comm = MPI_COMM_WORLD;
  const int size = size_of(comm), rank = rank_of(comm);
  const std::string dir = dir_for(comm);
  make_dir(dir, comm);
  const std::int64_t n = 997;
  // owner: x slabs, except that the last rank (when > 1) owns nothing (an empty selection)
  auto owner = [size](const Vec3& x) { return size > 1 ? owner_x(x, size - 1) : 0; };
  ParticleStore p = make_store(n, comm, owner, false);
  const auto info = io::write_particles(io::particles_file_name(dir, 42), p, 0.125, 42, comm);
  EXPECT_EQ(info.n_particles, n);
  EXPECT_EQ(info.step, 42);
  MPI_Barrier(comm);
  if (rank == 0) {
    hid_t f = H5Fopen((dir + "/particles_000042.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    EXPECT_EQ(attr1(f, "time", H5T_NATIVE_DOUBLE), 0.125);
    EXPECT_EQ(attr1(f, "step", H5T_NATIVE_INT64), 42.0);
    std::vector<hsize_t> dims;
    const auto id = read_all<std::int64_t>(f, "id", H5T_NATIVE_INT64, &dims);
    ASSERT_EQ(dims, std::vector<hsize_t>{hsize_t(n)});
    const auto sp = read_all<std::int32_t>(f, "species", H5T_NATIVE_INT32);
    const auto dia = read_all<double>(f, "diameter", H5T_NATIVE_DOUBLE);
    const auto x = read_all<double>(f, "position", H5T_NATIVE_DOUBLE, &dims);
    ASSERT_EQ(dims, (std::vector<hsize_t>{hsize_t(n), 3}));
    const auto v = read_all<double>(f, "velocity", H5T_NATIVE_DOUBLE);
    const auto w = read_all<double>(f, "angular_velocity", H5T_NATIVE_DOUBLE);
    const auto ff = read_all<double>(f, "fluid_force", H5T_NATIVE_DOUBLE, &dims);
    ASSERT_EQ(dims, (std::vector<hsize_t>{hsize_t(n), 3}));
    H5Fclose(f);
    std::vector<int> seen(std::size_t(n), 0);
    ParticleStore ref;
    ref.resize(1);
    for (std::size_t i = 0; i < std::size_t(n); ++i) {
      const std::int64_t g = g_of_id(id[i]);
      ASSERT_TRUE(g >= 0 && g < n);
      seen[std::size_t(g)]++;
      fill_particle(ref, 0, g);
      EXPECT_EQ(sp[i], ref.species[0]);
      EXPECT_EQ(dia[i], 2 * ref.radius[0]);
      EXPECT_EQ((Vec3{x[3 * i], x[3 * i + 1], x[3 * i + 2]}), ref.x[0]);
      EXPECT_EQ((Vec3{v[3 * i], v[3 * i + 1], v[3 * i + 2]}), ref.v[0]);
      EXPECT_EQ((Vec3{w[3 * i], w[3 * i + 1], w[3 * i + 2]}), ref.omega[0]);
      EXPECT_EQ((Vec3{ff[3 * i], ff[3 * i + 1], ff[3 * i + 2]}), ref.fluid_force[0]);
    }
    for (std::int64_t g = 0; g < n; ++g) {
      EXPECT_EQ(seen[std::size_t(g)], 1) << g;
    }
    // rank blocks in rank order
    std::int64_t prev_owner = 0;
    for (std::size_t i = 0; i < std::size_t(n); ++i) {
      const int o = owner(pos_of(g_of_id(id[i])));
      EXPECT_GE(o, prev_owner);
      prev_owner = o;
    }
  }
}

TEST(IoSnapshot, EmptyParticleSet) {
  const MPI_Comm comm = MPI_COMM_WORLD;
  const std::string dir = dir_for(comm);
  make_dir(dir, comm);
  ParticleStore p;
  const auto info = io::write_particles(dir + "/empty.h5", p, 0.0, 0, comm);
  EXPECT_EQ(info.n_particles, 0);
  MPI_Barrier(comm);
  if (rank_of(comm) == 0) {
    hid_t f = H5Fopen((dir + "/empty.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    std::vector<hsize_t> dims;
    read_all<double>(f, "position", H5T_NATIVE_DOUBLE, &dims);
    EXPECT_EQ(dims, (std::vector<hsize_t>{0, 3}));
    H5Fclose(f);
  }
}

namespace {
struct OwnedCells {
  std::vector<std::int64_t> cells;
  std::vector<double> voidage;
  std::vector<Vec3> velocity;
};
OwnedCells owned_cells_of(const CellGrid& grid, int rank, int size) {
  OwnedCells o;
  for (std::int64_t c = grid.count() - 1; c >= 0; --c)  // reverse: the local order is arbitrary
    if (cell_owner(c, size) == rank) {
      o.cells.push_back(c);
      o.voidage.push_back(scalar_of(c));
      o.velocity.push_back(vector_of(c));
    }
  return o;
}
}  // namespace

TEST(IoSnapshot, FieldsAtTheirCellsOnAnyRankCount) {
  const MPI_Comm comm = MPI_COMM_WORLD;
  const int size = size_of(comm), rank = rank_of(comm);
  const std::string dir = dir_for(comm);
  make_dir(dir, comm);
  const CellGrid grid{{-0.01, 0.0, 0.0}, {0.06, 0.009, 0.05}, {7, 3, 5}};
  const OwnedCells o = owned_cells_of(grid, rank, size);
  const std::vector<io::CellField> fields{io::CellField::scalar("voidage", o.voidage),
                                          io::CellField::vector("gas_velocity", o.velocity)};
  io::write_fields(io::fields_file_name(dir, 42), grid, o.cells, fields, 0.125, 42, comm);
  MPI_Barrier(comm);
  if (rank == 0) {
    hid_t f = H5Fopen((dir + "/fields_000042.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    std::vector<hsize_t> dims;
    const auto eps = read_all<double>(f, "voidage", H5T_NATIVE_DOUBLE, &dims);
    EXPECT_EQ(dims, (std::vector<hsize_t>{5, 3, 7}));
    const auto u = read_all<double>(f, "gas_velocity", H5T_NATIVE_DOUBLE, &dims);
    EXPECT_EQ(dims, (std::vector<hsize_t>{5, 3, 7, 3}));
    for (int k = 0; k < 5; ++k)
      for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 7; ++i) {
          const std::size_t flat = std::size_t((k * 3 + j) * 7 + i);
          const std::int64_t c = grid.index(i, j, k);
          EXPECT_EQ(eps[flat], scalar_of(c));
          EXPECT_EQ((Vec3{u[3 * flat], u[3 * flat + 1], u[3 * flat + 2]}), vector_of(c));
        }
    hid_t a = H5Aopen(f, "cells", H5P_DEFAULT);
    std::int64_t cells[3];
    H5Aread(a, H5T_NATIVE_INT64, cells);
    H5Aclose(a);
    EXPECT_EQ(cells[0], 7);
    EXPECT_EQ(cells[1], 3);
    EXPECT_EQ(cells[2], 5);
    double origin[3], spacing[3];
    a = H5Aopen(f, "origin", H5P_DEFAULT);
    H5Aread(a, H5T_NATIVE_DOUBLE, origin);
    H5Aclose(a);
    a = H5Aopen(f, "spacing", H5P_DEFAULT);
    H5Aread(a, H5T_NATIVE_DOUBLE, spacing);
    H5Aclose(a);
    EXPECT_EQ(origin[0], -0.01);
    EXPECT_EQ(spacing[0], grid.spacing().x);
    EXPECT_EQ(spacing[2], grid.spacing().z);
    EXPECT_EQ(attr1(f, "time", H5T_NATIVE_DOUBLE), 0.125);
    H5Fclose(f);
  }
}

TEST(IoSnapshot, CellOwnedTwiceIsAnError) {
  const MPI_Comm comm = MPI_COMM_WORLD;
  const std::string dir = dir_for(comm);
  make_dir(dir, comm);
  const CellGrid grid{{0, 0, 0}, {1, 1, 1}, {2, 2, 2}};
  std::vector<std::int64_t> cells;
  for (std::int64_t c = 0; c < 8; ++c)
    if (cell_owner(c, size_of(comm)) == rank_of(comm) || c == 3) cells.push_back(c);  // cell 3 everywhere
  std::vector<double> v(cells.size(), 1.0);
  const std::vector<io::CellField> fields{io::CellField::scalar("voidage", v)};
  if (size_of(comm) > 1) {
    EXPECT_THROW(io::write_fields(dir + "/bad.h5", grid, cells, fields, 0, 0, comm), Error);
  }
  std::vector<std::int64_t> none;  // nobody owns anything: missing cells
  EXPECT_THROW(io::write_fields(dir + "/bad.h5", grid, none, {}, 0, 0, comm), Error);
}

// Two snapshots of each kind + their XDMF index (rank 0). tests/check_xdmf.py then checks that
// the XML is valid and every path and dimension it names exists in the HDF5 files.
TEST(IoSnapshot, XdmfSeries) {
  const MPI_Comm comm = MPI_COMM_WORLD;
  const int size = size_of(comm), rank = rank_of(comm);
  const std::string dir = dir_for(comm) + "/run";
  make_dir(dir, comm);
  const CellGrid grid{{0, 0, 0}, {0.065, 0.0081, 0.26}, {4, 1, 6}};
  const OwnedCells o = owned_cells_of(grid, rank, size);
  std::vector<Vec3> force(o.cells.size(), Vec3{0, 0, 1});
  const std::vector<io::CellField> fields{io::CellField::scalar("voidage", o.voidage),
                                          io::CellField::vector("gas_velocity", o.velocity),
                                          io::CellField::vector("fluid_force", force)};
  io::XdmfSeries px(dir + "/particles.xdmf", io::XdmfSeries::Kind::particles);
  io::XdmfSeries fx(dir + "/fields.xdmf", io::XdmfSeries::Kind::fields);
  for (std::int64_t step : {0, 400, 800}) {
    ParticleStore p = make_store(
        200 + step / 100, comm, [size](const Vec3& x) { return owner_z(x, size); }, false);
    const auto pi = io::write_particles(io::particles_file_name(dir, step), p, 1e-3 * double(step), step, comm);
    const auto fi =
        io::write_fields(io::fields_file_name(dir, step), grid, o.cells, fields, 1e-3 * double(step), step, comm);
    if (rank == 0) {
      px.add(pi);
      fx.add(fi);
    }
  }
  if (rank == 0) {
    ASSERT_EQ(px.snapshots().size(), 3u);
    // restart at t = 0.4: the last snapshot is dropped; rebuilding from the files agrees
    px.truncate_after(0.4);
    EXPECT_EQ(px.snapshots().size(), 2u);
    io::XdmfSeries rebuilt(dir + "/particles_rebuilt.xdmf", io::XdmfSeries::Kind::particles);
    rebuilt.rebuild_from_files(dir, 0.4);
    ASSERT_EQ(rebuilt.snapshots().size(), 2u);
    for (std::size_t s = 0; s < 2; ++s) {
      EXPECT_EQ(rebuilt.snapshots()[s].step, px.snapshots()[s].step);
      EXPECT_EQ(rebuilt.snapshots()[s].n_particles, px.snapshots()[s].n_particles);
      EXPECT_EQ(rebuilt.snapshots()[s].datasets.size(), px.snapshots()[s].datasets.size());
    }
    io::XdmfSeries frebuilt(dir + "/fields_rebuilt.xdmf", io::XdmfSeries::Kind::fields);
    frebuilt.rebuild_from_files(dir, 1.0);
    EXPECT_EQ(frebuilt.snapshots().size(), 3u);
    EXPECT_EQ(frebuilt.snapshots()[2].cells, grid.n);
    EXPECT_FALSE(std::filesystem::exists(dir + "/particles.xdmf.tmp"));
  }
}
