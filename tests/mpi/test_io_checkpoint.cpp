// Checkpoint / restart: same-rank-count round trip bit-identical (fields, order, history,
// gas, state); another layout on the same ranks and a read on one rank (MPI_COMM_SELF) give
// the same global set; crash safety (.tmp never taken, never replaces a good file) and
// keep_last_checkpoints.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cstring>
#include <fstream>
#include <map>
#include <set>

#include "test_io_checkpoint_common.hpp"

using namespace io_test;
using namespace ccdm;

TEST(IoCheckpoint, SameRankCountIsBitIdentical) {
  const MPI_Comm comm = MPI_COMM_WORLD;
  const int rank = rank_of(comm), size = size_of(comm);
  const std::string dir = fmt::format("io_checkpoint_np{}", size);
  make_dir(dir, comm);
  const std::string path = io::checkpoint_file_name(dir, 280001);
  write_test_checkpoint(path, comm);
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));

  auto owner = [size](const Vec3& x) { return owner_x(x, size); };
  ParticleStore orig = make_store(n_global, comm, owner, true);
  const auto hist = local_history(n_global, rank, owner);
  const Gas g = make_gas(rank, size);

  ParticleStore p;
  p.has_wall_history = true;
  std::vector<ContactHistoryEntry> h{{1, 2, {}}};  // overwritten
  std::vector<io::GasFieldValues> gas;
  io::SimState st;
  const auto info = io::read_checkpoint(path, comm, owner, p, h, g.cells, gas, st);
  EXPECT_TRUE(info.same_layout);
  EXPECT_EQ(info.ranks_written, size);
  EXPECT_EQ(info.n_particles, n_global);
  EXPECT_EQ(info.gas_cells, grid.n);
  // every state field, byte for byte, in the same order
  ASSERT_EQ(p.n_owned, orig.n_owned);
  ASSERT_EQ(p.size(), orig.n_owned);
  std::vector<const void*> a_ptr, b_ptr;
  std::vector<std::size_t> bytes;
  std::vector<std::string> names;
  orig.for_each_field([&](const char* name, auto& v, unsigned roles) {
    if (!(roles & field_state)) return;
    a_ptr.push_back(v.data());
    bytes.push_back(sizeof(v[0]) * orig.n_owned);
    names.emplace_back(name);
  });
  p.for_each_field([&](const char*, auto& v, unsigned roles) {
    if (roles & field_state) b_ptr.push_back(v.data());
  });
  ASSERT_EQ(a_ptr.size(), b_ptr.size());
  EXPECT_NE(std::find(names.begin(), names.end(), "wall_history"), names.end());
  for (std::size_t k = 0; k < a_ptr.size(); ++k)
    if (bytes[k]) {
      EXPECT_EQ(std::memcmp(a_ptr[k], b_ptr[k], bytes[k]), 0) << names[k];
    }
  // history: same entries, same order, exact
  ASSERT_EQ(h.size(), hist.size());
  for (std::size_t i = 0; i < h.size(); ++i) {
    EXPECT_EQ(h[i].id_lo, hist[i].id_lo);
    EXPECT_EQ(h[i].id_hi, hist[i].id_hi);
    EXPECT_EQ(h[i].delta_t, hist[i].delta_t);
  }
  // gas in my owned-cell order
  ASSERT_EQ(gas.size(), 2u);
  for (const auto& f : gas) {
    ASSERT_EQ(f.values.size(), g.cells.size() * std::size_t(f.components)) << f.name;
    for (std::size_t i = 0; i < g.cells.size(); ++i) {
      if (f.name == "pressure") {
        EXPECT_EQ(f.components, 1);
        EXPECT_EQ(f.values[i], g.p[i]);
      } else {
        EXPECT_EQ(f.name, "gas_velocity");
        EXPECT_EQ((Vec3{f.values[3 * i], f.values[3 * i + 1], f.values[3 * i + 2]}), g.u[i]);
      }
    }
  }
  expect_state_equal(st, make_state());
  io::SimState hs;
  const auto hinfo = io::read_checkpoint_header(path, comm, hs);
  EXPECT_EQ(hinfo.ranks_written, size);
  EXPECT_EQ(hinfo.n_particles, n_global);
  EXPECT_EQ(hinfo.n_history, info.n_history);
  expect_state_equal(hs, make_state());
}

TEST(IoCheckpoint, OtherLayoutAndOneRankGiveTheSameSet) {
  const MPI_Comm comm = MPI_COMM_WORLD;
  const int rank = rank_of(comm), size = size_of(comm);
  const std::string dir = fmt::format("io_checkpoint_np{}", size);
  make_dir(dir, comm);
  const std::string path = io::checkpoint_file_name(dir, 7);
  write_test_checkpoint(path, comm);
  // another partition on the same ranks (z slabs instead of x slabs)
  {
    auto owner = [size](const Vec3& x) { return owner_z(x, size); };
    ParticleStore p;
    p.has_wall_history = true;
    std::vector<ContactHistoryEntry> h;
    std::vector<io::GasFieldValues> gas;
    io::SimState st;
    std::vector<std::int64_t> cells;
    for (std::int64_t c = 0; c < grid.count(); ++c)
      if (c % size == rank) cells.push_back(c);
    const auto info = io::read_checkpoint(path, comm, owner, p, h, cells, gas, st);
    if (size > 1) {
      EXPECT_FALSE(info.same_layout);
    }
    expect_valid_read(p, h, rank, owner, n_global, comm);
    for (const auto& f : gas)
      for (std::size_t i = 0; i < cells.size(); ++i)
        if (f.name == "pressure") {
          EXPECT_EQ(f.values[i], scalar_of(cells[i]));
        }
    expect_state_equal(st, make_state());
  }
  // the whole set on one rank
  if (rank == 0) {
    auto owner = [](const Vec3&) { return 0; };
    ParticleStore p;
    p.has_wall_history = true;
    std::vector<ContactHistoryEntry> h;
    std::vector<io::GasFieldValues> gas;
    io::SimState st;
    std::vector<std::int64_t> cells;
    for (std::int64_t c = 0; c < grid.count(); ++c) cells.push_back(c);
    const auto info = io::read_checkpoint(path, MPI_COMM_SELF, owner, p, h, cells, gas, st);
    EXPECT_EQ(info.ranks_written, size);
    EXPECT_EQ(info.same_layout, size == 1);
    expect_valid_read(p, h, 0, owner, n_global, MPI_COMM_SELF);
    ASSERT_EQ(gas.size(), 2u);
    for (const auto& f : gas)
      for (std::size_t i = 0; i < cells.size(); ++i)
        if (f.name == "gas_velocity") {
          EXPECT_EQ((Vec3{f.values[3 * i], f.values[3 * i + 1], f.values[3 * i + 2]}), vector_of(cells[i]));
        }
  }
  MPI_Barrier(comm);
}

