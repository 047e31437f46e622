// Koch & Hill (2001) drag (PHYSICS.md 2.2, 5.2).
#include "ccdm/coupling/drag/koch_hill.hpp"

#include "test_coupling_util.hpp"

using namespace ccdm;
using namespace ccdm::coupling;
using namespace ccdm::coupling::test;

TEST(DragKochHill, MatchesIndependentReference) { check_against_reference(KochHill{rho_g, mu}, "koch_hill"); }

TEST(DragKochHill, PackedBedTable52) {
  const KochHill law{rho_g, mu};
  EXPECT_NEAR(fb_bed(law, 1e-3, 0.4, 0.5), 1.1445e-5, 0.5e-9);
  EXPECT_NEAR(fb_bed(law, 2e-3, 0.4, 0.5), 2.9874e-5, 0.5e-9);
  EXPECT_NEAR(n_per_volume(1e-3, 0.4) * fb_bed(law, 1e-3, 0.4, 0.5), 13114.5, 0.05);
  EXPECT_NEAR(n_per_volume(2e-3, 0.4) * fb_bed(law, 2e-3, 0.4, 0.5), 4279.1, 0.05);
  EXPECT_NEAR(fb_bed(law, 1e-3, 0.8, 1.0), 1.9098e-6, 0.5e-10);
}

TEST(DragKochHill, StokesLimitAtEps1) {
  // eps_s = 0, Re -> 0: F0 = 1, so k = 3 pi mu d (Stokes) in both forms.
  const KochHill law{rho_g, mu};
  const double d = 1e-3;
  EXPECT_NEAR(law.k_b(DragInput{d, 1.0, 0.0, 0.0}), 3 * pi * mu * d, 1e-15);
}

TEST(DragKochHill, MinimumFluidizationTable53) {
  // PHYSICS.md 5.3, eps_mf = 0.40, printed to 4 decimals.
  EXPECT_NEAR(u_mf(KochHill{rho_g, mu}, 0.001, 0.4), 0.5456, 0.5e-4);
  EXPECT_NEAR(u_mf(KochHill{rho_g, mu}, 0.002, 0.4), 1.1005, 0.5e-4);
}
