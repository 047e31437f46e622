// The batched drag sweep of deposit (Di Felice through libmvec) against the scalar law: every
// particle's k_i must agree to round-off (1e-14 relative), including zero slip (Re_s = 0).
#include <gtest/gtest.h>

#include <random>

#include "ccdm/coupling/coupling.hpp"

using namespace ccdm;
using namespace ccdm::coupling;

TEST(CouplingBatch, BatchedDiFeliceEqualsScalarLaw) {
  const CellGrid grid{{0, 0, 0}, {0.065, 0.0081, 0.26}, {20, 1, 80}};
  const CellMap map = CellMap::serial(grid);
  const std::size_t nc = map.n_local;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::vector<double> eps(nc);
  std::vector<Vec3> u(nc);
  for (std::size_t c = 0; c < nc; ++c) {
    eps[c] = 0.3 + 0.7 * U(rng);
    u[c] = {3 * (U(rng) - 0.5), 0.0, 4 * U(rng)};
  }
  const std::size_t n = 1000;  // several blocks, and a partial one
  ParticleStore store;
  store.resize(n);
  store.n_owned = n;
  for (std::size_t p = 0; p < n; ++p) {
    store.id[p] = std::int64_t(p);
    store.radius[p] = p % 3 ? 0.5e-3 : 1e-3;
    store.x[p] = {0.065 * U(rng), 0.0081 * U(rng), 0.26 * U(rng)};
    store.v[p] = {U(rng) - 0.5, 0.1 * (U(rng) - 0.5), U(rng) - 0.5};
  }
  // zero slip: the particle moves with the gas of its cell
  const auto c5 = grid.ijk_of(store.x[5]);
  store.v[5] = u[std::size_t(grid.index(c5[0], c5[1], c5[2]))];
  for (auto form : {DiFeliceForm::original, DiFeliceForm::feng2004})
    for (auto fm : {Formulation::B, Formulation::A}) {
      CouplingParams P;
      P.formulation = fm;
      P.voidage = VoidageMethod::centroid;  // the cell value is the particle's value
      const DiFelice law{P.rho_g, P.mu, form};
      Coupling c(P, law);
      CellMoments m;
      deposit(c, store, map, PreviousField{eps.data(), u.data(), nullptr}, m);
      double worst = 0.0;
      for (std::size_t p = 0; p < n; ++p) {
        const int cell = c.weights.home[p];
        const double e = std::clamp(eps[std::size_t(cell)], P.eps_min, 1.0);
        const DragInput in{2 * store.radius[p], e, norm(u[std::size_t(cell)] - store.v[p]), 0.0};
        const double k = fm == Formulation::B ? law.k_b(in) : law.k_a(in);
        ASSERT_GT(k, 0.0);
        worst = std::max(worst, std::abs(c.k[p] - k) / k);
      }
      EXPECT_LE(worst, 1e-14) << "form " << int(form) << " formulation " << int(fm);
    }
}
