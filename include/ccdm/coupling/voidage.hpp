// Particle-to-cell weights (case key gas.voidage) and their use for every deposited moment.
//
// centroid: a particle belongs wholly to the cell of its centre (weight 1).
// divided:  a particle's weight in cell c is vol(sphere ∩ cell c) / V_p, computed exactly
//           (sphere_box.hpp; relative accuracy ~1e-13, weights summing to 1 to round-off).
//           The first and last cells along a non-periodic axis extend to -inf / +inf, so the
//           part of a sphere beyond the grid counts in the boundary cell; with 1 cell along an
//           axis the whole extent counts. Along a periodic axis the overlap wraps around.
// A particle may span at most 4 cells per axis (d <= 3 h). The SAME weights deposit volume,
// k, k v and forces and interpolate cell values back (Interpolation::cell), which makes the
// coupling momentum-conservative. Weights for cells absent from the rank (local index -1) are
// folded into the particle's own (home) cell and counted in n_folded.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "ccdm/case/case.hpp"
#include "ccdm/coupling/cell_map.hpp"
#include "ccdm/particles/particle_store.hpp"

namespace ccdm::coupling {

// CSR table over the owned particles: row p = entries [offset[p], offset[p+1]).
struct ParticleWeights {
  // compute_weights leaves kRowPad zero entries (cell 0, weight 0) after the last row, so a
  // kernel may read the first kRowPad entries of any row without a bound check and mask the
  // ones past the row's end (branch-free sweeps: a row's length is random, its branch
  // unpredictable). Rows appended by sphere_weights carry no padding.
  static constexpr std::size_t kRowPad = 4;
  std::vector<std::uint32_t> offset{0};
  std::vector<int> cell;  // local cell index
  std::vector<double> w;  // weight, a row sums to 1
  std::vector<int> home;  // local cell of the particle centre
  std::size_t n_folded = 0;

  std::size_t size() const { return home.size(); }
  void clear() {
    offset.assign(1, 0);
    cell.clear();
    w.clear();
    home.clear();
    n_folded = 0;
  }
};

// Weights of one sphere (centre x, radius r): appends (local cell, weight) pairs to `out`.
void sphere_weights(const CellMap& map, VoidageMethod method, const Vec3& x, double r, ParticleWeights& out);

// The divided weights of one sphere through the general 3D lattice of G values only (no
// closed-form shortcuts): the reference the fast paths of sphere_weights must equal bit for bit.
void sphere_weights_lattice(const CellMap& map, const Vec3& x, double r, ParticleWeights& out);

// Weights of the owned particles of `store`. On a non-periodic grid with one cell through an
// axis (a quasi-2D bed) the divided rows of blocks of spheres are computed in vector loops (an
// AVX-512F or AVX2 clone when the CPU has it, else the scalar one: the same doubles either way,
// CCDM_COUPLING_LANES=avx2|0 caps the lanes; the
// wedges of spheres cut along both axes go through sphere_wedge_fractions, whose AVX2 form
// agrees with the scalar one to round-off).
void compute_weights(const ParticleStore& store, const CellMap& map, VoidageMethod method, ParticleWeights& out);

// Tests: allow (true, the default) or forbid the vector clones (AVX2, AVX-512F); returns
// whether one is now used.
bool set_vector_weights(bool enabled);
// Tests: the widest clone allowed, 8 (AVX-512F: the cut arithmetic and the rows' arithmetic
// eight spheres at a time), 4 (AVX2) or 1 (scalar); returns the lanes now used (at most what
// the CPU has).
int set_weight_lanes(int lanes);

}  // namespace ccdm::coupling
