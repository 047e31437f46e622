// Exact sphere / axis-aligned cut volumes (sphere_box.hpp).
#include "ccdm/coupling/sphere_box.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

using namespace ccdm;
using namespace ccdm::coupling;

namespace {
constexpr double pi = std::numbers::pi;
double ball(double R) { return 4.0 / 3.0 * pi * R * R * R; }

// Independent brute-force value: midpoint rule over (x, y) of the exact z-chord length inside
// [z0, z1]; error ~1e-6 relative for n = 1500.
double brute_box(double R, Vec3 lo, Vec3 hi, int n = 1500) {
  const double x0 = std::max(lo.x, -R), x1 = std::min(hi.x, R);
  const double y0 = std::max(lo.y, -R), y1 = std::min(hi.y, R);
  if (x1 <= x0 || y1 <= y0) return 0.0;
  const double hx = (x1 - x0) / n, hy = (y1 - y0) / n;
  double v = 0.0;
  for (int i = 0; i < n; ++i) {
    const double x = x0 + (i + 0.5) * hx;
    for (int j = 0; j < n; ++j) {
      const double y = y0 + (j + 0.5) * hy;
      const double s = R * R - x * x - y * y;
      if (s <= 0) continue;
      const double h = std::sqrt(s);
      const double a = std::max(-h, lo.z), b = std::min(h, hi.z);
      if (b > a) v += b - a;
    }
  }
  return v * hx * hy;
}
}  // namespace

TEST(CouplingSphereBox, ExactSymmetricPieces) {
  const double R = 0.7;
  EXPECT_NEAR(sphere_corner_volume(R, 0, 0, 0), ball(R) / 8, 1e-14 * ball(R));
  EXPECT_NEAR(sphere_corner_volume(R, 0, 0, inf), ball(R) / 4, 1e-14 * ball(R));
  EXPECT_NEAR(sphere_corner_volume(R, inf, 0, inf), ball(R) / 2, 1e-14 * ball(R));
  EXPECT_DOUBLE_EQ(sphere_corner_volume(R, inf, inf, inf), ball(R));
  EXPECT_EQ(sphere_corner_volume(R, -R, 0.3, 0.2), 0.0);
  // a cap: vol{x < a} = pi (R + a)^2 (2R - a) / 3, also when the other cuts lie outside
  const double a = 0.31;
  const double cap = pi * (R + a) * (R + a) * (2 * R - a) / 3;
  EXPECT_NEAR(sphere_corner_volume(R, a, 5.0, R), cap, 1e-14 * ball(R));
}

TEST(CouplingSphereBox, ReflectionAndPermutationIdentities) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.1, 1.1);
  const double R = 1.0;
  for (int t = 0; t < 200; ++t) {
    const double a = u(rng), b = u(rng), c = u(rng);
    const double g = sphere_corner_volume(R, a, b, c);
    // vol{x < a} + vol{x > a} with the same y, z cuts = vol{y < b, z < c}
    EXPECT_NEAR(g + sphere_corner_volume(R, -a, b, c), sphere_corner_volume(R, inf, b, c), 1e-13 * ball(R));
    EXPECT_NEAR(g, sphere_corner_volume(R, c, a, b), 1e-13 * ball(R));
    // the two-cut closed form against the quadrature
    EXPECT_NEAR(sphere_corner_volume(R, a, inf, c), sphere_corner_volume_quadrature(R, a, inf, c, 64), 1e-14 * ball(R));
    EXPECT_NEAR(sphere_corner_volume(R, inf, b, c), sphere_corner_volume_quadrature(R, inf, b, c, 64), 1e-14 * ball(R));
    // convergence of the quadrature: 32 (default) against 64 Gauss points per piece
    EXPECT_NEAR(g, sphere_corner_volume_quadrature(R, a, b, c, 64), 1e-13 * ball(R));
  }
}

TEST(CouplingSphereBox, AgreesWithBruteForce) {
  const double R = 1.0;
  const Vec3 los[] = {{-0.2, 0.1, -0.5}, {0.3, -2, -2}, {-2, -2, 0.6}, {-0.9, -0.4, -0.3}};
  const Vec3 his[] = {{0.7, 0.9, 0.45}, {2, 0.2, 0.1}, {0.1, -0.5, 2}, {0.8, 0.35, 0.25}};
  for (int t = 0; t < 4; ++t) {
    const double exact = sphere_box_volume({0, 0, 0}, R, los[t], his[t]);
    const double brute = brute_box(R, los[t], his[t]);
    EXPECT_NEAR(exact, brute, 2e-5 * ball(R)) << "box " << t;
    EXPECT_GT(exact, 0.0);
  }
}

TEST(CouplingSphereBox, ProductOfCapFractionsIsNotExact) {
  // two cuts through the sphere: the product of the 1D fractions misses the true volume
  const double R = 1.0, a = 0.4, b = 0.4;
  const double fa = pi * (R + a) * (R + a) * (2 * R - a) / 3 / ball(R);
  const double exact = sphere_corner_volume(R, a, b, inf) / ball(R);
  EXPECT_GT(std::abs(exact - fa * fa), 1e-3);
  EXPECT_NEAR(exact, brute_box(R, {-2, -2, -2}, {a, b, 2}) / ball(R), 2e-5);
}

TEST(SphereBox, WedgeFractionsBatchEqualsScalar) {
  // sphere_wedge_fractions (four at a time with AVX2 through libmvec's acos / atan) against
  // sphere_wedge_fraction: random cuts over [-1, 1]^2 (every sign quadrant, corners that miss
  // the ball), the axes and corners of the square, and a tail that is not a multiple of 4.
  std::mt19937_64 rng(29);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> ta, tb;
  for (int i = 0; i < 20003; ++i) {
    ta.push_back(u(rng));
    tb.push_back(u(rng));
  }
  for (double a : {-1.0, -0.5, 0.0, 0.5, 1.0})
    for (double b : {-1.0, -0.5, 0.0, 0.5, 1.0}) {
      ta.push_back(a);
      tb.push_back(b);
    }
  std::vector<double> out(ta.size());
  sphere_wedge_fractions(ta.data(), tb.data(), out.data(), ta.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < ta.size(); ++i) {
    const double ref = sphere_wedge_fraction(ta[i], tb[i]);
    EXPECT_NEAR(out[i], ref, 1e-15) << ta[i] << " " << tb[i];
    worst = std::max(worst, std::abs(out[i] - ref));
  }
  // and the fractions are those of the volume form: vol{x < a R, y < b R} / (4/3 pi R^3)
  const double R = 1.3e-3;
  for (std::size_t i = 0; i < 200; ++i)
    EXPECT_NEAR(out[i], sphere_wedge_volume(R, ta[i] * R, tb[i] * R) / (4.0 / 3.0 * pi * R * R * R), 2e-15);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", worst);
  RecordProperty("worst_difference", buf);
}
