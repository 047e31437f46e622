// ParticleExchange tests against brute force: migration conserves the particle set bit for bit
// and puts every particle on its owner, in the documented order; contact history ends on the
// owners of both ids; ghosts cover every pair within the cutoff (all periodic images, thin
// axes, cells narrower than the cutoff) without duplicates; forward() refreshes ghosts
// exactly; runs are deterministic; repartition balances a bed.
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <unordered_map>

#include "ccdm/core/error.hpp"
#include "ccdm/parallel/collectives.hpp"
#include "ccdm/parallel/particle_exchange.hpp"
#include "ccdm/parallel/partitioner.hpp"
#include "test_parallel_util.hpp"

using namespace ccdm;
using namespace ccdm::parallel;
using ccdm::parallel::test::gather_all;
using ccdm::parallel::test::Gathered;
using ccdm::parallel::test::random_store;
using ccdm::parallel::test::world_rank;
using ccdm::parallel::test::world_size;

namespace {

CellGrid make_grid(Vec3 lo, Vec3 hi, std::array<int, 3> n) {
  CellGrid g;
  g.lo = lo;
  g.hi = hi;
  g.n = n;
  return g;
}

// Heavier bottom third (a bed): irregular METIS parts.
std::vector<double> bed_weights(const CellGrid& g) {
  std::vector<double> w(std::size_t(g.count()));
  for (std::int64_t c = 0; c < g.count(); ++c) {
    const auto ijk = g.ijk(c);
    w[std::size_t(c)] = 1.0 + (ijk[2] < g.n[2] / 3 ? 20.0 + ijk[0] % 3 : 1.0);
  }
  return w;
}

struct Config {
  const char* name;
  CellGrid grid;
  std::array<bool, 3> periodic;
  double cutoff;
  std::size_t n_per_rank;
};

std::vector<Config> ghost_configs() {
  const CellGrid dem = make_grid({0, 0, 0}, {1, 0.5, 2}, {8, 4, 16});
  const CellGrid cfd = make_grid({0, 0, 0}, {0.2, 0.01, 0.8}, {20, 1, 80});  // thin y: one cell
  const CellGrid fine = make_grid({-0.5, -0.5, 0}, {0.5, 0.5, 1}, {10, 10, 10});
  return {
      {"dem_walls", dem, {false, false, false}, 0.1, 300},
      {"dem_periodic_xz", dem, {true, false, true}, 0.1, 300},
      {"dem_all_periodic", dem, {true, true, true}, 0.1, 300},
      {"cfd_thin_y_walls", cfd, {false, false, false}, 0.025, 300},
      {"cfd_thin_y_periodic_xy", cfd, {true, true, false}, 0.025, 300},  // cutoff > 2 L_y
      {"fine_cells_periodic_x", fine, {true, false, false}, 0.25, 200},  // cutoff = 2.5 cells
  };
}

std::unordered_map<std::int64_t, std::size_t> index_by_id(const ParticleStore& s, std::size_t n) {
  std::unordered_map<std::int64_t, std::size_t> m;
  for (std::size_t i = 0; i < n; ++i) m.emplace(s.id[i], i);
  return m;
}

bool same_bits(const Vec3& a, const Vec3& b) { return std::memcmp(&a, &b, sizeof(Vec3)) == 0; }

Vec3 lattice_shift(const std::array<int, 3>& t, const Vec3& len) {
  Vec3 s;
  for (int a = 0; a < 3; ++a) s[a] = t[a] == 0 ? 0.0 : double(t[a]) * len[a];
  return s;
}

// Bytes of one gathered particle (field_state).
const char* bytes_of(const Gathered& g, std::size_t i) { return g.bytes.data() + i * g.bpp; }

// Expect the gathered sets a and b to hold the same particles with bit-identical state.
void expect_same_set(const Gathered& a, const Gathered& b) {
  ASSERT_EQ(a.all.size(), b.all.size());
  const auto ib = index_by_id(b.all, b.all.size());
  for (std::size_t i = 0; i < a.all.size(); ++i) {
    const auto it = ib.find(a.all.id[i]);
    ASSERT_NE(it, ib.end()) << "particle " << a.all.id[i] << " lost";
    EXPECT_EQ(std::memcmp(bytes_of(a, i), bytes_of(b, it->second), a.bpp), 0) << "particle " << a.all.id[i];
  }
}

void expect_all_on_owner(const ParticleStore& s, const Partition& p) {
  for (std::size_t i = 0; i < s.n_owned; ++i) EXPECT_EQ(p.owner_of_point(s.x[i]), world_rank()) << s.id[i];
}

Partition slab_part(const CellGrid& g, const std::vector<double>& w) {
  Partition p;
  p.grid = g;
  p.owner = slab_partition(g, w, world_size());
  p.rank = world_rank();
  p.size = world_size();
  return p;
}

// Ids expected on this rank after migrating the gathered set g0 to partition p: staying
// particles in order, then arrivals by increasing source rank, each in source order.
std::vector<std::int64_t> expected_order(const Gathered& g0, const Partition& p) {
  const int me = world_rank();
  std::vector<std::int64_t> ids;
  auto take = [&](int src) {
    for (std::size_t i = 0; i < g0.all.size(); ++i)
      if (g0.rank_of[i] == src && p.owner_of_point(g0.all.x[i]) == me) ids.push_back(g0.all.id[i]);
  };
  take(me);
  for (int src = 0; src < world_size(); ++src)
    if (src != me) take(src);
  return ids;
}

}  // namespace

