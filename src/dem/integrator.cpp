// Velocity Verlet (see integrator.hpp).
#include "ccdm/dem/integrator.hpp"

#include "ccdm/core/cpu.hpp"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define CCDM_KICK_AVX2 1
#endif

namespace ccdm::dem {
namespace {

// Half kick (v, omega) and, with Drift, the drift of the positions in the same pass over the
// particles (the same operations per particle as a kick loop followed by a drift loop, so
// bit-identical results, with half the memory traffic).
// Twice: the same half kick applied two times before the drift (the second half of the last
// step, left pending by the driver, and the first half of this one: the same forces, so the
// same increment, added twice as the two passes would add it).
#ifdef CCDM_KICK_AVX2
// The same operations on four particles at a time in AVX2 lanes (no FMA: the same doubles as
// the scalar loop below). Four particles' Vec3 are 12 consecutive doubles, three registers:
// {x0 y0 z0 x1} {y1 z1 x2 y2} {z2 x3 y3 z3}; a per-particle factor is spread over them by
// lane permutations (particle of lane k: 0001 / 1122 / 2333), gravity as {gx gy gz gx} ...
// Returns the number of particles done (a multiple of 4); the caller does the rest. Called only
// when cpu_has_avx2().
template <bool Drift, bool Fluid, bool Check, bool Twice>
__attribute__((target("avx2"))) std::size_t kick_avx2(ParticleStore& s, double dt, const Vec3& g,
                                                      const Vec3* __restrict x0, double lim2, bool& moved) {
  const std::size_t n4 = s.n_owned / 4 * 4;
  double* __restrict x = &s.x.data()->x;
  double* __restrict v = &s.v.data()->x;
  double* __restrict w = &s.omega.data()->x;
  const double* __restrict f = &s.f.data()->x;
  const double* __restrict ff = Fluid ? &s.fluid_force.data()->x : nullptr;
  const double* __restrict t = &s.torque.data()->x;
  const double* __restrict xb = Check ? &x0->x : nullptr;
  const double* __restrict im = s.inv_mass.data();
  const double* __restrict ii = s.inv_inertia.data();
  const __m256d h = _mm256_set1_pd(0.5 * dt), vdt = _mm256_set1_pd(dt), zero = _mm256_setzero_pd();
  const __m256d g0 = _mm256_setr_pd(g.x, g.y, g.z, g.x), g1 = _mm256_setr_pd(g.y, g.z, g.x, g.y),
                g2 = _mm256_setr_pd(g.z, g.x, g.y, g.z);
  bool mv = false;
  for (std::size_t i = 0; i < n4; i += 4) {
    const std::size_t k = 3 * i;
    const __m256d m = _mm256_loadu_pd(im + i);
    const __m256d a = _mm256_mul_pd(m, h);                                    // im * half_dt
    const __m256d gi = _mm256_and_pd(_mm256_cmp_pd(m, zero, _CMP_GT_OQ), h);  // im > 0 ? half_dt : 0
    const __m256d b = _mm256_mul_pd(_mm256_loadu_pd(ii + i), h);              // ii * half_dt
    const __m256d a0 = _mm256_permute4x64_pd(a, 0x40), a1 = _mm256_permute4x64_pd(a, 0xA5),
                  a2 = _mm256_permute4x64_pd(a, 0xFE);
    const __m256d q0 = _mm256_permute4x64_pd(gi, 0x40), q1 = _mm256_permute4x64_pd(gi, 0xA5),
                  q2 = _mm256_permute4x64_pd(gi, 0xFE);
    const __m256d b0 = _mm256_permute4x64_pd(b, 0x40), b1 = _mm256_permute4x64_pd(b, 0xA5),
                  b2 = _mm256_permute4x64_pd(b, 0xFE);
    __m256d f0 = _mm256_loadu_pd(f + k), f1 = _mm256_loadu_pd(f + k + 4), f2 = _mm256_loadu_pd(f + k + 8);
    if constexpr (Fluid) {
      f0 = _mm256_add_pd(f0, _mm256_loadu_pd(ff + k));
      f1 = _mm256_add_pd(f1, _mm256_loadu_pd(ff + k + 4));
      f2 = _mm256_add_pd(f2, _mm256_loadu_pd(ff + k + 8));
    }
    // dv = f * (im h) + g * gi, dw = t * (ii h), lane by lane as the scalar expression
    const __m256d dv0 = _mm256_add_pd(_mm256_mul_pd(f0, a0), _mm256_mul_pd(g0, q0));
    const __m256d dv1 = _mm256_add_pd(_mm256_mul_pd(f1, a1), _mm256_mul_pd(g1, q1));
    const __m256d dv2 = _mm256_add_pd(_mm256_mul_pd(f2, a2), _mm256_mul_pd(g2, q2));
    const __m256d dw0 = _mm256_mul_pd(_mm256_loadu_pd(t + k), b0);
    const __m256d dw1 = _mm256_mul_pd(_mm256_loadu_pd(t + k + 4), b1);
    const __m256d dw2 = _mm256_mul_pd(_mm256_loadu_pd(t + k + 8), b2);
    __m256d v0 = _mm256_loadu_pd(v + k), v1 = _mm256_loadu_pd(v + k + 4), v2 = _mm256_loadu_pd(v + k + 8);
    __m256d w0 = _mm256_loadu_pd(w + k), w1 = _mm256_loadu_pd(w + k + 4), w2 = _mm256_loadu_pd(w + k + 8);
    for (int pass = 0; pass < (Twice ? 2 : 1); ++pass) {  // the pending half first, as the scalar loop
      v0 = _mm256_add_pd(v0, dv0);
      v1 = _mm256_add_pd(v1, dv1);
      v2 = _mm256_add_pd(v2, dv2);
      w0 = _mm256_add_pd(w0, dw0);
      w1 = _mm256_add_pd(w1, dw1);
      w2 = _mm256_add_pd(w2, dw2);
    }
    _mm256_storeu_pd(v + k, v0);
    _mm256_storeu_pd(v + k + 4, v1);
    _mm256_storeu_pd(v + k + 8, v2);
    _mm256_storeu_pd(w + k, w0);
    _mm256_storeu_pd(w + k + 4, w1);
    _mm256_storeu_pd(w + k + 8, w2);
    if constexpr (Drift) {
      const __m256d x0v = _mm256_add_pd(_mm256_loadu_pd(x + k), _mm256_mul_pd(v0, vdt));
      const __m256d x1v = _mm256_add_pd(_mm256_loadu_pd(x + k + 4), _mm256_mul_pd(v1, vdt));
      const __m256d x2v = _mm256_add_pd(_mm256_loadu_pd(x + k + 8), _mm256_mul_pd(v2, vdt));
      _mm256_storeu_pd(x + k, x0v);
      _mm256_storeu_pd(x + k + 4, x1v);
      _mm256_storeu_pd(x + k + 8, x2v);
      if constexpr (Check) {
        // norm2(x - x0) = (dx dx + dy dy) + dz dz per particle, from the squared lanes
        alignas(32) double d2[12];
        const __m256d e0 = _mm256_sub_pd(x0v, _mm256_loadu_pd(xb + k));
        const __m256d e1 = _mm256_sub_pd(x1v, _mm256_loadu_pd(xb + k + 4));
        const __m256d e2 = _mm256_sub_pd(x2v, _mm256_loadu_pd(xb + k + 8));
        _mm256_store_pd(d2, _mm256_mul_pd(e0, e0));
        _mm256_store_pd(d2 + 4, _mm256_mul_pd(e1, e1));
        _mm256_store_pd(d2 + 8, _mm256_mul_pd(e2, e2));
        mv |= (d2[0] + d2[1]) + d2[2] > lim2;
        mv |= (d2[3] + d2[4]) + d2[5] > lim2;
        mv |= (d2[6] + d2[7]) + d2[8] > lim2;
        mv |= (d2[9] + d2[10]) + d2[11] > lim2;
      }
    }
  }
  moved = mv;
  return n4;
}
#endif

template <bool Drift, bool Fluid, bool Check = false, bool Twice = false>
bool kick(ParticleStore& s, double dt, const Vec3& g, const Vec3* __restrict x0 = nullptr, double lim2 = 0.0) {
  const double half_dt = 0.5 * dt;
  const std::size_t n = s.n_owned;
  std::size_t i0 = 0;
  bool moved = false;
#ifdef CCDM_KICK_AVX2
  if (cpu_has_avx2()) i0 = kick_avx2<Drift, Fluid, Check, Twice>(s, dt, g, x0, lim2, moved);
#endif
  Vec3* __restrict x = s.x.data();
  Vec3* __restrict v = s.v.data();
  Vec3* __restrict w = s.omega.data();
  const Vec3* __restrict f = s.f.data();
  const Vec3* __restrict ff = s.fluid_force.data();
  const Vec3* __restrict t = s.torque.data();
  const double* __restrict im = s.inv_mass.data();
  const double* __restrict ii = s.inv_inertia.data();
  for (std::size_t i = i0; i < n; ++i) {
    const double gi = im[i] > 0.0 ? half_dt : 0.0;  // fixed particles feel no gravity
    Vec3 dv;
    if constexpr (Fluid)
      dv = (f[i] + ff[i]) * (im[i] * half_dt) + g * gi;
    else
      dv = f[i] * (im[i] * half_dt) + g * gi;
    const Vec3 dw = t[i] * (ii[i] * half_dt);
    if constexpr (Twice) {
      v[i] += dv;
      w[i] += dw;
    }
    v[i] += dv;
    w[i] += dw;
    if constexpr (Drift) x[i] += v[i] * dt;
    if constexpr (Check) moved |= norm2(x[i] - x0[i]) > lim2;
  }
  return moved;
}

}  // namespace

void integrate_first_half(ParticleStore& s, double dt, const Vec3& g, bool fluid_force) {
  fluid_force ? kick<true, true>(s, dt, g) : kick<true, false>(s, dt, g);
}

bool integrate_first_half_moved(ParticleStore& s, double dt, const Vec3& g, bool fluid_force, const Vec3* x0,
                                double limit2) {
  return fluid_force ? kick<true, true, true>(s, dt, g, x0, limit2) : kick<true, false, true>(s, dt, g, x0, limit2);
}

void integrate_pending_and_first_half(ParticleStore& s, double dt, const Vec3& g, bool fluid_force) {
  fluid_force ? kick<true, true, false, true>(s, dt, g) : kick<true, false, false, true>(s, dt, g);
}

bool integrate_pending_and_first_half_moved(ParticleStore& s, double dt, const Vec3& g, bool fluid_force,
                                            const Vec3* x0, double limit2) {
  return fluid_force ? kick<true, true, true, true>(s, dt, g, x0, limit2)
                     : kick<true, false, true, true>(s, dt, g, x0, limit2);
}

void integrate_second_half(ParticleStore& s, double dt, const Vec3& g, bool fluid_force) {
  fluid_force ? kick<false, true>(s, dt, g) : kick<false, false>(s, dt, g);
}

double kinetic_energy(const ParticleStore& s) {
  double e = 0;
  for (std::size_t i = 0; i < s.n_owned; ++i) {
    if (s.inv_mass[i] > 0) e += 0.5 * norm2(s.v[i]) / s.inv_mass[i];
    if (s.inv_inertia[i] > 0) e += 0.5 * norm2(s.omega[i]) / s.inv_inertia[i];
  }
  return e;
}

Vec3 total_momentum(const ParticleStore& s) {
  Vec3 p;
  for (std::size_t i = 0; i < s.n_owned; ++i)
    if (s.inv_mass[i] > 0) p += s.v[i] * (1.0 / s.inv_mass[i]);
  return p;
}

}  // namespace ccdm::dem
