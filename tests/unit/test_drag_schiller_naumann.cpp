// Schiller & Naumann (1933) single-sphere drag (PHYSICS.md 2.2, 5.1).
#include "ccdm/coupling/drag/schiller_naumann.hpp"

#include "test_coupling_util.hpp"

using namespace ccdm;
using namespace ccdm::coupling;
using namespace ccdm::coupling::test;

TEST(DragSchillerNaumann, MatchesIndependentReference) {
  check_against_reference(SchillerNaumann{rho_g, mu}, "schiller_naumann");
}

TEST(DragSchillerNaumann, TerminalVelocity) {
  // PHYSICS.md 5.1: 6.828 m/s (1 mm, Re 457) and 11.104 m/s (2 mm, Newton branch).
  const SchillerNaumann sn{rho_g, mu};
  const double w1 = terminal_velocity(sn, 1e-3), w2 = terminal_velocity(sn, 2e-3);
  EXPECT_NEAR(w1, 6.828, 0.005 * 6.828);
  EXPECT_NEAR(w2, 11.104, 0.005 * 11.104);
  EXPECT_NEAR(w1, 6.828, 0.0005);
  EXPECT_NEAR(w2, 11.104, 0.0005);
  EXPECT_GT(rho_g * 2e-3 * w2 / mu, 1000.0);
}

TEST(DragSchillerNaumann, StokesLimit) {
  const SchillerNaumann sn{rho_g, mu};
  EXPECT_DOUBLE_EQ(sn.k_b(DragInput{1e-3, 1.0, 0.0, 0.0}), 3 * pi * mu * 1e-3);
}
