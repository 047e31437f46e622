// Partition tests: METIS balance on a bed-like weight field, identical on all ranks,
// slab fallback, collective errors, DEM grid sizing, imbalance measure.
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <numeric>

#include "ccdm/core/error.hpp"
#include "ccdm/parallel/partitioner.hpp"
#include "test_parallel_util.hpp"

using namespace ccdm;
using namespace ccdm::parallel;
using ccdm::parallel::test::world_rank;
using ccdm::parallel::test::world_size;

namespace {

CellGrid cfd_grid() {
  CellGrid g;
  g.lo = {0, 0, 0};
  g.hi = {0.2, 0.01, 0.8};
  g.n = {20, 1, 80};
  return g;
}

// A fluidized bed: dense below k = 30, a fading splash zone up to k = 40, dilute above; the
// particle count varies across the width too. Weight = cell cost (1) + particles.
std::vector<double> bed_weights(const CellGrid& g) {
  std::vector<double> w(std::size_t(g.count()));
  for (std::int64_t c = 0; c < g.count(); ++c) {
    const auto ijk = g.ijk(c);
    const int i = ijk[0], k = ijk[2];
    double particles = 0;
    if (k < 30)
      particles = 40 + (i % 5);
    else if (k < 40)
      particles = 4.0 * (40 - k) + (i % 3);
    else
      particles = (i + k) % 4 == 0 ? 1 : 0;
    w[std::size_t(c)] = 1.0 + particles;
  }
  return w;
}

double weight_imbalance(const std::vector<int>& owner, const std::vector<double>& w, int nparts) {
  const auto pw = part_weights(owner, w, nparts);
  const double mx = *std::max_element(pw.begin(), pw.end());
  const double mean = std::accumulate(pw.begin(), pw.end(), 0.0) / nparts;
  return mx / mean;
}

}  // namespace

TEST(ParallelPartition, MetisBalancesBedWeights) {
  const CellGrid g = cfd_grid();
  const auto w = bed_weights(g);
  for (int np : {2, 3, 4, 8}) {
    const auto owner = partition_cells(g, w, np);
    ASSERT_EQ(std::int64_t(owner.size()), g.count());
    std::vector<int> cells(std::size_t(np), 0);
    for (int o : owner) {
      ASSERT_GE(o, 0);
      ASSERT_LT(o, np);
      ++cells[std::size_t(o)];
    }
    for (int n : cells) EXPECT_GT(n, 0) << "np " << np;
    EXPECT_LT(weight_imbalance(owner, w, np), 1.1) << "np " << np;
  }
  // Equal-volume slabs along z are badly balanced for this bed: the weighted partition is not.
  std::vector<int> zslabs(std::size_t(g.count()));
  for (std::int64_t c = 0; c < g.count(); ++c) zslabs[std::size_t(c)] = g.ijk(c)[2] / 20;
  EXPECT_GT(weight_imbalance(zslabs, w, 4), 1.5);
}

TEST(ParallelPartition, IdenticalOnAllRanksAndDeterministic) {
  const CellGrid g = cfd_grid();
  auto w = bed_weights(g);
  const Partition p = make_partition(g, w, MPI_COMM_WORLD);
  EXPECT_EQ(p.size, world_size());
  EXPECT_EQ(p.rank, world_rank());
  std::vector<int> root = p.owner;
  MPI_Bcast(root.data(), int(root.size()), MPI_INT, 0, MPI_COMM_WORLD);
  EXPECT_EQ(root, p.owner);
  // Same result from the serial core, twice.
  EXPECT_EQ(partition_cells(g, w, world_size()), p.owner);
  EXPECT_EQ(partition_cells(g, w, world_size()), partition_cells(g, w, world_size()));
  if (world_size() > 1) {
    EXPECT_LT(weight_imbalance(p.owner, w, world_size()), 1.1);
  }
  // Every rank owns cells.
  EXPECT_GT(std::count(p.owner.begin(), p.owner.end(), world_rank()), 0);
}