TEST(ParallelExchange, MigrationRoundTripIsBitExactAndOrdered) {
  const CellGrid g = make_grid({0, 0, 0}, {1, 0.5, 2}, {8, 4, 16});
  const auto w = bed_weights(g);
  const Partition p1 = make_partition(g, w, MPI_COMM_WORLD);
  const Partition p2 = slab_part(g, std::vector<double>(std::size_t(g.count()), 1.0));
  ParticleStore s = random_store(world_rank(), 500, g.lo, g.hi, 11, /*wall_history=*/true);
  std::vector<ContactHistoryEntry> hist;
  const Gathered g0 = gather_all(s);

  ParticleExchange ex(p1, g.lo, g.hi, {false, false, false}, MPI_COMM_WORLD);
  const auto order1 = expected_order(g0, p1);
  ex.migrate(s, hist);
  EXPECT_EQ(std::vector<std::int64_t>(s.id.begin(), s.id.begin() + std::ptrdiff_t(s.n_owned)), order1);
  EXPECT_EQ(s.size(), s.n_owned);
  expect_all_on_owner(s, p1);
  const Gathered g1 = gather_all(s);
  expect_same_set(g0, g1);

  ex.set_partition(p2);
  const auto order2 = expected_order(g1, p2);
  ex.migrate(s, hist);
  EXPECT_EQ(std::vector<std::int64_t>(s.id.begin(), s.id.begin() + std::ptrdiff_t(s.n_owned)), order2);
  expect_all_on_owner(s, p2);
  expect_same_set(g0, gather_all(s));
  // Nothing moved on one rank; something moved on several.
  if (world_size() == 1) {
    EXPECT_EQ(ex.stats().particles_migrated, 0u);
  }
  EXPECT_EQ(sum(std::int64_t(ex.stats().particles_migrated), MPI_COMM_WORLD) > 0, world_size() > 1);
}

