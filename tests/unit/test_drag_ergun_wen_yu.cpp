// Ergun + Wen-Yu (Gidaspow) drag (PHYSICS.md 2.2, 5.2).
#include "ccdm/coupling/drag/ergun_wen_yu.hpp"

#include "ccdm/coupling/drag/schiller_naumann.hpp"
#include "test_coupling_util.hpp"

using namespace ccdm;
using namespace ccdm::coupling;
using namespace ccdm::coupling::test;

TEST(DragErgunWenYu, MatchesIndependentReference) { check_against_reference(ErgunWenYu{rho_g, mu}, "ergun_wen_yu"); }

TEST(DragErgunWenYu, ReproducesErgun) {
  // PHYSICS.md 5.2: n f^B = 12536.1 Pa/m (1 mm) and 4369.6 Pa/m (2 mm) at eps 0.4, U 0.5.
  const ErgunWenYu law{rho_g, mu};
  EXPECT_NEAR(n_per_volume(1e-3, 0.4) * fb_bed(law, 1e-3, 0.4, 0.5), 12536.1, 0.05);
  EXPECT_NEAR(n_per_volume(2e-3, 0.4) * fb_bed(law, 2e-3, 0.4, 0.5), 4369.6, 0.05);
  // and exactly the Ergun equation (viscous + inertial) at other states
  for (double eps : {0.36, 0.45, 0.7}) {
    const double d = 1.5e-3, U = 0.8, phi = 1 - eps;
    const double ergun =
        150 * mu * U * phi * phi / (eps * eps * eps * d * d) + 1.75 * rho_g * U * U * phi / (eps * eps * eps * d);
    EXPECT_NEAR(n_per_volume(d, eps) * fb_bed(law, d, eps, U), ergun, 1e-12 * ergun);
  }
  EXPECT_NEAR(fb_bed(law, 1e-3, 0.4, 0.5), 1.0940e-5, 0.5e-9);
  EXPECT_NEAR(fb_bed(law, 2e-3, 0.4, 0.5), 3.0506e-5, 0.5e-9);
}

TEST(DragErgunWenYu, WenYuBranchIsSchillerNaumannTimesVoidageFunction) {
  // f^A = f_SN(superficial slip) eps^-3.65, i.e. k_A(w) w = f_SN(eps w) eps^-3.65.
  const ErgunWenYu law{rho_g, mu};
  const SchillerNaumann sn{rho_g, mu};
  for (double w : {0.3, 4.0, 50.0}) {
    const double eps = 0.9, d = 1e-3;
    const double f_sn = sn.k_b(DragInput{d, 1.0, eps * w, 0.0}) * eps * w;
    EXPECT_NEAR(law.k_a(DragInput{d, eps, w, 0.0}) * w, f_sn * std::pow(eps, -3.65), 1e-12 * f_sn);
  }
}

TEST(DragErgunWenYu, SwitchAtPoint8) {
  const ErgunWenYu law{rho_g, mu};
  const double below = law.k_b(DragInput{1e-3, std::nextafter(0.8, 0.0), 1.0, 0.0});
  const double at = law.k_b(DragInput{1e-3, 0.8, 1.0, 0.0});
  EXPECT_GT(std::abs(below - at), 1e-3 * at);  // documented discontinuity
  EXPECT_TRUE(std::isfinite(law.k_b(DragInput{1e-3, 1.0, 0.0, 0.0})));
}

TEST(DragErgunWenYu, MinimumFluidizationTable53) {
  // PHYSICS.md 5.3, eps_mf = 0.40, printed to 4 decimals.
  EXPECT_NEAR(u_mf(ErgunWenYu{rho_g, mu}, 0.001, 0.4), 0.5601, 0.5e-4);
  EXPECT_NEAR(u_mf(ErgunWenYu{rho_g, mu}, 0.002, 0.4), 1.0428, 0.5e-4);
}
