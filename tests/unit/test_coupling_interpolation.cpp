// Gas-to-particle interpolation (interpolation.hpp).
#include "ccdm/coupling/interpolation.hpp"

#include <gtest/gtest.h>

using namespace ccdm;
using namespace ccdm::coupling;

TEST(CouplingInterpolation, TrilinearIsExactForLinearFields) {
  const CellGrid g{{0, 0, 0}, {0.04, 0.03, 0.05}, {4, 3, 5}};
  const CellMap map = CellMap::serial(g);
  std::vector<double> f(std::size_t(g.count()));
  auto lin = [](const Vec3& x) { return 1.0 + 2.0 * x.x - 3.0 * x.y + 5.0 * x.z; };
  for (int k = 0; k < 5; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 4; ++i) f[g.index(i, j, k)] = lin(g.centre(i, j, k));
  for (const Vec3 x : {Vec3{0.012, 0.011, 0.021}, Vec3{0.031, 0.0149, 0.005}, Vec3{0.02, 0.015, 0.025}}) {
    std::size_t miss = 0;
    EXPECT_NEAR(interpolate_trilinear(map, f.data(), x, 0, &miss), lin(x), 1e-13);
    EXPECT_EQ(miss, 0u);
  }
  // beyond the first centre (between the wall and the centre) the value is clamped
  const Vec3 near_wall{0.001, 0.015, 0.025};
  const Vec3 at_centre{0.005, 0.015, 0.025};
  EXPECT_NEAR(interpolate_trilinear(map, f.data(), near_wall, 0), lin(at_centre), 1e-13);
}

TEST(CouplingInterpolation, CellOptionUsesWeights) {
  const CellGrid g{{0, 0, 0}, {0.02, 0.01, 0.01}, {2, 1, 1}};
  const CellMap map = CellMap::serial(g);
  std::vector<double> f{3.0, 7.0};
  ParticleWeights w;
  sphere_weights(map, VoidageMethod::centroid, {0.009, 0.005, 0.005}, 2e-3, w);
  sphere_weights(map, VoidageMethod::divided, {0.010, 0.005, 0.005}, 2e-3, w);  // half-half
  EXPECT_DOUBLE_EQ(interpolate_cell(w, 0, f.data()), 3.0);
  EXPECT_NEAR(interpolate_cell(w, 1, f.data()), 5.0, 1e-14);
}

TEST(CouplingInterpolation, MissingStencilFallsBack) {
  const CellGrid g{{0, 0, 0}, {0.02, 0.01, 0.01}, {2, 1, 1}};
  CellMap map = CellMap::serial(g);
  const std::vector<int> lg{0, -1};
  map.local_of_global = lg.data();
  map.n_local = map.n_owned = 1;
  std::vector<double> f{4.0};
  std::size_t miss = 0;
  EXPECT_EQ(interpolate_trilinear(map, f.data(), {0.008, 0.005, 0.005}, 0, &miss), 4.0);
  EXPECT_EQ(miss, 1u);
}
