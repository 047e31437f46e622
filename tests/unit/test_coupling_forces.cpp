// Formulations A / A-surface / B and schemes 1 / 2 / 3 (coupling.hpp), Figure 9 reconstruction
// (PHYSICS.md 5.7) and momentum conservation.
#include <gtest/gtest.h>

#include <random>

#include "ccdm/core/error.hpp"
#include "ccdm/coupling/coupling.hpp"
#include "ccdm/coupling/uniform_bed.hpp"
#include "test_coupling_util.hpp"

using namespace ccdm;
using namespace ccdm::coupling;
using namespace ccdm::coupling::test;

namespace {
struct Fig9Row {
  double eps;
  DiFeliceForm form;
  double b1, b2, av1, av2, as1, as2;
};
// PHYSICS.md 5.7 / targets_output.txt "Fig. 9 reconstruction" (3 digits), eps 0.35 ... 0.90.
const Fig9Row fig9_rows[] = {
    {0.35, DiFeliceForm::original, 3.968, 1.595, 3.197, 2.367, 3.800, 1.764},
    {0.40, DiFeliceForm::original, 2.300, 0.915, 1.885, 1.330, 2.206, 1.009},
    {0.45, DiFeliceForm::original, 1.422, 0.560, 1.185, 0.797, 1.367, 0.615},
    {0.50, DiFeliceForm::original, 0.925, 0.361, 0.784, 0.502, 0.891, 0.395},
    {0.60, DiFeliceForm::original, 0.439, 0.169, 0.385, 0.223, 0.426, 0.182},
    {0.70, DiFeliceForm::original, 0.234, 0.089, 0.212, 0.111, 0.228, 0.095},
    {0.80, DiFeliceForm::original, 0.136, 0.051, 0.127, 0.059, 0.133, 0.053},
    {0.90, DiFeliceForm::original, 0.084, 0.031, 0.081, 0.034, 0.083, 0.032},
    {0.35, DiFeliceForm::feng2004, 1.389, 0.558, 1.119, 0.828, 1.330, 0.617},
    {0.40, DiFeliceForm::feng2004, 0.920, 0.366, 0.754, 0.532, 0.882, 0.404},
    {0.45, DiFeliceForm::feng2004, 0.640, 0.252, 0.533, 0.359, 0.615, 0.277},
    {0.50, DiFeliceForm::feng2004, 0.462, 0.181, 0.392, 0.251, 0.446, 0.197},
    {0.60, DiFeliceForm::feng2004, 0.264, 0.101, 0.231, 0.134, 0.255, 0.109},
    {0.70, DiFeliceForm::feng2004, 0.164, 0.062, 0.149, 0.077, 0.160, 0.066},
    {0.80, DiFeliceForm::feng2004, 0.109, 0.041, 0.102, 0.048, 0.107, 0.043},
    {0.90, DiFeliceForm::feng2004, 0.075, 0.028, 0.073, 0.030, 0.075, 0.029},
};
}  // namespace

TEST(CouplingForces, Figure9Reconstruction) {
  for (const Fig9Row& r : fig9_rows) {
    const DragLawVariant law = DiFelice{rho_g, mu, r.form};
    UniformBedSpec spec;
    spec.eps = r.eps;
    const auto b = uniform_binary_bed(law, Formulation::B, spec);
    const auto av = uniform_binary_bed(law, Formulation::A, spec);
    const auto as = uniform_binary_bed(law, Formulation::A_surface, spec);
    EXPECT_NEAR(b.cell_eps, r.eps, 1e-14);
    const double tol = 0.0005 + 1e-9;  // the table's printed precision
    EXPECT_NEAR(b.force_over_weight_1, r.b1, tol) << r.eps;
    EXPECT_NEAR(b.force_over_weight_2, r.b2, tol) << r.eps;
    EXPECT_NEAR(av.force_over_weight_1, r.av1, tol) << r.eps;
    EXPECT_NEAR(av.force_over_weight_2, r.av2, tol) << r.eps;
    EXPECT_NEAR(as.force_over_weight_1, r.as1, tol) << r.eps;
    EXPECT_NEAR(as.force_over_weight_2, r.as2, tol) << r.eps;
    // the sum over all particles is the same for the three rules (= (1 - eps) dV -dp/dz / ...)
    EXPECT_NEAR(av.dynamic_force_sum, b.dynamic_force_sum, 1e-12 * b.dynamic_force_sum);
    EXPECT_NEAR(as.dynamic_force_sum, b.dynamic_force_sum, 1e-12 * b.dynamic_force_sum);
    // scheme 3 with cell interpolation: particle drag == gas sink, to round-off
    for (const auto* x : {&b, &av, &as})
      EXPECT_LT(ForceReport::mismatch(x->report.particle_drag, x->report.gas_drag), 1e-13);
    // the ordering of the paper's statements
    EXPECT_GT(b.force_over_weight_1 - b.force_over_weight_2, av.force_over_weight_1 - av.force_over_weight_2);
  }
}