TEST(ParallelExchange, MigrationWrapsPeriodicAxes) {
  const CellGrid g = make_grid({-1, 0, 0}, {1, 0.5, 2}, {8, 4, 16});
  const Partition p = make_partition(g, bed_weights(g), MPI_COMM_WORLD);
  ParticleStore s = random_store(world_rank(), 400, g.lo, g.hi, 12, false, Vec3{0.3, 0, 0.45});
  const Gathered g0 = gather_all(s);
  ParticleExchange ex(p, g.lo, g.hi, {true, false, true}, MPI_COMM_WORLD);
  std::vector<ContactHistoryEntry> hist;
  ex.migrate(s, hist);
  expect_all_on_owner(s, p);
  for (std::size_t i = 0; i < s.n_owned; ++i)
    for (int a : {0, 2}) {
      EXPECT_GE(s.x[i][a], g.lo[a]);
      EXPECT_LT(s.x[i][a], g.hi[a]);
    }
  Gathered g1 = gather_all(s);
  ASSERT_EQ(g1.all.size(), g0.all.size());
  const auto i1 = index_by_id(g1.all, g1.all.size());
  const Vec3 len = g.hi - g.lo;
  for (std::size_t i = 0; i < g0.all.size(); ++i) {
    const std::size_t j = i1.at(g0.all.id[i]);
    const Vec3 a = g0.all.x[i], b = g1.all.x[j];
    EXPECT_EQ(a.y, b.y);
    for (int ax : {0, 2}) {
      const double t = std::round((a[ax] - b[ax]) / len[ax]);
      EXPECT_NEAR(a[ax] - t * len[ax], b[ax], 1e-12) << g0.all.id[i];
      if (a[ax] >= g.lo[ax] && a[ax] < g.hi[ax]) {
        EXPECT_EQ(a[ax], b[ax]);  // inside: untouched
      }
    }
    EXPECT_TRUE(same_bits(g0.all.v[i], g1.all.v[j]));
    EXPECT_TRUE(same_bits(g0.all.omega[i], g1.all.omega[j]));
    EXPECT_TRUE(same_bits(g0.all.fluid_force[i], g1.all.fluid_force[j]));
    EXPECT_EQ(g0.all.radius[i], g1.all.radius[j]);
    EXPECT_EQ(g0.all.species[i], g1.all.species[j]);
  }
}

TEST(ParallelExchange, HistoryEndsOnOwnersOfBothIds) {
  const int me = world_rank(), np = world_size();
  const CellGrid g = make_grid({0, 0, 0}, {1, 0.5, 2}, {8, 4, 16});
  const Partition p = make_partition(g, bed_weights(g), MPI_COMM_WORLD);
  const std::size_t n = 300;
  ParticleStore s = random_store(me, n, g.lo, g.hi, 13, false);
  auto old_owner = [](std::int64_t id) { return int(id / 1000000); };
  // The same global pair list on every rank.
  std::set<std::pair<std::int64_t, std::int64_t>> pairs;
  std::mt19937_64 rng(2024);
  while (pairs.size() < 1500) {
    const std::int64_t a = std::int64_t(rng() % std::uint64_t(np)) * 1000000 + std::int64_t(rng() % n);
    const std::int64_t b = std::int64_t(rng() % std::uint64_t(np)) * 1000000 + std::int64_t(rng() % n);
    if (a != b) pairs.insert({std::min(a, b), std::max(a, b)});
  }
  auto base = [](std::int64_t lo, std::int64_t hi) { return Vec3{lo * 1e-6, hi * 1e-6, double(lo % 97 + hi % 89)}; };
  std::vector<ContactHistoryEntry> hist;
  for (const auto& [lo, hi] : pairs) {
    if (old_owner(lo) != me && old_owner(hi) != me) continue;
    Vec3 dt = base(lo, hi);
    dt.z += old_owner(lo) == me ? 0.0 : 1.0;  // the copy on the owner of id_hi differs
    hist.push_back({lo, hi, dt});
  }
  hist.push_back({999999999, 1999999999, Vec3{1, 2, 3}});  // stale: owned by nobody
  std::shuffle(hist.begin(), hist.end(), rng);

  ParticleExchange ex(p, g.lo, g.hi, {false, false, false}, MPI_COMM_WORLD);
  ex.migrate(s, hist);
  const Gathered ga = gather_all(s);
  std::unordered_map<std::int64_t, int> new_owner;
  for (std::size_t i = 0; i < ga.all.size(); ++i) new_owner[ga.all.id[i]] = ga.rank_of[i];

  std::vector<ContactHistoryEntry> expected;
  for (const auto& [lo, hi] : pairs) {
    const int nlo = new_owner.at(lo), nhi = new_owner.at(hi);
    if (nlo != me && nhi != me) continue;
    Vec3 dt = base(lo, hi);
    if (nlo != me && old_owner(hi) != old_owner(lo)) dt.z += 1.0;  // only the id_hi side's copy arrives
    expected.push_back({lo, hi, dt});
  }
  ASSERT_EQ(hist.size(), expected.size());
  for (std::size_t k = 0; k < hist.size(); ++k) {
    EXPECT_EQ(hist[k].id_lo, expected[k].id_lo);
    EXPECT_EQ(hist[k].id_hi, expected[k].id_hi);
    EXPECT_TRUE(same_bits(hist[k].delta_t, expected[k].delta_t)) << hist[k].id_lo << " " << hist[k].id_hi;
  }
  EXPECT_GT(hist.size(), 0u);
}

