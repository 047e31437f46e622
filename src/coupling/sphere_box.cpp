// Exact sphere / axis-aligned-cut volumes (see include/ccdm/coupling/sphere_box.hpp).
#include "ccdm/coupling/sphere_box.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <vector>

namespace ccdm::coupling {
namespace {

constexpr double pi = std::numbers::pi;

// Gauss-Legendre nodes and weights on [0, 1], computed once per order by Newton iteration.
struct GaussRule {
  std::vector<double> x, w;
};
const GaussRule& gauss_rule(int n) {
  static std::array<GaussRule, 65> rules;
  GaussRule& g = rules[std::clamp(n, 1, 64)];
  if (!g.x.empty()) return g;
  n = std::clamp(n, 1, 64);
  std::vector<double> x(n), w(n);
  for (int i = 0; i < n; ++i) {
    double z = std::cos(pi * (i + 0.75) / (n + 0.5));
    double dp = 0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (z * p1 - p0) / (z * z - 1);
      const double dz = p1 / dp;
      z -= dz;
      if (std::abs(dz) < 1e-16) break;
    }
    x[i] = 0.5 * (1 - z);
    w[i] = 1.0 / ((1 - z * z) * dp * dp);  // = (2/((1-z^2) dp^2)) / 2 for [0, 1]
  }
  g.x = std::move(x);
  g.w = std::move(w);
  return g;
}

// Area of the disk radius r with y > h.
double segment_area(double r, double h) {
  if (h >= r) return 0.0;
  if (h <= -r) return pi * r * r;
  return r * r * std::acos(h / r) - h * std::sqrt(std::max(0.0, r * r - h * h));
}

// integral_0^y sqrt(r^2 - t^2) dt, |y| <= r.
double half_chord_integral(double r, double y) {
  const double s = std::clamp(y / r, -1.0, 1.0);
  return 0.5 * (y * std::sqrt(std::max(0.0, r * r - y * y)) + r * r * std::asin(s));
}

// Area of the disk radius r with y < b and z < c (b, c may be +-inf).
double disk_lower_area(double r, double b, double c) {
  const bool bi = std::isinf(b), ci = std::isinf(c);
  if ((bi && b < 0) || (ci && c < 0)) return 0.0;
  if (bi && ci) return pi * r * r;
  if (bi) return pi * r * r - segment_area(r, c);
  if (ci) return pi * r * r - segment_area(r, b);
  return disk_quadrant_area(r, -b, -c);  // reflection y -> -y, z -> -z
}

// vol{unit ball, x > p, y > q} for p, q >= 0 (closed form, see the header).
double wedge_unit_pos(double p, double q) {
  const double q2 = 1.0 - p * p - q * q;
  if (q2 <= 0.0) return 0.0;
  const double sq = std::sqrt(q2);
  const double ca = std::acos(std::clamp(q / std::sqrt(1.0 - p * p), -1.0, 1.0));
  const double cb = std::acos(std::clamp(p / std::sqrt(1.0 - q * q), -1.0, 1.0));
  return (2.0 / 3.0) * (0.5 * pi - std::atan(p * q / sq)) + (2.0 / 3.0) * p * q * sq - (p - p * p * p / 3.0) * ca -
         (q - q * q * q / 3.0) * cb;
}
// vol{unit ball, x > p} (cap above p).
double cap_unit_above(double p) {
  if (p >= 1.0) return 0.0;
  if (p <= -1.0) return 4.0 / 3.0 * pi;
  return pi * (1.0 - p) * (1.0 - p) * (2.0 + p) / 3.0;
}
// vol{unit ball, x > p, y > q}, any signs, by reflection onto p, q >= 0.
double wedge_unit(double p, double q) {
  if (p < 0.0) return cap_unit_above(q) - wedge_unit(-p, q);
  if (q < 0.0) return cap_unit_above(p) - wedge_unit(p, -q);
  return wedge_unit_pos(p, q);
}

}  // namespace

double disk_quadrant_area(double r, double p, double q) {
  if (r <= 0.0) return 0.0;
  if (q < 0.0) return segment_area(r, p) - disk_quadrant_area(r, p, -q);
  if (q >= r) return 0.0;
  const double yc = std::sqrt(std::max(0.0, r * r - q * q));
  const double lo = std::max(p, -yc);
  if (lo >= yc) return 0.0;
  return half_chord_integral(r, yc) - half_chord_integral(r, lo) - q * (yc - lo);
}