TEST(CouplingForces, Figure9ErgunIsUnambiguous) {
  // Ergun-Wen-Yu: model B force/weight = f^B / (m g) straight from the law.
  UniformBedSpec spec;
  spec.eps = 0.45;
  const ErgunWenYu law{rho_g, mu};
  const auto b = uniform_binary_bed(law, Formulation::B, spec);
  EXPECT_NEAR(b.force_over_weight_1, fb_bed(law, 1e-3, 0.45, 1.0) / (rho_p * sphere_volume(1e-3) * grav), 1e-12);
}

namespace {
// A random non-uniform state: binary particles with random velocities in a 4 x 1 x 5 grid,
// random cell gas velocity and pressure gradient.
struct RandomState {
  CellGrid grid{{0, 0, 0}, {0.013, 0.0081, 0.01625}, {4, 1, 5}};
  ParticleStore store;
  std::vector<Vec3> u, grad_p;
  explicit RandomState(unsigned seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    const int n = 300;
    store.resize(n);
    store.n_owned = n;
    for (int p = 0; p < n; ++p) {
      const double d = p % 3 ? 1e-3 : 2e-3;
      store.radius[p] = 0.5 * d;
      store.inv_mass[p] = 1.0 / (rho_p * sphere_volume(d));
      store.x[p] = {0.013 * U(rng), 0.0081 * U(rng), 0.01625 * U(rng)};
      store.v[p] = {U(rng) - 0.5, 0.2 * (U(rng) - 0.5), U(rng) - 0.5};
    }
    const std::size_t nc = std::size_t(grid.count());
    for (std::size_t c = 0; c < nc; ++c) {
      u.push_back({U(rng) - 0.5, 0.0, 1.0 + U(rng)});
      grad_p.push_back({100 * (U(rng) - 0.5), 0.0, -5000 * U(rng)});
    }
  }
};

ForceReport run_step(const CouplingParams& P, RandomState& s, CellFields& f, CellForces& cf) {
  const CellMap map = CellMap::serial(s.grid);
  Coupling c(P, DiFelice{rho_g, mu, DiFeliceForm::original});
  CellMoments m;
  deposit(c, s.store, map, PreviousField{}, m);
  cell_fields(c, m, map, nullptr, f);
  deposit(c, s.store, map, PreviousField{f.eps.data(), s.u.data(), f.d_mean.data()}, m);
  cell_fields(c, m, map, s.u.data(), f);
  return particle_forces(c, s.store, map, f, s.u.data(), s.grad_p.data(), cf);
}
}  // namespace

TEST(CouplingForces, MomentumConservationBySchemes) {
  for (Formulation form : {Formulation::B, Formulation::A, Formulation::A_surface}) {
    CouplingParams P;
    P.formulation = form;
    P.voidage = VoidageMethod::divided;
    CellFields f;
    CellForces cf;
    // scheme 3, cell values: exact (round-off)
    RandomState s(11);
    P.scheme = 3;
    auto rep = run_step(P, s, f, cf);
    EXPECT_LT(ForceReport::mismatch(rep.particle_drag, rep.gas_drag), 1e-13);
    EXPECT_GT(norm(rep.gas_drag), 0.0);
    // the per-cell drag output equals each cell's gas sink
    const double dv = s.grid.cell_volume();
    for (std::size_t c = 0; c < f.beta.size(); ++c) {
      const Vec3 sink = (f.beta[c] * dv) * (s.u[c] - f.u_s[c]);
      EXPECT_LT(norm(cf.drag[c] - sink), 1e-12 * (norm(sink) + 1e-30));
    }
    // the per-cell totals add up to the particle totals
    Vec3 tot{};
    for (const Vec3& t : cf.total) tot += t;
    EXPECT_LT(norm(tot - rep.particle_total), 1e-12 * norm(rep.particle_total));
    // scheme 2: conservative by construction
    P.scheme = 2;
    rep = run_step(P, s, f, cf);
    EXPECT_LT(ForceReport::mismatch(rep.particle_drag, rep.gas_drag), 1e-13);
    // scheme 1: not conservative, and the mismatch is reported
    P.scheme = 1;
    rep = run_step(P, s, f, cf);
    EXPECT_GT(ForceReport::mismatch(rep.particle_drag, rep.gas_drag), 1e-3);
    // scheme 3 with trilinear interpolation: close, not exact
    P.scheme = 3;
    P.interpolation = Interpolation::trilinear;
    rep = run_step(P, s, f, cf);
    const double mm = ForceReport::mismatch(rep.particle_drag, rep.gas_drag);
    EXPECT_GT(mm, 1e-12);
    EXPECT_LT(mm, 0.5);
    EXPECT_EQ(rep.n_interp_missing, 0u);
  }
}