namespace {

// Brute-force ghost check for one configuration; returns the number of pairs that needed a
// ghost (summed over ranks).
std::int64_t check_ghosts(const Config& cfg) {
  const int me = world_rank();
  const CellGrid& g = cfg.grid;
  const Vec3 len = g.hi - g.lo;
  const double c = cfg.cutoff;
  const Partition part = make_partition(g, bed_weights(g), MPI_COMM_WORLD);
  ParticleExchange ex(part, g.lo, g.hi, cfg.periodic, MPI_COMM_WORLD);
  ParticleStore s = random_store(me, cfg.n_per_rank, g.lo, g.hi, 21, false);
  std::vector<ContactHistoryEntry> hist;
  ex.migrate(s, hist);
  const std::size_t n_owned = s.n_owned;
  ex.build_ghosts(s, c);
  EXPECT_EQ(s.n_owned, n_owned);
  const Gathered ga = gather_all(s);
  const auto gidx = index_by_id(ga.all, ga.all.size());
  const auto own = index_by_id(s, s.n_owned);

  // Ghosts: no duplicates, never an unshifted copy of an owned particle, fields = owner's,
  // position = owner's + a lattice shift, source rank = owner, near one of my cells.
  std::map<std::int64_t, std::vector<std::size_t>> ghosts_of;
  std::vector<std::array<int, 3>> ghost_t(s.n_ghost());
  const auto& nb = ex.neighbour_ranks();
  EXPECT_TRUE(std::find(nb.begin(), nb.end(), me) == nb.end());
  const Vec3 h = g.spacing();
  for (std::size_t k = s.n_owned; k < s.size(); ++k) {
    ghosts_of[s.id[k]].push_back(k);
    const auto it = gidx.find(s.id[k]);
    EXPECT_NE(it, gidx.end());
    if (it == gidx.end()) continue;
    const std::size_t j = it->second;
    const int src = ga.rank_of[j];
    EXPECT_EQ(ex.ghost_source(k - s.n_owned), src);
    EXPECT_TRUE(src == me || std::find(nb.begin(), nb.end(), src) != nb.end());
    std::array<int, 3> t{};
    for (int a = 0; a < 3; ++a) {
      t[a] = int(std::lround((s.x[k][a] - ga.all.x[j][a]) / len[a]));
      if (!cfg.periodic[a]) {
        EXPECT_EQ(t[a], 0);
      }
    }
    ghost_t[k - s.n_owned] = t;
    EXPECT_TRUE(same_bits(s.x[k], ga.all.x[j] + lattice_shift(t, len)));
    EXPECT_TRUE(same_bits(s.v[k], ga.all.v[j]));
    EXPECT_TRUE(same_bits(s.omega[k], ga.all.omega[j]));
    EXPECT_EQ(s.radius[k], ga.all.radius[j]);
    EXPECT_EQ(s.inv_mass[k], ga.all.inv_mass[j]);
    EXPECT_EQ(s.inv_inertia[k], ga.all.inv_inertia[j]);
    EXPECT_EQ(s.species[k], ga.all.species[j]);
    if (src == me) {
      EXPECT_NE(t, (std::array<int, 3>{0, 0, 0})) << "unshifted ghost of an owned particle";
    }
    // Not a useless ghost: its box meets a cell of mine.
    std::array<int, 3> i0{}, i1{};
    for (int a = 0; a < 3; ++a) {
      i0[a] = std::clamp(int(std::floor((s.x[k][a] - 1.001 * c - g.lo[a]) / h[a])), 0, g.n[a] - 1);
      i1[a] = std::clamp(int(std::floor((s.x[k][a] + 1.001 * c - g.lo[a]) / h[a])), 0, g.n[a] - 1);
    }
    bool near_mine = false;
    for (int kk = i0[2]; kk <= i1[2] && !near_mine; ++kk)
      for (int jj = i0[1]; jj <= i1[1] && !near_mine; ++jj)
        for (int ii = i0[0]; ii <= i1[0] && !near_mine; ++ii)
          near_mine = part.owner[std::size_t(g.index(ii, jj, kk))] == me;
    EXPECT_TRUE(near_mine) << "ghost " << s.id[k] << " far from every cell of rank " << me;
  }
  for (const auto& [id, slots] : ghosts_of)
    for (std::size_t a = 0; a < slots.size(); ++a)
      for (std::size_t b = a + 1; b < slots.size(); ++b)
        EXPECT_FALSE(same_bits(s.x[slots[a]], s.x[slots[b]])) << "duplicate ghost of " << id;

  // Brute force over all pairs and periodic images: the owner of i holds j at the image.
  std::int64_t needed = 0, missing = 0;
  for (std::size_t i = 0; i < s.n_owned; ++i) {
    const Vec3 xi = s.x[i];
    for (std::size_t j = 0; j < ga.all.size(); ++j) {
      const Vec3 xj = ga.all.x[j];
      std::array<int, 3> tlo{}, thi{};
      for (int a = 0; a < 3; ++a) {
        if (!cfg.periodic[a]) continue;
        const double d = xi[a] - xj[a];
        tlo[a] = int(std::floor((d - c) / len[a])) - 1;
        thi[a] = int(std::ceil((d + c) / len[a])) + 1;
      }
      std::array<int, 3> t{};
      for (t[2] = tlo[2]; t[2] <= thi[2]; ++t[2])
        for (t[1] = tlo[1]; t[1] <= thi[1]; ++t[1])
          for (t[0] = tlo[0]; t[0] <= thi[0]; ++t[0]) {
            const bool unshifted = t == std::array<int, 3>{0, 0, 0};
            if (unshifted && ga.all.id[j] == s.id[i]) continue;
            const Vec3 pj = xj + lattice_shift(t, len);
            if (norm(xi - pj) > c) continue;
            if (unshifted && own.count(ga.all.id[j])) continue;  // owned here
            ++needed;
            bool found = false;
            const auto it = ghosts_of.find(ga.all.id[j]);
            if (it != ghosts_of.end())
              for (std::size_t k : it->second) found = found || same_bits(s.x[k], pj);
            if (!found) ++missing;
          }
    }
  }
  EXPECT_EQ(missing, 0) << cfg.name << ": pairs within the cutoff without a ghost";

  // forward(): move owned particles, new velocities; ghosts follow exactly.
  std::mt19937_64 rng(77 + std::uint64_t(me));
  std::uniform_real_distribution<double> u(-1, 1);
  for (std::size_t i = 0; i < s.n_owned; ++i) {
    s.x[i] += Vec3{u(rng), u(rng), u(rng)} * (0.1 * c);
    s.v[i] = Vec3{u(rng), u(rng), u(rng)};
    s.omega[i] = Vec3{u(rng), u(rng), u(rng)} * 50.0;
  }
  const std::vector<std::int64_t> ids_before(s.id.begin(), s.id.end());
  const ExchangeStats st0 = ex.stats();
  ex.forward(s);
  const ExchangeStats st1 = ex.stats();
  ex.forward(s);  // idempotent, persistent requests reusable
  EXPECT_EQ(std::vector<std::int64_t>(s.id.begin(), s.id.end()), ids_before);
  const Gathered gb = gather_all(s);
  const auto bidx = index_by_id(gb.all, gb.all.size());
  for (std::size_t k = s.n_owned; k < s.size(); ++k) {
    const std::size_t j = bidx.at(s.id[k]);
    EXPECT_TRUE(same_bits(s.x[k], gb.all.x[j] + lattice_shift(ghost_t[k - s.n_owned], len)));
    EXPECT_TRUE(same_bits(s.v[k], gb.all.v[j]));
    EXPECT_TRUE(same_bits(s.omega[k], gb.all.omega[j]));
  }

  // reverse_forces(): every ghost's force and torque is added to its owner exactly once.
  for (std::size_t i = 0; i < s.n_owned; ++i) s.f[i] = s.torque[i] = Vec3{};
  for (std::size_t k = s.n_owned; k < s.size(); ++k) {
    s.f[k] = Vec3{1.0, 0.0, 0.0};
    s.torque[k] = Vec3{0.0, 0.5, 0.0};
  }
  ex.reverse_forces(s);
  std::vector<std::int64_t> my_ghost_ids(s.id.begin() + std::ptrdiff_t(s.n_owned), s.id.end());
  int ng = int(my_ghost_ids.size());
  const int np = world_size();
  std::vector<int> counts(static_cast<std::size_t>(np)), displ(static_cast<std::size_t>(np) + 1, 0);
  MPI_Allgather(&ng, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
  for (int r = 0; r < np; ++r) displ[std::size_t(r) + 1] = displ[std::size_t(r)] + counts[std::size_t(r)];
  std::vector<std::int64_t> all_ghost_ids(static_cast<std::size_t>(displ.back()));
  MPI_Allgatherv(my_ghost_ids.data(), ng, MPI_INT64_T, all_ghost_ids.data(), counts.data(), displ.data(), MPI_INT64_T,
                 MPI_COMM_WORLD);
  std::unordered_map<std::int64_t, int> copies;
  for (auto id : all_ghost_ids) ++copies[id];
  // forward() is neighbour-only: at most one message per neighbour rank, and exactly the
  // position, velocity and angular velocity of my particles' ghosts on other ranks.
  EXPECT_LE(st1.messages_sent - st0.messages_sent, nb.size());
  std::uint64_t remote_copies = 0;
  for (int r = 0; r < np; ++r) {
    if (r == me) continue;
    for (int q = displ[std::size_t(r)]; q < displ[std::size_t(r) + 1]; ++q)
      remote_copies += own.count(all_ghost_ids[std::size_t(q)]);
  }
  EXPECT_EQ(st1.forward_bytes - st0.forward_bytes, remote_copies * 3 * sizeof(Vec3));
  for (std::size_t i = 0; i < s.n_owned; ++i) {
    const auto it = copies.find(s.id[i]);
    const double n = it == copies.end() ? 0.0 : double(it->second);
    EXPECT_EQ(s.f[i].x, n) << s.id[i];
    EXPECT_EQ(s.torque[i].y, 0.5 * n) << s.id[i];
    EXPECT_EQ(s.f[i].y, 0.0);
  }
  return sum(needed, MPI_COMM_WORLD);
}

}  // namespace

TEST(ParallelExchange, GhostsMatchBruteForce) {
  for (const auto& cfg : ghost_configs()) {
    SCOPED_TRACE(cfg.name);
    const std::int64_t needed = check_ghosts(cfg);
    const bool any_periodic = cfg.periodic[0] || cfg.periodic[1] || cfg.periodic[2];
    if (world_size() > 1 || any_periodic) {
      EXPECT_GT(needed, 0) << "vacuous test";
    }
  }
}

TEST(ParallelExchange, ForwardBeforeBuildThrows) {
  const CellGrid g = make_grid({0, 0, 0}, {1, 1, 1}, {4, 4, 4});
  ParticleExchange ex(make_partition(g, bed_weights(g), MPI_COMM_WORLD), g.lo, g.hi, {false, false, false},
                      MPI_COMM_WORLD);
  ParticleStore s = random_store(world_rank(), 10, g.lo, g.hi, 5, false);
  EXPECT_THROW(ex.forward(s), ccdm::Error);
  EXPECT_THROW(ex.reverse_forces(s), ccdm::Error);
  // build_ghosts before migrate: particles are not on their owners (with several ranks), an
  // error on every rank; afterwards the exchange still works.
  if (world_size() > 1) {
    EXPECT_THROW(ex.build_ghosts(s, 0.1), ccdm::Error);
  }
  std::vector<ContactHistoryEntry> hist;
  ex.migrate(s, hist);
  ex.build_ghosts(s, 0.3);
  ex.forward(s);
  EXPECT_EQ(sum(std::int64_t(s.n_owned), MPI_COMM_WORLD), 10 * world_size());
}

TEST(ParallelExchange, TwoRunsGiveIdenticalStores) {
  const Config cfg = ghost_configs()[4];
  auto run = [&] {
    ParticleExchange ex(make_partition(cfg.grid, bed_weights(cfg.grid), MPI_COMM_WORLD), cfg.grid.lo, cfg.grid.hi,
                        cfg.periodic, MPI_COMM_WORLD);
    ParticleStore s = random_store(world_rank(), 300, cfg.grid.lo, cfg.grid.hi, 31, true);
    std::vector<ContactHistoryEntry> hist;
    ex.migrate(s, hist);
    ex.build_ghosts(s, cfg.cutoff);
    ex.forward(s);
    return s;
  };
  ParticleStore a = run(), b = run();
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.n_owned, b.n_owned);
  std::vector<char> pa, pb;
  for (std::size_t i = 0; i < a.size(); ++i) {
    a.pack(i, field_state | field_ghost, pa);
    b.pack(i, field_state | field_ghost, pb);
  }
  EXPECT_EQ(pa, pb);
}

