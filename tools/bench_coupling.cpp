// Coupling-layer benchmark: ns per particle for deposit / cell_fields / particle_forces on the
// Feng & Yu (2004) quasi-2D bed (20 x 1 x 80 cells of 3.25 mm, 8.1 mm thick; 1 mm and 2 mm
// spheres in equal volume, random well-mixed positions at eps ~ 0.45 over the lower bed),
// scheme 3, Di Felice (feng2004 form), for voidage centroid | divided and formulation
// B | A-surface. Prints medians of `repeats` timed steps and a checksum of the forces (the
// checksum must not change between code versions beyond round-off).
//   bench_coupling [n_particles=25000] [repeats=15] [out_file|-] [only_config 0..3]
// (only_config runs one of the 4 configurations, for callgrind instruction counts.)
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <random>
#include <string>
#include <vector>

#include "ccdm/coupling/coupling.hpp"

using namespace ccdm;
using namespace ccdm::coupling;

namespace {

// Thread CPU time (ns): the machine is shared and loaded, wall-clock time includes the time
// the thread waits for a core.
double cpu_ns() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e9 * double(t.tv_sec) + double(t.tv_nsec);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const std::size_t n = argc > 1 ? std::size_t(std::atol(argv[1])) : 25000;
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 15;
  const char* out_path = argc > 3 && std::string(argv[3]) != "-" ? argv[3] : nullptr;
  const int only = argc > 4 ? std::atoi(argv[4]) : -1;
  int config = -1;

  const double h = 3.25e-3, ly = 8.1e-3;
  CellGrid grid{{0, 0, 0}, {20 * h, ly, 80 * h}, {20, 1, 80}};
  const CellMap map = CellMap::serial(grid);
  // Equal solid volume of both sizes: n1 = 8 n2.
  const std::size_t n2 = n / 9, n1 = n - n2;
  ParticleStore store;
  store.resize(n);
  store.n_owned = n;
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  double vs = 0.0;
  for (std::size_t p = 0; p < n; ++p) {
    const double d = p < n1 ? 1e-3 : 2e-3;
    store.id[p] = std::int64_t(p);
    store.radius[p] = 0.5 * d;
    vs += sphere_volume(d);
  }
  const double bed_h = vs / 0.55 / (20 * h * ly);  // solid fraction 0.55 over the bed
  for (std::size_t p = 0; p < n; ++p) {
    const double r = store.radius[p];
    store.x[p] = {r + (20 * h - 2 * r) * U(rng), r + (ly - 2 * r) * U(rng), r + (bed_h - 2 * r) * U(rng)};
    store.v[p] = {0.05 * (U(rng) - 0.5), 0.01 * (U(rng) - 0.5), 0.1 * (U(rng) - 0.5)};
  }
  std::shuffle(store.x.begin(), store.x.end(), rng);  // mix sizes and positions
  // A smooth gas field on the cells.
  const std::size_t nc = map.n_local;
  std::vector<Vec3> u(nc), grad_p(nc);
  for (std::size_t c = 0; c < nc; ++c) {
    const auto ijk = grid.ijk(std::int64_t(c));
    u[c] = {0.1 * std::sin(0.3 * ijk[0]), 0.0, 1.5 + 0.2 * std::cos(0.1 * ijk[2])};
    grad_p[c] = {0.0, 0.0, -4000.0 - 10.0 * ijk[2]};
  }

  std::string text;
  char line[512];
  std::snprintf(line, sizeof line,
                "bench_coupling: %zu particles (%zu of 1 mm, %zu of 2 mm), grid 20x1x80, bed height "
                "%.4f m, scheme 3, di-felice feng2004, %d repeats (median thread-CPU ns per particle)\n",
                n, n1, n2, bed_h, repeats);
  text += line;
  std::snprintf(line, sizeof line, "%-10s %-10s %10s %12s %16s %10s   %-45s %s\n", "voidage", "form", "deposit",
                "cell_fields", "particle_forces", "total", "checksum sum|f|, sum eps", "weights (part of deposit)");
  text += line;
  for (VoidageMethod vm : {VoidageMethod::centroid, VoidageMethod::divided})
    for (Formulation fm : {Formulation::B, Formulation::A_surface}) {
      if (++config != only && only >= 0) continue;
      CouplingParams P;
      P.formulation = fm;
      P.scheme = 3;
      P.voidage = vm;
      Coupling c(P, make_drag_law(DragLaw::di_felice, P.rho_g, P.mu, DiFeliceForm::feng2004));
      CellMoments m;
      CellFields f;
      CellForces cf;
      // The first-step voidage, then timed steps at that previous field.
      deposit(c, store, map, PreviousField{}, m);
      cell_fields(c, m, map, nullptr, f);
      const std::vector<double> eps_prev = f.eps, dm_prev = f.d_mean;
      const PreviousField prev{eps_prev.data(), u.data(), dm_prev.data()};
      std::vector<double> td, tc, tf, tw;
      double chk_f = 0.0, chk_e = 0.0;
      ParticleWeights wt;
      for (int r = 0; r < repeats; ++r) {
        const double tw0 = cpu_ns();
        compute_weights(store, map, vm, wt);  // what deposit computes first
        tw.push_back((cpu_ns() - tw0) / double(n));
        const double t0 = cpu_ns();
        deposit(c, store, map, prev, m);
        const double t1 = cpu_ns();
        cell_fields(c, m, map, u.data(), f);
        const double t2 = cpu_ns();
        particle_forces(c, store, map, f, u.data(), grad_p.data(), cf);
        const double t3 = cpu_ns();
        auto ns = [&](double a, double b) { return (b - a) / double(n); };
        td.push_back(ns(t0, t1));
        tc.push_back(ns(t1, t2));
        tf.push_back(ns(t2, t3));
        if (r == 0) {
          for (std::size_t p = 0; p < n; ++p) chk_f += norm(store.fluid_force[p]);
          for (std::size_t i = 0; i < nc; ++i) chk_e += f.eps[i];
        }
      }
      const double a = median(td), b = median(tc), d = median(tf);
      std::snprintf(line, sizeof line, "%-10s %-10s %10.1f %12.1f %16.1f %10.1f   %.15e %.15e %10.1f\n",
                    vm == VoidageMethod::divided ? "divided" : "centroid", fm == Formulation::B ? "B" : "A-surface", a,
                    b, d, a + b + d, chk_f, chk_e, median(tw));
      text += line;
    }
  std::fputs(text.c_str(), stdout);
  if (out_path) {
    if (FILE* fp = std::fopen(out_path, "a")) {
      std::fputs(text.c_str(), fp);
      std::fclose(fp);
    }
  }
  return 0;
}