TEST(CouplingForces, CellTotalsEqualTheParticlesForces) {
  // With cell values the per-cell totals come from the cell moments, not from the particle
  // sweep: over the grid they must add up to the particles' own forces (buoyancy, pressure,
  // drag) for every formulation and scheme; with trilinear the sweep's own shares do.
  for (Formulation form : {Formulation::B, Formulation::A, Formulation::A_surface})
    for (int scheme : {1, 2, 3})
      for (Interpolation in : {Interpolation::cell, Interpolation::trilinear}) {
        CouplingParams P;
        P.formulation = form;
        P.scheme = scheme;
        P.interpolation = in;
        RandomState s(21);
        CellFields f;
        CellForces cf;
        const auto rep = run_step(P, s, f, cf);
        Vec3 tot{}, drag{};
        for (const Vec3& t : cf.total) tot += t;
        for (const Vec3& t : cf.drag) drag += t;
        Vec3 per_particle{};
        for (std::size_t p = 0; p < s.store.n_owned; ++p) per_particle += s.store.fluid_force[p];
        EXPECT_LT(norm(tot - per_particle), 1e-12 * norm(per_particle)) << int(form) << " " << scheme << int(in);
        EXPECT_LT(norm(per_particle - rep.particle_total), 1e-12 * norm(per_particle));
        EXPECT_LT(norm(drag - rep.particle_drag), 1e-12 * norm(rep.particle_drag) + 1e-300)
            << int(form) << " " << scheme << int(in);
      }
}

TEST(CouplingForces, PressureRules) {
  // The cell totals of the pressure force are the same for A (volume) and A-surface, and
  // equal -(sum V_p) grad p per cell; B has none. Buoyancy is -rho_g V g for every particle.
  RandomState s(5);
  CouplingParams P;
  P.voidage = VoidageMethod::divided;
  CellFields f;
  CellForces ca, cs, cb;
  P.formulation = Formulation::A;
  run_step(P, s, f, ca);
  P.formulation = Formulation::A_surface;
  run_step(P, s, f, cs);
  P.formulation = Formulation::B;
  run_step(P, s, f, cb);
  for (std::size_t c = 0; c < f.eps.size(); ++c) {
    const Vec3 pa = ca.total[c] - ca.drag[c], ps = cs.total[c] - cs.drag[c];
    EXPECT_LT(norm(pa - ps), 1e-12 * (norm(pa) + 1e-30));
    const Vec3 buoy = (-rho_g * f.solid_volume[c]) * P.gravity;
    EXPECT_LT(norm(cb.total[c] - cb.drag[c] - buoy), 1e-12 * (norm(buoy) + 1e-30));
    EXPECT_LT(norm(pa - buoy + f.solid_volume[c] * s.grad_p[c]), 1e-12 * (norm(pa) + 1e-30));
  }
}

TEST(CouplingForces, SurfaceRuleEqualsVolumeRuleForMonosized) {
  RandomState s(9);
  for (std::size_t p = 0; p < s.store.size(); ++p) {
    s.store.radius[p] = 0.5e-3;
    s.store.inv_mass[p] = 1.0 / (rho_p * sphere_volume(1e-3));
  }
  CouplingParams P;
  CellFields f;
  CellForces cf;
  P.formulation = Formulation::A;
  run_step(P, s, f, cf);
  const auto fa = s.store.fluid_force;
  P.formulation = Formulation::A_surface;
  run_step(P, s, f, cf);
  for (std::size_t p = 0; p < fa.size(); ++p) EXPECT_LT(norm(fa[p] - s.store.fluid_force[p]), 1e-12 * norm(fa[p]));
}

