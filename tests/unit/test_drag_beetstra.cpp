// Beetstra, van der Hoef & Kuipers (2007) drag, with the polydisperse correction.
#include "ccdm/coupling/drag/beetstra.hpp"

#include "test_coupling_util.hpp"

using namespace ccdm;
using namespace ccdm::coupling;
using namespace ccdm::coupling::test;

TEST(DragBeetstra, MatchesIndependentReference) { check_against_reference(Beetstra{rho_g, mu}, "beetstra"); }

TEST(DragBeetstra, PolydisperseMatchesReference) {
  const Beetstra law{rho_g, mu};
  int n = 0;
  for (const auto& r : drag_reference()["beetstra_polydisperse"]) {
    const DragInput in{r["d"].get<double>(), r["eps"].get<double>(), r["w"].get<double>(), r["d_mean"].get<double>()};
    const double ka = r["kA"].get<double>(), kb = r["kB"].get<double>();
    EXPECT_NEAR(law.k_a(in), ka, 1e-10 * ka);
    EXPECT_NEAR(law.k_b(in), kb, 1e-10 * kb);
    ++n;
  }
  EXPECT_EQ(n, 24);
}

TEST(DragBeetstra, ReducesExactlyToMonodisperse) {
  const Beetstra law{rho_g, mu};
  for (double eps : {0.35, 0.6, 0.95}) {
    const DragInput mono{1e-3, eps, 2.0, 0.0}, same{1e-3, eps, 2.0, 1e-3};
    EXPECT_EQ(law.k_a(mono), law.k_a(same));
    EXPECT_NEAR(Beetstra::size_correction(eps, 1.0), 1.0, 2e-16);
  }
  // bigger particles than the mean get more drag per particle and per unit surface
  const DragInput small{1e-3, 0.4, 1.0, 1.333e-3}, big{2e-3, 0.4, 1.0, 1.333e-3};
  EXPECT_GT(law.k_a(big) / 4.0, law.k_a(small));
}

TEST(DragBeetstra, PackedBedTable52) {
  const Beetstra law{rho_g, mu};
  EXPECT_NEAR(fb_bed(law, 1e-3, 0.4, 0.5), 1.1798e-5, 0.5e-9);
  EXPECT_NEAR(fb_bed(law, 2e-3, 0.4, 0.5), 3.1197e-5, 0.5e-9);
  EXPECT_NEAR(n_per_volume(1e-3, 0.4) * fb_bed(law, 1e-3, 0.4, 0.5), 13519.5, 0.05);
  EXPECT_NEAR(n_per_volume(2e-3, 0.4) * fb_bed(law, 2e-3, 0.4, 0.5), 4468.6, 0.05);
}

TEST(DragBeetstra, MinimumFluidizationTable53) {
  // PHYSICS.md 5.3, eps_mf = 0.40, printed to 4 decimals.
  EXPECT_NEAR(u_mf(Beetstra{rho_g, mu}, 0.001, 0.4), 0.5321, 0.5e-4);
  EXPECT_NEAR(u_mf(Beetstra{rho_g, mu}, 0.002, 0.4), 1.0886, 0.5e-4);
}