TEST(ParallelExchange, RepartitionBalancesABed) {
  const CellGrid g = make_grid({0, 0, 0}, {1, 0.5, 2}, {8, 4, 16});
  // Uniform-volume slabs along z, particles only in the bottom quarter.
  ParticleExchange ex(slab_part(g, std::vector<double>(std::size_t(g.count()), 1.0)), g.lo, g.hi, {false, false, false},
                      MPI_COMM_WORLD);
  ParticleStore s = random_store(world_rank(), 400, g.lo, g.hi, 41, false);
  for (std::size_t i = 0; i < s.n_owned; ++i) s.x[i].z *= 0.25;
  std::vector<ContactHistoryEntry> hist;
  ex.migrate(s, hist);
  const double before = imbalance(double(s.n_owned), MPI_COMM_WORLD);
  const std::int64_t total = sum(std::int64_t(s.n_owned), MPI_COMM_WORLD);
  const auto w = particle_cell_weights(g, s, 0.1, MPI_COMM_WORLD);
  EXPECT_NEAR(std::accumulate(w.begin(), w.end(), 0.0), double(total) + 0.1 * double(g.count()), 1e-9 * double(total));
  const Partition& p = repartition(ex, s, hist, w);
  const double after = imbalance(double(s.n_owned), MPI_COMM_WORLD);
  EXPECT_EQ(sum(std::int64_t(s.n_owned), MPI_COMM_WORLD), total);
  expect_all_on_owner(s, p);
  if (world_size() > 1) {
    EXPECT_GT(before, 1.5);
    EXPECT_LT(after, 1.15);
  }
  ex.build_ghosts(s, 0.1);
  ex.forward(s);
}
