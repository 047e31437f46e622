// Driver collectives: reductions against values computed from the rank numbers, and the
// health record reduced to the lowest failing rank's message on every rank.
#include <gtest/gtest.h>
#include <mpi.h>

#include "ccdm/parallel/collectives.hpp"
#include "test_parallel_util.hpp"

using namespace ccdm::parallel;
using ccdm::parallel::test::world_rank;
using ccdm::parallel::test::world_size;

TEST(ParallelCollectives, ScalarReductions) {
  const int r = world_rank(), p = world_size();
  const MPI_Comm w = MPI_COMM_WORLD;
  EXPECT_TRUE(any(r == p - 1, w));
  EXPECT_FALSE(any(false, w));
  EXPECT_TRUE(all(true, w));
  EXPECT_EQ(all(r != p - 1, w), false);
  EXPECT_DOUBLE_EQ(max(double(r) * 1.5, w), (p - 1) * 1.5);
  EXPECT_DOUBLE_EQ(min(double(r) - 2.0, w), -2.0);
  EXPECT_DOUBLE_EQ(sum(double(r + 1), w), p * (p + 1) / 2.0);
  const std::int64_t big = 10000000000;  // beyond 32 bits
  EXPECT_EQ(sum(std::int64_t(r) * big, w), std::int64_t(p) * (p - 1) / 2 * big);
  EXPECT_EQ(max(std::int64_t(-r), w), 0);
}

TEST(ParallelCollectives, VectorReductions) {
  const int r = world_rank(), p = world_size();
  std::vector<double> v{1.0, double(r), r == 0 ? 5.0 : 0.0};
  sum_in_place(v, MPI_COMM_WORLD);
  EXPECT_DOUBLE_EQ(v[0], p);
  EXPECT_DOUBLE_EQ(v[1], p * (p - 1) / 2.0);
  EXPECT_DOUBLE_EQ(v[2], 5.0);
  std::vector<std::int64_t> n{std::int64_t(r), 1};
  sum_in_place(n, MPI_COMM_WORLD);
  EXPECT_EQ(n[0], std::int64_t(p) * (p - 1) / 2);
  EXPECT_EQ(n[1], p);
  std::vector<double> m{-double(r), double(r)};
  max_in_place(m, MPI_COMM_WORLD);
  EXPECT_DOUBLE_EQ(m[0], 0.0);
  EXPECT_DOUBLE_EQ(m[1], p - 1.0);
  std::vector<double> empty;
  sum_in_place(empty, MPI_COMM_WORLD);
  EXPECT_TRUE(empty.empty());
}

TEST(ParallelCollectives, HealthyRecordStaysHealthy) {
  HealthRecord h;
  int n_bad = -1;
  const HealthRecord out = reduce_health(h, MPI_COMM_WORLD, &n_bad);
  EXPECT_EQ(out.bad, 0);
  EXPECT_EQ(n_bad, 0);
}

TEST(ParallelCollectives, LowestFailingRankWins) {
  const int r = world_rank(), p = world_size();
  // Ranks >= p/2 fail (rank 0 on one rank), each with its own message.
  const int first_bad = p / 2;
  HealthRecord h;
  if (r >= first_bad) {
    h.bad = 1;
    h.particle_id = 1000 + r;
    h.step_time = 0.25 * (r + 1);
    h.what = "NaN velocity on rank " + std::to_string(r) + std::string(size_t(r) * 7, 'x');
  }
  int n_bad = -1;
  const HealthRecord out = reduce_health(h, MPI_COMM_WORLD, &n_bad);
  EXPECT_EQ(out.bad, 1);
  EXPECT_EQ(out.rank, first_bad);
  EXPECT_EQ(out.particle_id, 1000 + first_bad);
  EXPECT_DOUBLE_EQ(out.step_time, 0.25 * (first_bad + 1));
  EXPECT_EQ(out.what, "NaN velocity on rank " + std::to_string(first_bad) + std::string(size_t(first_bad) * 7, 'x'));
  EXPECT_EQ(n_bad, p - first_bad);
}
