// CellHalo: ghost sets against a brute-force construction, update_ghosts copies owner values,
// reduce_to_owners sums every rank's contribution into the owner (periodic wrap included).
#include <set>

#include "test_gas_common.hpp"

namespace ccdm::gas::test {
namespace {

// The halo's transport is a PetscSF: PETSc up for the whole binary.
const auto* const petsc_env = ::testing::AddGlobalTestEnvironment(new PetscEnvironment);

// Brute force: the cells within `w` (with wrap) of cells owned by rank r, owned elsewhere.
std::set<std::int64_t> ghost_set(const Partition& p, int r, int w, std::array<bool, 3> per) {
  std::set<std::int64_t> s;
  const auto& g = p.grid;
  for (std::int64_t c = 0; c < g.count(); ++c) {
    if (p.owner[std::size_t(c)] == r) continue;
    const auto a = g.ijk(c);
    bool near = false;
    for (std::int64_t o = 0; o < g.count() && !near; ++o) {
      if (p.owner[std::size_t(o)] != r) continue;
      const auto b = g.ijk(o);
      bool ok = true;
      for (int d = 0; d < 3 && ok; ++d) {
        int diff = std::abs(a[std::size_t(d)] - b[std::size_t(d)]);
        if (per[std::size_t(d)]) diff = std::min(diff, g.n[std::size_t(d)] - diff);
        ok = diff <= w;
      }
      near = ok;
    }
    if (near) s.insert(c);
  }
  return s;
}

void check_halo(const Partition& part, int w, std::array<bool, 3> per) {
  MPI_Comm comm = MPI_COMM_WORLD;
  parallel::CellHalo halo(part, w, comm, per);
  const int rank = comm_rank(comm), size = comm_size(comm);
  // owned cells in ascending order, ghosts exactly the brute-force set
  std::vector<std::int64_t> owned;
  for (std::int64_t c = 0; c < part.grid.count(); ++c)
    if (part.owner[std::size_t(c)] == rank) owned.push_back(c);
  ASSERT_EQ(halo.n_owned(), int(owned.size()));
  for (int l = 0; l < halo.n_owned(); ++l) EXPECT_EQ(halo.global_of_local(l), owned[std::size_t(l)]);
  const auto gs = ghost_set(part, rank, w, per);
  ASSERT_EQ(halo.n_local() - halo.n_owned(), int(gs.size()));
  int l = halo.n_owned();
  for (auto g : gs) {
    EXPECT_EQ(halo.global_of_local(l), g);
    EXPECT_EQ(halo.local_of_global(g), l);
    ++l;
  }
  // packed numbering is a bijection onto 0..N-1, contiguous per rank
  std::vector<int> seen(std::size_t(part.grid.count()), 0);
  for (std::int64_t g = 0; g < part.grid.count(); ++g) {
    const auto q = halo.packed_of_global(g);
    ASSERT_GE(q, halo.packed_offset(part.owner[std::size_t(g)]));
    ASSERT_LT(q, halo.packed_offset(part.owner[std::size_t(g)] + 1));
    seen[std::size_t(q)]++;
  }
  for (int v : seen) EXPECT_EQ(v, 1);

  // update_ghosts: value = f(global) on owners, garbage on ghosts before
  std::vector<double> a(std::size_t(halo.n_local()) * 2, -1.0);
  for (int c = 0; c < halo.n_owned(); ++c) {
    a[std::size_t(c) * 2] = double(halo.global_of_local(c));
    a[std::size_t(c) * 2 + 1] = 0.5 * double(halo.global_of_local(c)) + 3;
  }
  halo.update_ghosts(a, 2);
  for (int c = 0; c < halo.n_local(); ++c) {
    EXPECT_EQ(a[std::size_t(c) * 2], double(halo.global_of_local(c)));
    EXPECT_EQ(a[std::size_t(c) * 2 + 1], 0.5 * double(halo.global_of_local(c)) + 3);
  }
  // reduce_to_owners: every rank puts (rank + 1) * (g + 1) on each of its local cells; the owner
  // ends with the sum over the ranks that hold the cell.
  std::vector<Vec3> v(std::size_t(halo.n_local()));
  for (int c = 0; c < halo.n_local(); ++c) {
    const double g = double(halo.global_of_local(c));
    v[std::size_t(c)] = {(rank + 1) * (g + 1), 1.0, -g};
  }
  halo.reduce_to_owners(v);
  std::vector<std::set<std::int64_t>> ghosts_of(static_cast<std::size_t>(size));
  for (int r = 0; r < size; ++r) ghosts_of[std::size_t(r)] = ghost_set(part, r, w, per);
  for (int c = 0; c < halo.n_owned(); ++c) {
    const std::int64_t g = halo.global_of_local(c);
    double ex = (rank + 1) * double(g + 1), cnt = 1;
    for (int r = 0; r < size; ++r)
      if (ghosts_of[std::size_t(r)].count(g)) {
        ex += (r + 1) * double(g + 1);
        cnt += 1;
      }
    EXPECT_EQ(v[std::size_t(c)].x, ex) << "cell " << g;
    EXPECT_EQ(v[std::size_t(c)].y, cnt) << "cell " << g;
    EXPECT_EQ(v[std::size_t(c)].z, -double(g) * cnt) << "cell " << g;
  }
  for (int c = halo.n_owned(); c < halo.n_local(); ++c) EXPECT_EQ(v[std::size_t(c)].x, 0.0);
}

TEST(GasCellHalo, SlabWidth1) {
  const auto g = make_grid({0, 0, 0}, {1, 1, 1}, {5, 1, 12});
  check_halo(slab_partition(g, MPI_COMM_WORLD), 1, {false, false, false});
}

TEST(GasCellHalo, Irregular3DPeriodicWidth1) {
  const auto g = make_grid({0, 0, 0}, {1, 1, 1}, {6, 4, 10});
  check_halo(irregular_partition(g, MPI_COMM_WORLD), 1, {true, false, true});
}

TEST(GasCellHalo, IrregularWidth2) {
  const auto g = make_grid({0, 0, 0}, {1, 1, 1}, {7, 3, 9});
  check_halo(irregular_partition(g, MPI_COMM_WORLD), 2, {false, true, false});
}

}  // namespace
}  // namespace ccdm::gas::test
