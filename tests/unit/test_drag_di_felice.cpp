// Di Felice (1994) drag, both forms (PHYSICS.md 2.2, 5.1, 5.2).
#include "ccdm/coupling/drag/di_felice.hpp"

#include "test_coupling_util.hpp"

using namespace ccdm;
using namespace ccdm::coupling;
using namespace ccdm::coupling::test;

TEST(DragDiFelice, MatchesIndependentReference) {
  check_against_reference(DiFelice{rho_g, mu, DiFeliceForm::original}, "di_felice_original");
  check_against_reference(DiFelice{rho_g, mu, DiFeliceForm::feng2004}, "di_felice_feng2004");
}

TEST(DragDiFelice, PackedBedTable52) {
  // PHYSICS.md 5.2 / targets_output.txt: eps = 0.4, U = 0.5 m/s, f^B [N] / n f^B [Pa/m].
  const DiFelice c2{rho_g, mu, DiFeliceForm::original}, c1{rho_g, mu, DiFeliceForm::feng2004};
  EXPECT_NEAR(fb_bed(c2, 1e-3, 0.4, 0.5), 1.0309e-5, 0.5e-9);
  EXPECT_NEAR(fb_bed(c1, 1e-3, 0.4, 0.5), 4.1237e-6, 0.5e-10);
  EXPECT_NEAR(fb_bed(c2, 2e-3, 0.4, 0.5), 2.9539e-5, 0.5e-9);
  EXPECT_NEAR(fb_bed(c1, 2e-3, 0.4, 0.5), 1.1816e-5, 0.5e-9);
  EXPECT_NEAR(n_per_volume(1e-3, 0.4) * fb_bed(c2, 1e-3, 0.4, 0.5), 11813.5, 0.05);
  EXPECT_NEAR(n_per_volume(1e-3, 0.4) * fb_bed(c1, 1e-3, 0.4, 0.5), 4725.4, 0.05);
  EXPECT_NEAR(n_per_volume(2e-3, 0.4) * fb_bed(c2, 2e-3, 0.4, 0.5), 4231.2, 0.05);
  EXPECT_NEAR(n_per_volume(2e-3, 0.4) * fb_bed(c1, 2e-3, 0.4, 0.5), 1692.5, 0.05);
  // eps = 0.5, U = 1.0 row
  EXPECT_NEAR(fb_bed(c2, 2e-3, 0.5, 1.0), 3.7090e-5, 0.5e-9);
  EXPECT_NEAR(fb_bed(c1, 1e-3, 0.5, 1.0), 5.9379e-6, 0.5e-10);
}

TEST(DragDiFelice, FormsDifferByEps) {
  const DiFelice c2{rho_g, mu, DiFeliceForm::original}, c1{rho_g, mu, DiFeliceForm::feng2004};
  for (double eps : {0.35, 0.5, 0.8, 1.0}) {
    const DragInput in{1e-3, eps, 1.7, 0.0};
    EXPECT_DOUBLE_EQ(c2.k_a(in), c1.k_b(in));  // the printed force, read as A or as B
    EXPECT_DOUBLE_EQ(c2.k_b(in), c2.k_a(in) / eps);
    EXPECT_DOUBLE_EQ(c1.k_a(in), eps * c1.k_b(in));
  }
}

TEST(DragDiFelice, TerminalVelocity) {
  // PHYSICS.md 5.1: 5.988 m/s (1 mm), 9.646 m/s (2 mm); 0.5 % and the printed digits.
  const DiFelice df{rho_g, mu, DiFeliceForm::original};
  const double w1 = terminal_velocity(df, 1e-3), w2 = terminal_velocity(df, 2e-3);
  EXPECT_NEAR(w1, 5.988, 0.005 * 5.988);
  EXPECT_NEAR(w2, 9.646, 0.005 * 9.646);
  EXPECT_NEAR(w1, 5.988, 0.0005);
  EXPECT_NEAR(w2, 9.646, 0.0005);
  // both forms coincide at eps = 1
  EXPECT_NEAR(terminal_velocity(DiFelice{rho_g, mu, DiFeliceForm::feng2004}, 1e-3), w1, 1e-9);
}

TEST(DragDiFelice, FiniteAtZeroSlip) {
  const DiFelice df{rho_g, mu, DiFeliceForm::original};
  const DragInput in0{1e-3, 0.4, 0.0, 0.0}, in1{1e-3, 0.4, 1e-12, 0.0};
  const double k0 = df.k_a(in0);
  EXPECT_TRUE(std::isfinite(k0));
  EXPECT_GT(k0, 0.0);
  EXPECT_NEAR(df.k_a(in1), k0, 1e-4 * k0);
}

TEST(DragDiFelice, MinimumFluidizationTable53) {
  // PHYSICS.md 5.3, eps_mf = 0.40, printed to 4 decimals.
  EXPECT_NEAR(u_mf(DiFelice{rho_g, mu, DiFeliceForm::original}, 0.001, 0.4), 0.5812, 0.5e-4);
  EXPECT_NEAR(u_mf(DiFelice{rho_g, mu, DiFeliceForm::original}, 0.002, 0.4), 1.0523, 0.5e-4);
  EXPECT_NEAR(u_mf(DiFelice{rho_g, mu, DiFeliceForm::feng2004}, 0.001, 0.4), 1.0530, 0.5e-4);
  EXPECT_NEAR(u_mf(DiFelice{rho_g, mu, DiFeliceForm::feng2004}, 0.002, 0.4), 1.7579, 0.5e-4);
}
