// Velocity Verlet (see integrator.hpp).
#include "ccdm/dem/integrator.hpp"

namespace ccdm::dem {
namespace {

// Half kick (v, omega) and, with Drift, the drift of the positions in the same pass over the
// particles (the same operations per particle as a kick loop followed by a drift loop, so
// bit-identical results, with half the memory traffic).
// Twice: the same half kick applied two times before the drift (the second half of the last
// step, left pending by the driver, and the first half of this one: the same forces, so the
// same increment, added twice as the two passes would add it).
template <bool Drift, bool Fluid, bool Check = false, bool Twice = false>
bool kick(ParticleStore& s, double dt, const Vec3& g, const Vec3* __restrict x0 = nullptr, double lim2 = 0.0) {
  const double half_dt = 0.5 * dt;
  const std::size_t n = s.n_owned;
  Vec3* __restrict x = s.x.data();
  Vec3* __restrict v = s.v.data();
  Vec3* __restrict w = s.omega.data();
  const Vec3* __restrict f = s.f.data();
  const Vec3* __restrict ff = s.fluid_force.data();
  const Vec3* __restrict t = s.torque.data();
  const double* __restrict im = s.inv_mass.data();
  const double* __restrict ii = s.inv_inertia.data();
  bool moved = false;
  for (std::size_t i = 0; i < n; ++i) {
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
