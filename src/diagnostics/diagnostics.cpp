// Diagnostics kernels (see include/ccdm/diagnostics/diagnostics.hpp for the definitions).
#include "ccdm/diagnostics/diagnostics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "ccdm/core/error.hpp"

namespace ccdm::diagnostics {

namespace {
double mass_of(double inv_mass) { return inv_mass > 0 ? 1.0 / inv_mass : 0.0; }
double volume_of(double r) { return 4.0 / 3.0 * std::numbers::pi * r * r * r; }
}  // namespace

double kinetic_energy(const ParticleStore& p) {
  double e = 0;
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    if (p.inv_mass[i] > 0) e += 0.5 * norm2(p.v[i]) / p.inv_mass[i];
    if (p.inv_inertia[i] > 0) e += 0.5 * norm2(p.omega[i]) / p.inv_inertia[i];
  }
  return e;
}

std::vector<double> species_sums(const ParticleStore& p, int n_species, const Vec3& gravity) {
  std::vector<double> s(std::size_t(4 * n_species), 0.0);
  const double g = norm(gravity);
  const Vec3 up = g > 0 ? -gravity / g : Vec3{0, 0, 1};
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    const int sp = p.species[i];
    CCDM_ASSERT(sp >= 0 && sp < n_species);
    double* a = s.data() + 4 * sp;
    a[0] += 1;
    a[1] += p.x[i].z;
    a[2] += dot(p.fluid_force[i], up);
    a[3] += mass_of(p.inv_mass[i]) * g;
  }
  return s;
}

SpeciesStats finish_species_stats(std::span<const double> sums, int n_species) {
  CCDM_CHECK(sums.size() == std::size_t(4 * n_species), "species sums: wrong size");
  SpeciesStats r;
  for (int sp = 0; sp < n_species; ++sp) {
    const double* a = sums.data() + 4 * sp;
    r.count.push_back(a[0]);
    r.mean_z.push_back(a[0] > 0 ? a[1] / a[0] : nan);
    r.fz_fluid_over_weight.push_back(a[3] > 0 ? a[2] / a[3] : nan);
  }
  return r;
}

std::vector<double> lacey_local_sums(const ParticleStore& p, const LaceySampling& s) {
  std::vector<double> out(std::size_t(3 * s.grid.count()), 0.0);
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    const auto k = std::size_t(s.grid.cell_of(p.x[i]));
    const double vol = volume_of(p.radius[i]);
    out[3 * k] += 1;
    if (p.species[i] == 0) out[3 * k + 1] += vol;
    out[3 * k + 2] += vol;
  }
  return out;
}

double finish_lacey(std::span<const double> sums, const LaceySampling& s, int n_species) {
  CCDM_CHECK(sums.size() == std::size_t(3 * s.grid.count()), "lacey sums: wrong size");
  if (n_species < 2) return nan;
  double n = 0, sum_x = 0, sum_x2 = 0, sum_count = 0;
  for (std::size_t k = 0; k < std::size_t(s.grid.count()); ++k) {
    const double count = sums[3 * k];
    if (count < s.min_particles || count <= 0 || sums[3 * k + 2] <= 0) continue;
    const double x = sums[3 * k + 1] / sums[3 * k + 2];
    n += 1;
    sum_x += x;
    sum_x2 += x * x;
    sum_count += count;
  }
  if (n == 0) return nan;
  const double p = sum_x / n;
  const double s2 = std::max(0.0, sum_x2 / n - p * p);
  const double s0 = sum_x / n - p * p;  // = p(1-p), written so that pure samples give s2 == s0
  const double nbar = sum_count / n;
  if (!(s0 > 0) || nbar <= 1) return nan;
  const double sr = s0 / nbar;
  return (s0 - s2) / (s0 - sr);
}

std::array<double, 2> bed_extent_local(const ParticleStore& p) {
  double lo = std::numeric_limits<double>::infinity(), neg_hi = lo;
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    lo = std::min(lo, p.x[i].z);
    neg_hi = std::min(neg_hi, -p.x[i].z);
  }
  return {lo, neg_hi};
}

std::vector<double> profile_local_sums(const ParticleStore& p, int n_species, double z_lo, double z_hi, int layers) {
  CCDM_CHECK(layers > 0, "profile: layers must be positive");
  std::vector<double> out(std::size_t(2 * layers * n_species), 0.0);
  const double h = (z_hi - z_lo) / layers;
  for (std::size_t i = 0; i < p.n_owned; ++i) {
    int l = h > 0 ? int(std::floor((p.x[i].z - z_lo) / h)) : 0;
    l = std::clamp(l, 0, layers - 1);
    const std::size_t k = 2 * (std::size_t(l) * n_species + std::size_t(p.species[i]));
    out[k] += 1;
    out[k + 1] += mass_of(p.inv_mass[i]);
  }
  return out;
}

Profile finish_profile(std::span<const double> sums, int n_species, double z_lo, double z_hi, int layers) {
  CCDM_CHECK(sums.size() == std::size_t(2 * layers * n_species), "profile sums: wrong size");
  Profile r;
  r.layers = layers;
  r.n_species = n_species;
  const bool empty = !std::isfinite(z_lo) || !std::isfinite(z_hi);
  const double h = empty ? 0.0 : (z_hi - z_lo) / layers;
  for (int l = 0; l <= layers; ++l) r.z_edges.push_back(empty ? nan : (l == layers ? z_hi : z_lo + l * h));
  for (int l = 0; l < layers; ++l) {
    double total = 0;
    for (int sp = 0; sp < n_species; ++sp) total += sums[2 * (std::size_t(l) * n_species + sp) + 1];
    for (int sp = 0; sp < n_species; ++sp) {
      const std::size_t k = 2 * (std::size_t(l) * n_species + sp);
      r.count.push_back(sums[k]);
      r.mass_fraction.push_back(total > 0 ? sums[k + 1] / total : nan);
    }
  }
  return r;
}

std::array<double, 4> pressure_drop_local(const CellGrid& grid, std::span<const std::int64_t> owned_cells,
                                          std::span<const double> pressure) {
  CCDM_CHECK(owned_cells.size() == pressure.size(), "pressure_drop_local: size mismatch");
  std::array<double, 4> s{0, 0, 0, 0};
  const std::int64_t layer = std::int64_t(grid.n[0]) * grid.n[1];
  const std::int64_t top0 = layer * (grid.n[2] - 1);
  for (std::size_t i = 0; i < owned_cells.size(); ++i) {
    const std::int64_t c = owned_cells[i];
    if (c < layer) {
      s[0] += pressure[i];
      s[1] += 1;
    }
    if (c >= top0) {
      s[2] += pressure[i];
      s[3] += 1;
    }
  }
  return s;
}

double finish_pressure_drop(const std::array<double, 4>& s) {
  if (s[1] <= 0 || s[3] <= 0) return nan;
  return s[0] / s[1] - s[2] / s[3];
}

}  // namespace ccdm::diagnostics