double sphere_corner_volume(double R, double a, double b, double c, int n_gauss) {
  std::array<double, 3> t{a, b, c};
  int finite = 0;
  for (double& v : t) {
    if (v <= -R) return 0.0;
    if (v >= R) v = inf;
    if (!std::isinf(v)) ++finite;
  }
  if (finite != 2) return sphere_corner_volume_quadrature(R, a, b, c, n_gauss);
  std::sort(t.begin(), t.end());
  // vol{x < a, y < b} = vol{x > -a, y > -b} (reflection), closed form
  return R * R * R * wedge_unit(-t[0] / R, -t[1] / R);
}

double sphere_wedge_volume(double R, double a, double b) {
  const double lo = std::min(a, b), hi = std::max(a, b);
  return R * R * R * wedge_unit(-lo / R, -hi / R);
}

double sphere_wedge_fraction(double ta, double tb) { return (3.0 / (4.0 * pi)) * wedge_unit(-ta, -tb); }

double sphere_corner_volume_quadrature(double R, double a, double b, double c, int n_gauss) {
  std::array<double, 3> t{a, b, c};
  int finite = 0;
  for (double& v : t) {
    if (v <= -R) return 0.0;
    if (v >= R) v = inf;
    if (!std::isinf(v)) ++finite;
  }
  if (finite == 0) return 4.0 / 3.0 * pi * R * R * R;
  // Put a finite cut first: it is the integration axis.
  std::sort(t.begin(), t.end());  // finite values first, +inf last
  if (finite == 1) return sphere_cap_volume_below(R, t[0]);
  const double xa = t[0], yb = t[1], zc = t[2];
  // Breakpoints in x where r(x)^2 = R^2 - x^2 equals b^2, c^2 or b^2 + c^2.
  std::array<double, 8> bp{};
  int nb = 0;
  bp[nb++] = -R;
  auto add = [&](double r2) {
    const double s = R * R - r2;
    if (s <= 0.0) return;
    const double x = std::sqrt(s);
    if (-x > -R && -x < xa) bp[nb++] = -x;
    if (x > -R && x < xa) bp[nb++] = x;
  };
  add(yb * yb);
  if (!std::isinf(zc)) {
    add(zc * zc);
    add(yb * yb + zc * zc);
  }
  bp[nb++] = xa;
  for (int i = 1; i < nb; ++i)  // insertion sort of at most 8 values
    for (int j = i; j > 0 && bp[j - 1] > bp[j]; --j) std::swap(bp[j - 1], bp[j]);
  // Integrate in theta, x = R sin(theta), r = R cos(theta): removes the branch points of r(x)
  // at x = +-R, which otherwise slow the convergence of pieces that end near them.
  const GaussRule& g = gauss_rule(n_gauss);
  double vol = 0.0;
  for (int s = 0; s + 1 < nb; ++s) {
    const double t0 = std::asin(std::clamp(bp[s] / R, -1.0, 1.0));
    const double t1 = std::asin(std::clamp(bp[s + 1] / R, -1.0, 1.0));
    const double len = t1 - t0;
    if (len <= 0.0) continue;
    double acc = 0.0;
    for (std::size_t q = 0; q < g.x.size(); ++q) {
      const double u = g.x[q];
      const double tt = u * u * (3.0 - 2.0 * u);
      const double jac = 6.0 * u * (1.0 - u);
      const double th = t0 + len * tt;
      const double r = R * std::cos(th);
      acc += g.w[q] * jac * r * disk_lower_area(r, yb, zc);  // dx = R cos(theta) dtheta = r dtheta
    }
    vol += acc * len;
  }
  return vol;
}

double sphere_box_volume(const Vec3& centre, double R, const Vec3& lo, const Vec3& hi) {
  double v = 0.0;
  for (int m = 0; m < 8; ++m) {
    Vec3 p;
    int nlo = 0;
    for (int ax = 0; ax < 3; ++ax) {
      const bool use_lo = (m >> ax) & 1;
      p[ax] = (use_lo ? lo[ax] : hi[ax]) - centre[ax];
      nlo += use_lo;
    }
    const double gv = sphere_corner_volume(R, p.x, p.y, p.z);
    v += (nlo % 2 ? -gv : gv);
  }
  return v;
}

}  // namespace ccdm::coupling
