// Exact volume of a sphere cut by axis-aligned planes: the geometry behind the `divided`
// voidage (each sphere's volume shared among the cells it overlaps).
//
// Method. For a ball of radius R at the origin, G(a, b, c) = vol{ball, x < a, y < b, z < c}
// (any bound may be +-infinity). A box volume follows from G at its 8 corners by inclusion-
// exclusion, and the volumes of the cells a sphere overlaps are differences of G on the
// lattice of cell edges, so their sum telescopes to the sphere volume (conserved to
// round-off, whatever G's accuracy). G itself:
//   - no finite cut: 4/3 pi R^3; one cut: the cap pi (R + a)^2 (2R - a) / 3 (exact);
//   - two cuts (the quasi-2D bed's only case): closed form, for the unit ball and p, q >= 0
//       W(p, q) = vol{x > p, y > q} = (2/3)(pi/2 - atan(p q / s)) + (2/3) p q s
//                 - (p - p^3/3) acos(q / sqrt(1 - p^2)) - (q - q^3/3) acos(p / sqrt(1 - q^2)),
//       s = sqrt(1 - p^2 - q^2) (0 when p^2 + q^2 >= 1); other signs by reflection
//       (W(-p, q) = cap(q) - W(p, q)); derived by integrating the exact disk segment area by
//       parts; round-off accuracy (checked against the quadrature below);
//   - three cuts: G = integral over x of the EXACT area of the disk of radius
//     r(x) = sqrt(R^2 - x^2) cut by the quadrant {y < b, z < c} (closed form with acos/asin).
//     The integrand is piecewise analytic with breakpoints where r(x) = |b|, |c| or
//     sqrt(b^2 + c^2). It is integrated in theta (x = R sin theta, so r = R cos theta has no
//     branch point at x = +-R); each piece is mapped by the smoothstep t = 3s^2 - 2s^3 (which
//     turns the (r - |b|)^{1/2, 3/2} endpoint behaviour into integer powers) and integrated
//     with 32-point Gauss-Legendre. Accuracy: absolute error below 1e-14 of the sphere volume
//     (worst case of 20000 random cuts against a 64-point rule: 6e-15); the unit tests check
//     exact octants, quadrants and caps, reflection identities, the 64-point rule and a
//     brute-force integration.
// Note the product of the three 1D cap fractions is NOT the volume of a sphere in a box (it
// is exact only when at most one axis is cut).
#pragma once
#include <cstddef>
#include <limits>

#include "ccdm/core/vec3.hpp"

namespace ccdm::coupling {

inline constexpr double inf = std::numeric_limits<double>::infinity();

// vol{ball(0, R), x < a, y < b, z < c}; n_gauss points per smooth piece (16 by default).
double sphere_corner_volume(double R, double a, double b, double c, int n_gauss = 32);

// vol{ball(0, R), x < a}: the cap pi (R + a)^2 (2R - a) / 3 (0 below -R, the ball above R).
inline double sphere_cap_volume_below(double R, double a) {
  constexpr double pi = 3.141592653589793238462643383279502884;
  if (a >= R) return 4.0 / 3.0 * pi * R * R * R;
  if (a <= -R) return 0.0;
  return pi * (R + a) * (R + a) * (2 * R - a) / 3.0;
}

// vol{ball(0, R), x < a, y < b} for finite |a|, |b| < R (the closed form W above).
double sphere_wedge_volume(double R, double a, double b);

// vol{unit ball, x < ta, y < tb} / (4/3 pi) for |ta|, |tb| <= 1: the wedge as a fraction of
// the ball (the closed form W above, by reflection), for the divided weights' fast rows.
double sphere_wedge_fraction(double ta, double tb);
// The same for n pairs; with AVX2 four at a time through libmvec's acos / atan (equal to the
// scalar form to round-off, ~1e-16).
void sphere_wedge_fractions(const double* ta, const double* tb, double* out, std::size_t n);

// sphere_corner_volume(R, a, +inf, b) (or any placement of the infinite bound), without the
// three-cut branch: closed forms only, bit-identical to sphere_corner_volume. Inline: the
// divided weights call it for every cut particle, and only the wedge is costly.
inline double sphere_corner_volume_2(double R, double a, double b) {
  constexpr double pi = 3.141592653589793238462643383279502884;
  if (a <= -R || b <= -R) return 0.0;
  const bool fa = a < R, fb = b < R;  // finite cuts (a >= R, +inf included, is no cut)
  if (fa && fb) return sphere_wedge_volume(R, a, b);
  if (!fa && !fb) return 4.0 / 3.0 * pi * R * R * R;
  return sphere_cap_volume_below(R, fa ? a : b);
}

// The same by quadrature for any number of cuts (tests compare it with the closed form).
double sphere_corner_volume_quadrature(double R, double a, double b, double c, int n_gauss = 32);

// vol{ball(centre, R) ∩ [lo, hi]} (components of lo/hi may be -inf/+inf).
double sphere_box_volume(const Vec3& centre, double R, const Vec3& lo, const Vec3& hi);

// Area of the disk of radius r (centre origin) with y > p and z > q (exact).
double disk_quadrant_area(double r, double p, double q);

}  // namespace ccdm::coupling
