// The kernels on a decomposed grid: two "ranks" with one ghost layer each, halo sums done by
// hand as the driver would (owners += ghosts, then ghosts = owners), must reproduce the serial
// result particle by particle. No MPI: the decomposition is simulated in one process.
#include <gtest/gtest.h>

#include <random>

#include "ccdm/coupling/coupling.hpp"
#include "test_coupling_util.hpp"

using namespace ccdm;
using namespace ccdm::coupling;
using namespace ccdm::coupling::test;

namespace {

struct Rank {
  std::vector<std::int64_t> cells;  // local -> global (owned first, then ghosts)
  std::vector<int> lg;              // global -> local
  std::size_t n_owned = 0;
  ParticleStore store;
  std::vector<std::size_t> global_particle;  // local particle -> serial index
  CellMap map;
};

void halo_sum(std::vector<Rank>& ranks, std::vector<CellMoments>& m, const std::vector<int>& owner) {
  // owners += ghosts
  for (std::size_t r = 0; r < ranks.size(); ++r) {
    for (std::size_t l = ranks[r].n_owned; l < ranks[r].cells.size(); ++l) {
      const std::int64_t g = ranks[r].cells[l];
      Rank& o = ranks[owner[g]];
      const int lo = o.lg[g];
      std::vector<std::pair<double*, int>> src, dst;
      m[r].for_each_field([&](const char*, double* d, int k) { src.push_back({d, k}); });
      m[owner[g]].for_each_field([&](const char*, double* d, int k) { dst.push_back({d, k}); });
      for (std::size_t f = 0; f < src.size(); ++f)
        for (int k = 0; k < src[f].second; ++k)
          dst[f].first[lo * src[f].second + k] += src[f].first[l * src[f].second + k];
    }
  }
  // ghosts = owners
  for (std::size_t r = 0; r < ranks.size(); ++r) {
    for (std::size_t l = ranks[r].n_owned; l < ranks[r].cells.size(); ++l) {
      const std::int64_t g = ranks[r].cells[l];
      const int lo = ranks[owner[g]].lg[g];
      std::vector<std::pair<double*, int>> src, dst;
      m[owner[g]].for_each_field([&](const char*, double* d, int k) { src.push_back({d, k}); });
      m[r].for_each_field([&](const char*, double* d, int k) { dst.push_back({d, k}); });
      for (std::size_t f = 0; f < src.size(); ++f)
        for (int k = 0; k < src[f].second; ++k)
          dst[f].first[l * src[f].second + k] = src[f].first[lo * src[f].second + k];
    }
  }
}

}  // namespace

