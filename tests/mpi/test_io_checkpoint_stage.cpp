// Restart on another rank count, in two CTest stages: CheckpointStage.Write runs on 4 ranks
// (x-slab partition), CheckpointStage.Read on 1 and 2 ranks (z-slab partition) and checks
// that every rank holds exactly its particles (exact values, each once, all present), the
// history entries involving them (deduplicated: the file holds cross-rank pairs twice), the
// gas fields of its cells and the state.
#include <fmt/format.h>

#include "test_io_checkpoint_common.hpp"

using namespace io_test;
using namespace ccdm;

namespace {
const std::string stage_path = "io_checkpoint_stage_data/checkpoint_000123.h5";
}

TEST(CheckpointStage, Write) {
  const MPI_Comm comm = MPI_COMM_WORLD;
  make_dir("io_checkpoint_stage_data", comm);
  if (rank_of(comm) == 0) std::filesystem::remove(stage_path);
  MPI_Barrier(comm);
  write_test_checkpoint(stage_path, comm);
  EXPECT_TRUE(std::filesystem::exists(stage_path));
}

TEST(CheckpointStage, Read) {
  const MPI_Comm comm = MPI_COMM_WORLD;
  const int rank = rank_of(comm), size = size_of(comm);
  ASSERT_TRUE(std::filesystem::exists(stage_path)) << "run io_checkpoint_stage_write_np4 first";
  auto owner = [size](const Vec3& x) { return owner_z(x, size); };
  ParticleStore p;
  p.has_wall_history = true;
  std::vector<ContactHistoryEntry> h;
  std::vector<io::GasFieldValues> gas;
  io::SimState st;
  std::vector<std::int64_t> cells;
  for (std::int64_t c = grid.count() - 1; c >= 0; --c)
    if (c % size == rank) cells.push_back(c);
  const auto info = io::read_checkpoint(stage_path, comm, owner, p, h, cells, gas, st);
  EXPECT_EQ(info.ranks_written, 4);
  EXPECT_FALSE(info.same_layout);
  expect_valid_read(p, h, rank, owner, n_global, comm);
  ASSERT_EQ(gas.size(), 2u);
  for (const auto& f : gas)
    for (std::size_t i = 0; i < cells.size(); ++i) {
      if (f.name == "pressure") {
        EXPECT_EQ(f.values[i], scalar_of(cells[i]));
      }
      if (f.name == "gas_velocity") {
        EXPECT_EQ((Vec3{f.values[3 * i], f.values[3 * i + 1], f.values[3 * i + 2]}), vector_of(cells[i]));
      }
    }
  expect_state_equal(st, make_state());
}