TEST(CouplingForces, VoidageClipIsCounted) {
  // centroid voidage with many particles in one small cell
  const CellGrid g{{0, 0, 0}, {0.003, 0.003, 0.003}, {1, 1, 1}};
  const CellMap map = CellMap::serial(g);
  ParticleStore st;
  st.resize(20);
  st.n_owned = 20;
  for (int p = 0; p < 20; ++p) {
    st.radius[p] = 1e-3;
    st.x[p] = {0.0015, 0.0015, 0.0015};
  }
  CouplingParams P;
  Coupling c(P, ErgunWenYu{rho_g, mu});
  CellMoments m;
  CellFields f;
  deposit(c, st, map, PreviousField{}, m);
  cell_fields(c, m, map, nullptr, f);
  EXPECT_EQ(f.n_clipped, 1u);
  EXPECT_EQ(f.eps[0], P.eps_min);
}

TEST(CouplingForces, FromCaseAndRegistry) {
  Case cs;
  cs.domain.gravity = {0.0, 0.0, -9.81};
  Gas g;
  g.formulation = Formulation::A_surface;
  g.drag = DragLaw::ergun_wen_yu;
  g.coupling_scheme = 2;
  g.voidage = VoidageMethod::centroid;
  cs.gas = g;
  const Coupling c(cs);
  EXPECT_EQ(c.params.scheme, 2);
  EXPECT_EQ(c.params.formulation, Formulation::A_surface);
  EXPECT_EQ(c.params.voidage, VoidageMethod::centroid);
  EXPECT_TRUE(std::holds_alternative<ErgunWenYu>(c.law));
  EXPECT_NE(describe(c).find("ergun-wen-yu"), std::string::npos);
  // registry rows, in variant order, each with a name, description and reference
  for (std::size_t i = 0; i < drag_registry.size(); ++i) {
    EXPECT_EQ(make_drag_law(drag_registry[i].law, rho_g, mu).index(), i);
    EXPECT_FALSE(drag_registry[i].description.empty());
    EXPECT_FALSE(drag_registry[i].reference.empty());
    EXPECT_EQ(drag_row(drag_registry[i].law).name, drag_registry[i].name);
  }
  cs.domain.lo = {0, 0, 0};
  cs.domain.hi = {0.065, 0.0081, 0.26};
  cs.domain.boundaries[1] = BoundaryKind::periodic;
  const CellGrid gg = gas_grid(cs);
  EXPECT_EQ(gg.n[2], 80);
  EXPECT_NEAR(gg.cell_volume(), 8.555625e-08, 1e-20);  // PHYSICS.md 3.2
  EXPECT_TRUE(periodic_axes(cs)[1]);
  EXPECT_FALSE(periodic_axes(cs)[0]);
  cs.gas->coupling_scheme = 4;
  EXPECT_THROW({ const Coupling bad(cs); }, ccdm::Error);
}

TEST(CouplingForces, WithoutCellDragTheSameForces) {
  // particle_forces(..., cell_drag = false) (what the driver runs): out.drag stays empty and
  // the particle forces, the per-cell totals and the report are those of the full call, bit
  // for bit, for every formulation, schemes 2 and 3 and both interpolations.
  for (Formulation form : {Formulation::B, Formulation::A, Formulation::A_surface})
    for (int scheme : {2, 3})
      for (Interpolation interp : {Interpolation::cell, Interpolation::trilinear}) {
        CouplingParams P;
        P.formulation = form;
        P.voidage = VoidageMethod::divided;
        P.scheme = scheme;
        P.interpolation = interp;
        RandomState s(23);
        const CellMap map = CellMap::serial(s.grid);
        Coupling c(P, DiFelice{rho_g, mu, DiFeliceForm::original});
        CellMoments m;
        CellFields f;
        deposit(c, s.store, map, PreviousField{}, m);
        cell_fields(c, m, map, nullptr, f);
        CellForces full, lean;
        const ForceReport a = particle_forces(c, s.store, map, f, s.u.data(), s.grad_p.data(), full);
        const std::vector<Vec3> fa = s.store.fluid_force;
        const ForceReport b = particle_forces(c, s.store, map, f, s.u.data(), s.grad_p.data(), lean, false);
        EXPECT_TRUE(lean.drag.empty());
        ASSERT_EQ(full.total.size(), lean.total.size());
        for (std::size_t i = 0; i < full.total.size(); ++i) {
          EXPECT_EQ(full.total[i].x, lean.total[i].x);
          EXPECT_EQ(full.total[i].z, lean.total[i].z);
        }
        for (std::size_t p = 0; p < fa.size(); ++p) {
          EXPECT_EQ(fa[p].x, s.store.fluid_force[p].x);
          EXPECT_EQ(fa[p].z, s.store.fluid_force[p].z);
        }
        EXPECT_EQ(a.particle_total.z, b.particle_total.z);
        EXPECT_EQ(a.gas_drag.z, b.gas_drag.z);
      }
}
