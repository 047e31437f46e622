// Shared helpers of the coupling tests: the independent drag reference (tests/data/reference/
// drag_reference.json, written by make_drag_reference.py) and a terminal-velocity solver.
#pragma once
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "ccdm/coupling/drag/drag_law.hpp"

namespace ccdm::coupling::test {

inline constexpr double rho_g = 1.205, mu = 1.8e-5, rho_p = 2500.0, grav = 9.81;

inline const nlohmann::json& drag_reference() {
  static const nlohmann::json j = [] {
    std::ifstream in(std::string(CCDM_TEST_DATA_DIR) + "/reference/drag_reference.json");
    EXPECT_TRUE(in.good()) << "missing drag_reference.json";
    return nlohmann::json::parse(in);
  }();
  return j;
}

// Every reference row of `key` against the law's k_A and k_B, relative 1e-10.
template <class Law>
void check_against_reference(const Law& law, const std::string& key) {
  int n = 0;
  for (const auto& r : drag_reference()["rows"]) {
    const DragInput in{r["d"].get<double>(), r["eps"].get<double>(), r["w"].get<double>(), 0.0};
    const double ka = r[key]["kA"].get<double>(), kb = r[key]["kB"].get<double>();
    EXPECT_NEAR(law.k_a(in), ka, 1e-10 * std::abs(ka)) << key << " d=" << in.d << " eps=" << in.eps << " w=" << in.w;
    EXPECT_NEAR(law.k_b(in), kb, 1e-10 * std::abs(kb)) << key << " d=" << in.d << " eps=" << in.eps << " w=" << in.w;
    ++n;
  }
  EXPECT_GE(n, 100);
}

// Solve k(w) w = m g (1 - rho_g/rho_p) for w at eps = 1 (bisection on [1e-6, 200]).
template <class Law>
double terminal_velocity(const Law& law, double d) {
  const double wb = (rho_p - rho_g) * sphere_volume(d) * grav;
  auto f = [&](double w) { return law.k_b(DragInput{d, 1.0, w, 0.0}) * w - wb; };
  double lo = 1e-6, hi = 200.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) > 0) == (f(lo) > 0) ? lo = mid : hi = mid;
  }
  return 0.5 * (lo + hi);
}

// Minimum fluidization velocity of a monosized bed at eps (PHYSICS.md 5.3): the superficial U
// with f^B(d, eps, U/eps) = (rho_p - rho_g) V_p g (bisection on [1e-4, 50]).
template <class Law>
double u_mf(const Law& law, double d, double eps) {
  const double wb = (rho_p - rho_g) * sphere_volume(d) * grav;
  auto f = [&](double U) { return law.k_b(DragInput{d, eps, U / eps, 0.0}) * (U / eps) - wb; };
  double lo = 1e-4, hi = 50.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) > 0) == (f(lo) > 0) ? lo = mid : hi = mid;
  }
  return 0.5 * (lo + hi);
}

// Model-B drag per particle f^B and -dP/dz = n f^B of a packed bed at rest (U superficial).
template <class Law>
double fb_bed(const Law& law, double d, double eps, double U) {
  return law.k_b(DragInput{d, eps, U / eps, 0.0}) * (U / eps);
}
inline double n_per_volume(double d, double eps) { return (1 - eps) / sphere_volume(d); }

}  // namespace ccdm::coupling::test