// A checkpoint without wall history (friction off) read into a store that has it: zeroed.
// Also: no gas block (no cells, no fields) and no history.
TEST(IoCheckpoint, WithoutWallHistoryInTheFileItIsZeroed) {
  const MPI_Comm comm = MPI_COMM_WORLD;
  const int rank = rank_of(comm), size = size_of(comm);
  const std::string dir = fmt::format("io_checkpoint_np{}", size);
  make_dir(dir, comm);
  const std::string path = dir + "/no_wall.h5";
  auto owner = [size](const Vec3& x) { return owner_x(x, size); };
  ParticleStore p0 = make_store(50, comm, owner, false);
  io::write_checkpoint(path, p0, {}, CellGrid{}, {}, {}, make_state(), comm);
  ParticleStore p;
  p.has_wall_history = true;
  std::vector<ContactHistoryEntry> h;
  std::vector<io::GasFieldValues> gas;
  io::SimState st;
  const auto info = io::read_checkpoint(path, comm, owner, p, h, {}, gas, st);
  EXPECT_TRUE(info.same_layout);
  EXPECT_TRUE(h.empty());
  EXPECT_TRUE(gas.empty());
  ASSERT_EQ(p.n_owned, p0.n_owned);
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    EXPECT_EQ(p.id[i], p0.id[i]);
    EXPECT_EQ(p.x[i], p0.x[i]);
    for (const Vec3& w : p.wall_history[i]) {
      EXPECT_EQ(w, Vec3{});
    }
  }
  (void)rank;
}

TEST(IoCheckpoint, CrashSafetyAndKeepLast) {
  const MPI_Comm comm = MPI_COMM_WORLD;
  const int rank = rank_of(comm), size = size_of(comm);
  const std::string dir = fmt::format("io_checkpoint_np{}/keep", size);
  if (rank == 0) std::filesystem::remove_all(dir);
  make_dir(dir, comm);
  write_test_checkpoint(io::checkpoint_file_name(dir, 100), comm, 40);
  // a crash during a later checkpoint leaves a torn .tmp
  if (rank == 0) {
    std::ofstream(io::checkpoint_file_name(dir, 200) + ".tmp") << "torn HDF5 garbage";
    EXPECT_EQ(io::latest_checkpoint(dir), io::checkpoint_file_name(dir, 100));
    EXPECT_EQ(io::list_checkpoints(dir).size(), 1u);
  }
  MPI_Barrier(comm);
  // a stale .tmp of the SAME name never replaces the good file: it is overwritten by the new
  // write, and a failed write leaves the good file alone
  if (rank == 0) std::ofstream(io::checkpoint_file_name(dir, 100) + ".tmp") << "stale";
  MPI_Barrier(comm);
  write_test_checkpoint(io::checkpoint_file_name(dir, 100), comm, 40);
  try {
    write_test_checkpoint(dir + "/no/such/dir/checkpoint_000300.h5", comm, 40);
    ADD_FAILURE() << "no error for a missing directory";
  } catch (const Error& e) {  // the message names the file
    EXPECT_NE(std::string(e.what()).find("no/such/dir/checkpoint_000300.h5.tmp"), std::string::npos) << e.what();
  }
  {
    auto owner = [size](const Vec3& x) { return owner_x(x, size); };
    ParticleStore p;
    p.has_wall_history = true;
    std::vector<ContactHistoryEntry> h;
    std::vector<io::GasFieldValues> gas;
    io::SimState st;
    const Gas g = make_gas(rank, size);
    io::read_checkpoint(io::latest_checkpoint(dir), comm, owner, p, h, g.cells, gas, st);
    expect_valid_read(p, h, rank, owner, 40, comm);
  }
  for (std::int64_t s : {300, 1000000, 400}) write_test_checkpoint(io::checkpoint_file_name(dir, s), comm, 40);
  MPI_Barrier(comm);
  if (rank == 0) {
    io::keep_last_checkpoints(dir, 2);
    const auto l = io::list_checkpoints(dir);
    ASSERT_EQ(l.size(), 2u);
    EXPECT_EQ(l[0], io::checkpoint_file_name(dir, 400));
    EXPECT_EQ(l[1], io::checkpoint_file_name(dir, 1000000));  // sorted by step, not by name
    EXPECT_FALSE(std::filesystem::exists(io::checkpoint_file_name(dir, 200) + ".tmp"));
  }
  MPI_Barrier(comm);
}
