// Diagnostics: the statistics of timeseries.csv and profile_<phase>.csv, as plain functions
// over a rank's owned particles (or owned cells). No MPI and no I/O here: each statistic is
// split into (1) a function returning this rank's LOCAL partial sums as a flat array of
// doubles, which the driver sums over all ranks (MPI_Allreduce, MPI_SUM; min/max where
// stated), and (2) a `finish_*` function turning the GLOBAL sums into the statistic.
// Values that are undefined (no particles, one species, gravity zero, ...) are NaN;
// the timeseries writer prints NaN as an empty cell.
#pragma once
#include <array>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "ccdm/core/cell_grid.hpp"
#include "ccdm/core/vec3.hpp"
#include "ccdm/particles/particle_store.hpp"

namespace ccdm::diagnostics {

inline constexpr double nan = std::numeric_limits<double>::quiet_NaN();

// ---------------------------------------------------------------------------------------
// Kinetic energy, translational + rotational, of the owned particles [0, n_owned):
//   E = sum_i ( m_i |v_i|^2 / 2 + I_i |w_i|^2 / 2 ),  m_i = 1/inv_mass, I_i = 1/inv_inertia.
// Particles with inv_mass == 0 (fixed) contribute nothing. LOCAL sum: MPI_SUM it.
double kinetic_energy(const ParticleStore& p);

// ---------------------------------------------------------------------------------------
// Per-species sums for mean_z_<s> and fz_fluid_over_weight_<s> (SPEC timeseries).
// Layout of the flat array (size 4 * n_species): for species s,
//   [4s+0] count, [4s+1] sum of z, [4s+2] sum of the vertical particle-fluid force
//   (fluid_force . up, up = -g/|g|), [4s+3] sum of the weights m |g|.
// LOCAL sums: MPI_SUM them.
std::vector<double> species_sums(const ParticleStore& p, int n_species, const Vec3& gravity);

struct SpeciesStats {
  std::vector<double> count;                 // particles per species
  std::vector<double> mean_z;                // m; NaN when count == 0
  std::vector<double> fz_fluid_over_weight;  // sum F_up / sum m|g| (= mean of F_up/(m g) for a
                                             // monosized species); NaN when no weight
};
SpeciesStats finish_species_stats(std::span<const double> global_sums, int n_species);

// ---------------------------------------------------------------------------------------
// Lacey (1954) mixing index, PHYSICS.md 4.1.
// Sample grid: `cells` equal boxes over the domain box [lo, hi] (output.lacey.cells);
// particles are assigned by centre (clamped into the grid).
// "Flotsam" is species 0 (the first species); with more than two species, species 0 is
// compared with all other species together (binary flotsam / rest).
// For every sample k: N_k = particle count, x_k = flotsam volume / total particle volume.
// Samples with N_k < min_particles are dropped; over the n kept samples:
//   p    = mean of x_k                      (sample mean, so a fully segregated bed of pure
//                                            samples gives S^2 = S0^2 exactly, M = 0)
//   S^2  = (1/n) sum_k x_k^2 - p^2          (population variance, >= 0)
//   S0^2 = p (1 - p)                        (fully segregated)
//   SR^2 = p (1 - p) / Nbar, Nbar = (1/n) sum_k N_k   (random mixture)
//   M    = (S0^2 - S^2) / (S0^2 - SR^2)
// M is NaN when undefined: fewer than two species, no kept sample, p = 0 or 1, Nbar <= 1.
// Layout of the LOCAL sums (size 3 * n_samples): [3k+0] count of all particles,
// [3k+1] flotsam volume, [3k+2] volume of all particles. MPI_SUM them.
struct LaceySampling {
  CellGrid grid;          // sample grid over the domain box
  int min_particles = 5;  // N_min
};
std::vector<double> lacey_local_sums(const ParticleStore& p, const LaceySampling& s);
double finish_lacey(std::span<const double> global_sums, const LaceySampling& s, int n_species);

// ---------------------------------------------------------------------------------------
// Vertical profile of the frozen bed (PHYSICS.md 4.2, profile_<phase>.csv).
// `layers` (output.profile.layers) layers of equal thickness spanning the particle BED, from
// the lowest to the highest particle centre (not the domain height, which would leave the
// upper layers of a settled bed empty). A particle on the top edge goes to the top layer.
// Three steps:
//   1. bed_extent_local: {min z, -max z} of the owned centres ({+inf, +inf} when none):
//      MPI_MIN both entries, then z_lo = r[0], z_hi = -r[1].
//   2. profile_local_sums(p, n_species, z_lo, z_hi, layers): flat array (size
//      2 * layers * n_species): [2(l n_species + s) + 0] count, [... + 1] mass. MPI_SUM it.
//   3. finish_profile: per layer and species the count and the mass fraction
//      (mass of species s in the layer / mass of all particles in the layer; NaN when empty).
// When the bed has zero height (all centres at one z, or one particle) every particle is in
// layer 0.
std::array<double, 2> bed_extent_local(const ParticleStore& p);
std::vector<double> profile_local_sums(const ParticleStore& p, int n_species, double z_lo, double z_hi, int layers);
struct Profile {
  int layers = 0;
  int n_species = 0;
  std::vector<double> z_edges;        // layers + 1 edges, z_edges[l] = z_lo of layer l
  std::vector<double> count;          // [l * n_species + s]
  std::vector<double> mass_fraction;  // [l * n_species + s]
};
Profile finish_profile(std::span<const double> global_sums, int n_species, double z_lo, double z_hi, int layers);

// ---------------------------------------------------------------------------------------
// Pressure drop (SPEC timeseries): area-averaged pressure of the bottom cell layer (k = 0)
// minus that of the top cell layer (k = nz - 1), Pa. All cells of a layer have the same
// area, so the area average is the plain mean over the layer's cells.
// LOCAL sums over the owned cells (global indices `owned_cells`, pressure[i] of
// owned_cells[i]): {sum p bottom, cells bottom, sum p top, cells top}; MPI_SUM them.
std::array<double, 4> pressure_drop_local(const CellGrid& grid, std::span<const std::int64_t> owned_cells,
                                          std::span<const double> pressure);
double finish_pressure_drop(const std::array<double, 4>& global_sums);

// max_overlap_ratio comes from the DEM contact sweep (largest overlap / smaller diameter of
// the pair, MPI_MAX over ranks); nothing to compute here.

}  // namespace ccdm::diagnostics
