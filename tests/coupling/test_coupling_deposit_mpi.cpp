// Deposit across ranks (real MPI, 1/2/4 ranks): particles near and across rank boundaries (and
// cell boundaries, corners and walls) deposit into owned and ghost cells, the ghost sums go to
// their owners through the CellHalo (PetscSF reduce) and back (PetscSF bcast), as the driver
// does. Checked: the total deposited particle volume equals the sum of the particle volumes to
// 1e-12 relative; every cell field (voidage, solid volume, count, beta, u_s) equals the serial
// computation of the same particles on one rank to round-off; with more than one rank some
// particles really straddle a rank boundary (their weight rows reach ghost cells), and no
// weight was folded (the halo is wide enough). Grids: 3D (three-cut spheres) and quasi-2D,
// slab and irregular partitions, a periodic axis.
#include <gtest/gtest.h>
#include <mpi.h>

#include <random>

#include "../mpi/test_gas_common.hpp"
#include "ccdm/coupling/coupling.hpp"

namespace ccdm::gas::test {
namespace {

const auto* const petsc_env = ::testing::AddGlobalTestEnvironment(new PetscEnvironment);

struct Particles {
  std::vector<Vec3> x, v;
  std::vector<double> r;
};

// The same set on every rank: random particles of three sizes plus particles centred on cell
// faces, edges and corners (every rank boundary of any partition is a cell face), nudged so
// their home cell is well defined, and some beyond the walls.
Particles make_particles(const CellGrid& g) {
  Particles P;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const Vec3 h = g.spacing();
  const double radii[3] = {0.5e-3, 1.0e-3, 2.0e-3};
  auto add = [&](const Vec3& x, double r) {
    P.x.push_back(x);
    P.r.push_back(r);
    P.v.push_back({U(rng) - 0.5, 0.2 * (U(rng) - 0.5), U(rng) - 0.5});
  };
  for (int p = 0; p < 1500; ++p)
    add({g.lo[0] + (g.hi[0] - g.lo[0]) * U(rng), g.lo[1] + (g.hi[1] - g.lo[1]) * U(rng),
         g.lo[2] + (g.hi[2] - g.lo[2]) * U(rng)},
        radii[p % 3]);
  int q = 0;
  for (int k = 1; k < g.n[2]; ++k)
    for (int j = 0; j <= g.n[1]; ++j)
      for (int i = 0; i <= g.n[0]; ++i, ++q) {
        const double dx = (q % 2 ? 1 : -1) * 1e-5, dz = (q % 3 ? 1 : -1) * 1e-5;
        Vec3 x{g.lo[0] + i * h[0] + dx, g.lo[1] + (j + 0.5 * (q % 2)) * h[1], g.lo[2] + k * h[2] + dz};
        for (int a = 0; a < 3; ++a) x[a] = std::clamp(x[a], g.lo[a] + 1e-6, g.hi[a] - 1e-6);
        add(x, radii[q % 3]);
      }
  add({g.lo[0] - 2e-4, g.lo[1] + 1e-4, g.lo[2] + 3e-4}, 1e-3);  // beyond walls: clamped home
  add({g.hi[0] + 2e-4, g.hi[1], g.hi[2] - 1e-4}, 0.5e-3);
  return P;
}

ParticleStore store_of(const Particles& P, const std::vector<std::size_t>& pick) {
  ParticleStore s;
  s.resize(pick.size());
  s.n_owned = pick.size();
  for (std::size_t i = 0; i < pick.size(); ++i) {
    s.id[i] = std::int64_t(pick[i]);
    s.x[i] = P.x[pick[i]];
    s.v[i] = P.v[pick[i]];
    s.radius[i] = P.r[pick[i]];
  }
  return s;
}

// A smooth previous gas field of global cell g.
double eps_of(const CellGrid& g, std::int64_t c) {
  const auto ijk = g.ijk(c);
  return 0.45 + 0.5 * std::abs(std::sin(0.7 * ijk[0] + 0.3 * ijk[1] + 0.2 * ijk[2]));
}
Vec3 u_of(const CellGrid& g, std::int64_t c) {
  const auto ijk = g.ijk(c);
  return {0.3 * std::cos(0.5 * ijk[0]), 0.1 * std::sin(ijk[1] + 0.0), 1.0 + 0.05 * ijk[2]};
}

struct Global {
  std::vector<double> eps, sv, count, beta;
  std::vector<Vec3> us;
};

// deposit + halo sums + cell fields on `map`; owned values scattered into global arrays.
Global run(const coupling::CellMap& map, const std::vector<std::int64_t>& global_of_local,
           const parallel::CellHalo* halo, const ParticleStore& store, std::size_t* n_folded, std::size_t* n_straddle) {
  using namespace coupling;
  const CellGrid& g = map.grid;
  CouplingParams P;
  P.formulation = Formulation::A_surface;  // every moment deposited
  P.voidage = VoidageMethod::divided;
  Coupling c(P, make_drag_law(DragLaw::di_felice, P.rho_g, P.mu, DiFeliceForm::feng2004));
  std::vector<double> eps(map.n_local), dm(map.n_local, 0.0);
  std::vector<Vec3> u(map.n_local);
  for (std::size_t l = 0; l < map.n_local; ++l) {
    eps[l] = eps_of(g, global_of_local[l]);
    u[l] = u_of(g, global_of_local[l]);
  }
  CellMoments m;
  deposit(c, store, map, PreviousField{eps.data(), u.data(), dm.data()}, m);
  *n_folded = c.weights.n_folded;
  *n_straddle = 0;
  for (std::size_t p = 0; p < c.weights.size(); ++p)
    for (auto e = c.weights.offset[p]; e < c.weights.offset[p + 1]; ++e)
      if (std::size_t(c.weights.cell[e]) >= map.n_owned) {
        ++*n_straddle;
        break;
      }
  if (halo)
    m.for_each_field([&](const char*, double* data, int k) {
      halo->reduce_to_owners(data, k);
      halo->update_ghosts(data, k);
    });
  CellFields f;
  cell_fields(c, m, map, u.data(), f);
  Global G;
  const std::size_t nc = std::size_t(g.count());
  G.eps.assign(nc, 0.0);
  G.sv.assign(nc, 0.0);
  G.count.assign(nc, 0.0);
  G.beta.assign(nc, 0.0);
  G.us.assign(nc, Vec3{});
  for (std::size_t l = 0; l < map.n_owned; ++l) {
    const auto gc = std::size_t(global_of_local[l]);
    G.eps[gc] = f.eps[l];
    G.sv[gc] = f.solid_volume[l];
    G.count[gc] = f.count[l];
    G.beta[gc] = f.beta[l];
    G.us[gc] = f.u_s[l];
  }
  return G;
}

void allsum(std::vector<double>& v) {
  MPI_Allreduce(MPI_IN_PLACE, v.data(), int(v.size()), MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
}

double max_abs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

void check(const CellGrid& g, const Partition& part, std::array<bool, 3> periodic) {
  const int rank = comm_rank(MPI_COMM_WORLD), size = comm_size(MPI_COMM_WORLD);
  const Particles P = make_particles(g);
  // this rank's particles: those whose centre cell it owns
  std::vector<std::size_t> mine, all;
  for (std::size_t p = 0; p < P.x.size(); ++p) {
    all.push_back(p);
    const auto ijk = g.ijk_of(P.x[p]);
    if (part.owner[std::size_t(g.index(ijk[0], ijk[1], ijk[2]))] == rank) mine.push_back(p);
  }
  parallel::CellHalo halo(part, 2, MPI_COMM_WORLD, periodic);
  std::vector<int> lg(std::size_t(g.count()));
  for (std::int64_t c = 0; c < g.count(); ++c) lg[std::size_t(c)] = halo.local_of_global(c);
  coupling::CellMap map;
  map.grid = g;
  map.local_of_global = lg.data();
  map.n_local = std::size_t(halo.n_local());
  map.n_owned = std::size_t(halo.n_owned());
  map.periodic = periodic;
  std::size_t folded = 0, straddle = 0;
  Global G = run(map, halo.global_of_local(), &halo, store_of(P, mine), &folded, &straddle);
  for (auto* v : {&G.eps, &G.sv, &G.count, &G.beta}) allsum(*v);
  MPI_Allreduce(MPI_IN_PLACE, &G.us.data()->x, int(3 * G.us.size()), MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
  unsigned long long counts[2] = {folded, straddle};
  MPI_Allreduce(MPI_IN_PLACE, counts, 2, MPI_UNSIGNED_LONG_LONG, MPI_SUM, MPI_COMM_WORLD);
  EXPECT_EQ(counts[0], 0u) << "weights folded: the halo misses cells a particle overlaps";
  if (size > 1) {
    EXPECT_GT(counts[1], 20u) << "too few particles straddle a rank boundary";
  }

  // total volume, to round-off
  double vsum = 0, dep = 0;
  for (double r : P.r) vsum += 4.0 / 3.0 * coupling::pi * r * r * r;
  for (double v : G.sv) dep += v;
  EXPECT_NEAR(dep, vsum, 1e-12 * vsum) << "deposited volume differs from the particle volume";

  // the same fields as one rank holding every particle and cell
  const coupling::CellMap serial = coupling::CellMap::serial(g, periodic);
  std::vector<std::int64_t> ident(std::size_t(g.count()));
  for (std::int64_t c = 0; c < g.count(); ++c) ident[std::size_t(c)] = c;
  std::size_t f1 = 0, s1 = 0;
  const Global S = run(serial, ident, nullptr, store_of(P, all), &f1, &s1);
  auto same = [&](const std::vector<double>& a, const std::vector<double>& b, const char* what) {
    const double scale = std::max(max_abs(b), 1e-300);
    double worst = 0;
    for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(a[i] - b[i]) / scale);
    EXPECT_LE(worst, 1e-12) << what << ": parallel differs from serial (ranks " << size << ")";
  };
  same(G.eps, S.eps, "voidage");
  same(G.sv, S.sv, "solid volume");
  same(G.count, S.count, "count");
  same(G.beta, S.beta, "beta");
  std::vector<double> a(3 * G.us.size()), b(3 * G.us.size());
  for (std::size_t i = 0; i < G.us.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      a[3 * i + std::size_t(k)] = G.us[i][k];
      b[3 * i + std::size_t(k)] = S.us[i][k];
    }
  same(a, b, "u_s");
}

TEST(CouplingDepositMpi, ThreeDSlabs) {
  const CellGrid g = make_grid({0, 0, 0}, {8 * 3.25e-3, 3 * 3.25e-3, 12 * 3.25e-3}, {8, 3, 12});
  check(g, slab_partition(g, MPI_COMM_WORLD), {false, false, false});
}

TEST(CouplingDepositMpi, ThreeDIrregularPeriodicX) {
  const CellGrid g = make_grid({0, 0, 0}, {8 * 3.25e-3, 3 * 3.25e-3, 12 * 3.25e-3}, {8, 3, 12});
  check(g, irregular_partition(g, MPI_COMM_WORLD), {true, false, false});
}

TEST(CouplingDepositMpi, QuasiTwoDIrregular) {
  const CellGrid g = make_grid({0, 0, 0}, {12 * 3.25e-3, 8.1e-3, 16 * 3.25e-3}, {12, 1, 16});
  check(g, irregular_partition(g, MPI_COMM_WORLD), {false, false, false});
}

}  // namespace
}  // namespace ccdm::gas::test