TEST(CouplingDecomposition, TwoRanksMatchSerial) {
  const CellGrid grid{{0, 0, 0}, {0.013, 0.0081, 0.013}, {4, 1, 4}};
  const std::int64_t nc = grid.count();
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  // serial particles, velocities and gas fields
  const int np = 200;
  ParticleStore serial;
  serial.resize(np);
  serial.n_owned = np;
  for (int p = 0; p < np; ++p) {
    const double d = p % 4 ? 1e-3 : 2e-3;
    serial.id[p] = p;
    serial.radius[p] = 0.5 * d;
    serial.inv_mass[p] = 1.0 / (rho_p * sphere_volume(d));
    serial.x[p] = {0.013 * U(rng), 0.0081 * U(rng), 0.013 * U(rng)};
    serial.v[p] = {U(rng) - 0.5, 0.0, U(rng) - 0.5};
  }
  std::vector<Vec3> u_g(nc), gp_g(nc);
  for (std::int64_t c = 0; c < nc; ++c) {
    u_g[c] = {U(rng) - 0.5, 0.0, 1.0 + U(rng)};
    gp_g[c] = {50 * (U(rng) - 0.5), 0.0, -4000 * U(rng)};
  }
  // ownership: columns i < 2 -> rank 0, else rank 1; ghosts: the neighbouring column
  std::vector<int> owner(nc);
  for (std::int64_t c = 0; c < nc; ++c) owner[c] = grid.ijk(c)[0] < 2 ? 0 : 1;
  std::vector<Rank> ranks(2);
  for (int r = 0; r < 2; ++r) {
    Rank& R = ranks[r];
    R.lg.assign(nc, -1);
    for (std::int64_t c = 0; c < nc; ++c)
      if (owner[c] == r) R.lg[c] = int(R.cells.size()), R.cells.push_back(c);
    R.n_owned = R.cells.size();
    const int ghost_col = r == 0 ? 2 : 1;
    for (std::int64_t c = 0; c < nc; ++c)
      if (grid.ijk(c)[0] == ghost_col) R.lg[c] = int(R.cells.size()), R.cells.push_back(c);
    R.map.grid = grid;
    R.map.local_of_global = R.lg.data();
    R.map.n_local = R.cells.size();
    R.map.n_owned = R.n_owned;
  }
  for (int p = 0; p < np; ++p) {
    Rank& R = ranks[owner[grid.cell_of(serial.x[p])]];
    const std::size_t k = R.store.size();
    R.store.resize(k + 1);
    R.store.n_owned = k + 1;
    R.store.copy_particle(k, serial, std::size_t(p));
    R.global_particle.push_back(std::size_t(p));
  }
  for (Formulation form : {Formulation::B, Formulation::A_surface}) {
    for (int scheme : {3, 2}) {
      CouplingParams P;
      P.formulation = form;
      P.scheme = scheme;
      P.voidage = VoidageMethod::divided;
      // serial reference
      const CellMap smap = CellMap::serial(grid);
      Coupling cs(P, DiFelice{rho_g, mu, DiFeliceForm::original});
      CellMoments ms;
      CellFields fs;
      CellForces fo;
      deposit(cs, serial, smap, PreviousField{}, ms);
      cell_fields(cs, ms, smap, nullptr, fs);
      deposit(cs, serial, smap, PreviousField{fs.eps.data(), u_g.data(), fs.d_mean.data()}, ms);
      cell_fields(cs, ms, smap, u_g.data(), fs);
      const ForceReport srep = particle_forces(cs, serial, smap, fs, u_g.data(), gp_g.data(), fo);
      // decomposed
      std::vector<Coupling> cr(2, Coupling(P, DiFelice{rho_g, mu, DiFeliceForm::original}));
      std::vector<CellMoments> mr(2);
      std::vector<CellFields> fr(2);
      std::vector<std::vector<Vec3>> ul(2), gl(2);
      for (int r = 0; r < 2; ++r) {
        for (std::int64_t g : ranks[r].cells) ul[r].push_back(u_g[g]), gl[r].push_back(gp_g[g]);
        deposit(cr[r], ranks[r].store, ranks[r].map, PreviousField{}, mr[r]);
      }
      halo_sum(ranks, mr, owner);
      for (int r = 0; r < 2; ++r) cell_fields(cr[r], mr[r], ranks[r].map, nullptr, fr[r]);
      for (int r = 0; r < 2; ++r)
        deposit(cr[r], ranks[r].store, ranks[r].map, PreviousField{fr[r].eps.data(), ul[r].data(), fr[r].d_mean.data()},
                mr[r]);
      halo_sum(ranks, mr, owner);
      Vec3 gas{}, part{};
      for (int r = 0; r < 2; ++r) {
        cell_fields(cr[r], mr[r], ranks[r].map, ul[r].data(), fr[r]);
        CellForces cf;
        const ForceReport rep =
            particle_forces(cr[r], ranks[r].store, ranks[r].map, fr[r], ul[r].data(), gl[r].data(), cf);
        gas += rep.gas_drag;
        part += rep.particle_drag;
        for (std::size_t l = 0; l < ranks[r].map.n_local; ++l) {
          const std::int64_t g = ranks[r].cells[l];
          EXPECT_NEAR(fr[r].eps[l], fs.eps[g], 1e-14);
          EXPECT_NEAR(fr[r].beta[l], fs.beta[g], 1e-12 * fs.beta[g]);
        }
        for (std::size_t k = 0; k < ranks[r].store.size(); ++k) {
          const Vec3 fser = serial.fluid_force[ranks[r].global_particle[k]];
          EXPECT_LT(norm(ranks[r].store.fluid_force[k] - fser), 1e-12 * norm(fser));
        }
      }
      EXPECT_LT(norm(gas - srep.gas_drag), 1e-12 * norm(srep.gas_drag));
      EXPECT_LT(ForceReport::mismatch(part, gas), 1e-13);
    }
  }
}
