// Exact sphere / axis-aligned-cut volumes (see include/ccdm/coupling/sphere_box.hpp).
#include "ccdm/coupling/sphere_box.hpp"

#include "vector_math.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define CCDM_WEDGE_LIBMVEC 1
extern "C" __m256d _ZGVdN4v_acos(__m256d);  // glibc libmvec (2.35+), AVX2 variants
extern "C" __m256d _ZGVdN4v_atan(__m256d);
#endif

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

namespace {
#ifdef CCDM_WEDGE_LIBMVEC
// Four wedge fractions at a time: wedge_unit's closed form and reflections as lane selects,
// acos / atan through libmvec (its own ~4 ulp: round-off against the scalar libm).
__attribute__((target("avx2"))) void wedge_fractions_avx2(const double* ta, const double* tb, double* out,
                                                          std::size_t n) {
  const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0), mone = _mm256_set1_pd(-1.0);
  const __m256d two = _mm256_set1_pd(2.0), third = _mm256_set1_pd(3.0), two3 = _mm256_set1_pd(2.0 / 3.0);
  const __m256d half_pi = _mm256_set1_pd(0.5 * pi), pi_v = _mm256_set1_pd(pi);
  const __m256d sign = _mm256_set1_pd(-0.0), scale = _mm256_set1_pd(3.0 / (4.0 * pi));
  auto clamp1 = [&](__m256d v) __attribute__((target("avx2"))) { return _mm256_min_pd(_mm256_max_pd(v, mone), one); };
  // vol{unit ball, x > v} for |v| <= 1
  auto cap = [&](__m256d v) __attribute__((target("avx2"))) {
    const __m256d m = _mm256_sub_pd(one, v);
    return _mm256_div_pd(_mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(pi_v, m), m), _mm256_add_pd(two, v)), third);
  };
  std::size_t i = 0;
  for (; i + 4 <= n; i += 4) {
    const __m256d p = _mm256_xor_pd(_mm256_loadu_pd(ta + i), sign);  // vol{x < ta, y < tb} = W(-ta, -tb)
    const __m256d q = _mm256_xor_pd(_mm256_loadu_pd(tb + i), sign);
    const __m256d ap = _mm256_andnot_pd(sign, p), aq = _mm256_andnot_pd(sign, q);
    const __m256d pp = _mm256_mul_pd(ap, ap), qq = _mm256_mul_pd(aq, aq);
    const __m256d q2 = _mm256_sub_pd(_mm256_sub_pd(one, pp), qq);
    const __m256d valid = _mm256_cmp_pd(q2, zero, _CMP_GT_OQ);
    const __m256d sq = _mm256_sqrt_pd(_mm256_blendv_pd(one, q2, valid));
    const __m256d sp1 = _mm256_sqrt_pd(_mm256_max_pd(_mm256_sub_pd(one, pp), _mm256_set1_pd(1e-300)));
    const __m256d sq1 = _mm256_sqrt_pd(_mm256_max_pd(_mm256_sub_pd(one, qq), _mm256_set1_pd(1e-300)));
    const __m256d ca = _ZGVdN4v_acos(clamp1(_mm256_div_pd(aq, sp1)));
    const __m256d cb = _ZGVdN4v_acos(clamp1(_mm256_div_pd(ap, sq1)));
    const __m256d at = _ZGVdN4v_atan(_mm256_div_pd(_mm256_mul_pd(ap, aq), sq));
    __m256d w = _mm256_add_pd(_mm256_mul_pd(two3, _mm256_sub_pd(half_pi, at)),
                              _mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(two3, ap), aq), sq));
    w = _mm256_sub_pd(w, _mm256_mul_pd(_mm256_sub_pd(ap, _mm256_div_pd(_mm256_mul_pd(pp, ap), third)), ca));
    w = _mm256_sub_pd(w, _mm256_mul_pd(_mm256_sub_pd(aq, _mm256_div_pd(_mm256_mul_pd(qq, aq), third)), cb));
    w = _mm256_and_pd(w, valid);  // 0 where the corner misses the ball
    // the reflections of wedge_unit
    const __m256d pn = _mm256_cmp_pd(p, zero, _CMP_LT_OQ), qn = _mm256_cmp_pd(q, zero, _CMP_LT_OQ);
    const __m256d r_p = _mm256_sub_pd(cap(q), w);                           // p < 0 <= q
    const __m256d r_q = _mm256_sub_pd(cap(p), w);                           // q < 0 <= p
    const __m256d r_pq = _mm256_sub_pd(cap(q), _mm256_sub_pd(cap(ap), w));  // both < 0
    __m256d r = _mm256_blendv_pd(w, r_q, qn);
    r = _mm256_blendv_pd(r, r_p, pn);
    r = _mm256_blendv_pd(r, r_pq, _mm256_and_pd(pn, qn));
    _mm256_storeu_pd(out + i, _mm256_mul_pd(scale, r));
  }
  for (; i < n; ++i) out[i] = sphere_wedge_fraction(ta[i], tb[i]);
}
const bool wedge_avx2 = detail::batch_math_is_vector();
#endif
}  // namespace

void sphere_wedge_fractions(const double* ta, const double* tb, double* out, std::size_t n) {
#ifdef CCDM_WEDGE_LIBMVEC
  if (wedge_avx2) return wedge_fractions_avx2(ta, tb, out, n);
#endif
  for (std::size_t i = 0; i < n; ++i) out[i] = sphere_wedge_fraction(ta[i], tb[i]);
}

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