TEST(ParallelPartition, TrivialOnOneRank) {
  const CellGrid g = cfd_grid();
  const Partition p = make_partition(g, bed_weights(g), MPI_COMM_SELF);
  EXPECT_EQ(p.size, 1);
  EXPECT_EQ(std::count(p.owner.begin(), p.owner.end(), 0), g.count());
}

TEST(ParallelPartition, SlabsAlongLongestAxis) {
  const CellGrid g = cfd_grid();  // longest axis z
  const auto w = bed_weights(g);
  const int np = 4;
  const auto owner = slab_partition(g, w, np);
  // Axis-major order (z slowest, then y, then x): owners are non-decreasing, all parts used.
  int prev = 0;
  for (int k = 0; k < g.n[2]; ++k)
    for (int j = 0; j < g.n[1]; ++j)
      for (int i = 0; i < g.n[0]; ++i) {
        const int o = owner[std::size_t(g.index(i, j, k))];
        EXPECT_GE(o, prev);
        EXPECT_LE(o, prev + 1);
        prev = o;
      }
  EXPECT_EQ(prev, np - 1);
  // Runs of whole cells: each part within one cell weight of the mean.
  const auto pw = part_weights(owner, w, np);
  const double mean = std::accumulate(pw.begin(), pw.end(), 0.0) / np;
  const double wmax = *std::max_element(w.begin(), w.end());
  for (double x : pw) EXPECT_LE(std::abs(x - mean), wmax);
  // More parts than cells: each cell its own part, the rest empty.
  CellGrid tiny;
  tiny.hi = {1, 1, 1};
  tiny.n = {3, 1, 1};
  const auto t = slab_partition(tiny, {1, 1, 1}, 5);
  EXPECT_EQ(t, (std::vector<int>{0, 1, 2}));
}

TEST(ParallelPartition, NoEmptyPartOnAwkwardWeights) {
  CellGrid g;
  g.hi = {1, 1, 1};
  g.n = {6, 1, 1};
  std::vector<double> w{1000, 1, 1, 1, 1, 1};  // one cell carries almost all the load
  for (int np : {2, 3, 4, 5}) {
    const auto owner = partition_cells(g, w, np);
    for (int p = 0; p < np; ++p) EXPECT_GT(std::count(owner.begin(), owner.end(), p), 0) << np;
  }
}

TEST(ParallelPartition, BadWeightsGiveCollectiveError) {
  const CellGrid g = cfd_grid();
  auto w = bed_weights(g);
  w[17] = -1.0;
  if (world_size() == 1) {
    EXPECT_THROW(partition_cells(g, w, 2), ccdm::Error);
  } else {
    EXPECT_THROW(make_partition(g, w, MPI_COMM_WORLD), ccdm::Error);  // thrown on every rank
  }
}

TEST(ParallelPartition, DemGridCellsAtLeastCutoffAndAFewDiameters) {
  Case c;
  c.domain.lo = {0, 0, 0};
  c.domain.hi = {0.2, 0.012, 0.5};
  c.species = {{"a", 0.004, 100, 0}, {"b", 0.002, 100, 0}};
  for (double cutoff : {0.005, 0.02}) {
    const CellGrid g = make_dem_grid(c, cutoff);
    const double width = std::max(cutoff, 2.5 * 0.004);
    const Vec3 h = g.spacing();
    for (int a = 0; a < 3; ++a) {
      EXPECT_GE(g.n[a], 1);
      if (g.n[a] > 1 || c.domain.hi[a] - c.domain.lo[a] >= width) {
        EXPECT_GE(h[a], width * (1 - 1e-12));
        EXPECT_LT(h[a], 2 * width);
      }
    }
    EXPECT_EQ(g.lo, c.domain.lo);
    EXPECT_EQ(g.hi, c.domain.hi);
  }
}

TEST(ParallelPartition, ImbalanceIsMaxOverMean) {
  const int p = world_size();
  const double expected = double(p) / ((p + 1) / 2.0);  // work = rank + 1
  EXPECT_DOUBLE_EQ(imbalance(world_rank() + 1.0, MPI_COMM_WORLD), expected);
  EXPECT_DOUBLE_EQ(imbalance(0.0, MPI_COMM_WORLD), 1.0);
}
