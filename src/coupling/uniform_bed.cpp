// Uniform binary bed through the coupling pipeline (see include/ccdm/coupling/uniform_bed.hpp).
#include "ccdm/coupling/uniform_bed.hpp"

#include <cmath>

namespace ccdm::coupling {

UniformBedResult uniform_binary_bed(const DragLawVariant& law, Formulation formulation, const UniformBedSpec& s,
                                    double rho_g) {
  const int n1 = int(std::lround(s.n2 * std::pow(s.d2 / s.d1, 3)));
  const int n = n1 + s.n2;
  ParticleStore store;
  store.resize(std::size_t(n));
  store.n_owned = std::size_t(n);
  double vs = 0.0;
  for (int p = 0; p < n; ++p) {
    const double d = p < n1 ? s.d1 : s.d2;
    store.id[p] = p;
    store.species[p] = p < n1 ? 0 : 1;
    store.radius[p] = 0.5 * d;
    store.inv_mass[p] = 1.0 / (s.rho_p * sphere_volume(d));
    vs += sphere_volume(d);
  }
  // One cell of volume V_s / (1 - eps); positions spread over it (overlaps are irrelevant here).
  const double side = std::cbrt(vs / (1.0 - s.eps));
  CellGrid grid{{0, 0, 0}, {side, side, side}, {1, 1, 1}};
  const CellMap map = CellMap::serial(grid);
  for (int p = 0; p < n; ++p) {
    const double t = (p + 0.5) / n;
    store.x[p] = {side * t, side * std::fmod(7.0 * t, 1.0), side * std::fmod(13.0 * t, 1.0)};
  }
  CouplingParams P;
  P.rho_g = rho_g;
  P.mu = std::visit([](const auto& l) { return l.mu; }, law);
  P.gravity = {0.0, 0.0, -s.g};
  P.formulation = formulation;
  P.scheme = 3;
  P.voidage = VoidageMethod::divided;
  P.interpolation = Interpolation::cell;
  Coupling c(P, law);
  CellMoments m;
  CellFields f;
  // First pass: the voidage; second pass: k_i at that voidage and the slip U/eps.
  deposit(c, store, map, PreviousField{}, m);
  cell_fields(c, m, map, nullptr, f);
  const double eps = f.eps[0];
  std::vector<Vec3> u(1, Vec3{0.0, 0.0, s.U / eps});
  deposit(c, store, map, PreviousField{f.eps.data(), u.data(), f.d_mean.data()}, m);
  cell_fields(c, m, map, u.data(), f);
  // Uniform-bed balance: -dp/dz = (1/dV) sum_i f^B_i (model-B drag, any formulation).
  double sum_fb = 0.0;
  for (int p = 0; p < n; ++p)
    sum_fb += drag_k(law, DragInput{2 * store.radius[p], eps, s.U / eps, 0.0}, true) * (s.U / eps);
  UniformBedResult r;
  r.cell_eps = eps;
  r.minus_dpdz = sum_fb / grid.cell_volume();
  std::vector<Vec3> grad_p(1, Vec3{0.0, 0.0, -r.minus_dpdz});
  CellForces cf;
  r.report = particle_forces(c, store, map, f, u.data(), grad_p.data(), cf);
  double s1 = 0, s2 = 0;
  for (int p = 0; p < n; ++p) {
    const double vp = sphere_volume(2 * store.radius[p]);
    const double dyn = store.fluid_force[p].z - rho_g * vp * s.g;  // minus static buoyancy
    const double weight = s.g / store.inv_mass[p];
    (p < n1 ? s1 : s2) += dyn / weight;
    r.dynamic_force_sum += dyn;
  }
  r.force_over_weight_1 = s1 / n1;
  r.force_over_weight_2 = s2 / s.n2;
  return r;
}

}  // namespace ccdm::coupling
