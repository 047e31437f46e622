// The contact sweep's lane kernels (internal to contact_forces.cpp and neighbor_list.cpp; the
// dispatch is there, by LaneMode below).
//
// AVX-512 (F/DQ/VL/BW), for hertz-restitution and hertz-mindlin with friction (with or without
// rolling resistance), per batch of rows (~512 listed pairs), three passes:
//   collect  the distance tests eight listed pairs at a time (positions by transposed loads;
//            the row, squared radius sum and orientation of each pair kept per build), the
//            touching pairs compressed into a contact list; the history of a pair that is
//            apart is zeroed only if it touched at the last lane sweep (a byte per pair), so
//            the history of pairs that stay apart is never written or read;
//   law      eight contacts at a time: kinematics, coefficients and history loaded, the law
//            with both sides of every branch computed and selected, the history scattered
//            back, force and torques stored per contact, oriented to the row's particle;
//   apply    the sums in the scalar sweep's order with the same operations;
// then the wall faces of the wall rows the same way, and the neighbour build's candidate
// tests eight at a time. For other laws, and on CPUs with AVX2 but not AVX-512, the collect
// pass alone (AVX-512 or AVX2) feeds the scalar law over the touching pairs.
// Every lane operation is the scalar sweep's own IEEE operation in the same order (no FMA:
// contact_lanes.cpp is compiled with -ffp-contract=off), so the results are bitwise equal to
// the scalar sweep: forces, torques, histories and the contact statistics (unit test
// dem_contact_lanes).
#pragma once
#include <cstddef>
#include <cstdint>

#include "ccdm/dem/contact/hertz_mindlin.hpp"
#include "ccdm/dem/contact/hertz_restitution.hpp"
#include "ccdm/dem/neighbor_list.hpp"
#include "ccdm/dem/walls.hpp"
#include "ccdm/particles/particle_store.hpp"

namespace ccdm::dem::detail {

struct PairSweep {
  double max_ratio = 0;  // largest dn / (smaller diameter), first pair to reach it
  std::size_t max_a = 0, max_b = 0;
  std::int64_t n_contacts = 0;
};

// The CPU has AVX-512 F, DQ, VL and BW (queried once).
bool cpu_has_pair_lanes();
bool cpu_has_avx2_collect();  // the CPU has AVX2

// What the sweep uses: avx512: the lane kernel for the laws it has (hertz-restitution and
// hertz-mindlin with friction), and for the other laws the AVX-512 collect pass with the
// scalar law over the touching pairs; avx2: the AVX2 collect pass with the scalar law, for
// every law; scalar: the scalar sweep. Default: the best the CPU has; CCDM_PAIR_LANES=0 in the
// environment gives scalar, CCDM_PAIR_LANES=avx2 avx2 (read once). set_lane_mode clamps to
// what the CPU has. All three give the same bits.
enum class LaneMode { scalar, avx2, avx512 };
LaneMode lane_mode();
void set_lane_mode(LaneMode m);
// lane_mode() == avx512; set_pair_lanes(false) = scalar, (true) = the best the CPU has.
bool pair_lanes_enabled();
void set_pair_lanes(bool on);

// The collect path (lane_mode() != scalar) for a law without a lane kernel: collect_prepare
// once per sweep, then per batch of rows [i0, i1) (i1 chosen, ~512 listed pairs) the touching
// pairs in nl.lane_scratch().ck (pair), .ci (row; ci[nc] a sentinel), in list order, the
// histories of pairs that stopped touching zeroed; collect_done after the last batch.
void collect_prepare(const ParticleStore& s, NeighborList& nl);
std::size_t collect_next_batch(const ParticleStore& s, NeighborList& nl, std::size_t i0, std::size_t& i1);
void collect_done(NeighborList& nl);
// The kernel's 32-bit lane indices (3 x pair, 18 x particle) hold for this store and list.
inline bool lanes_fit(std::size_t n_particles, std::size_t n_pairs) {
  return n_particles < (std::size_t(1) << 26) && n_pairs < (std::size_t(1) << 29);
}
// The neighbour list build's candidates items[q0, q1) of row `self` (position xi, radius plus
// skin ri), eight at a time: writes to out, in order, every j > self with
// |x_j - xi|^2 < (ri + r_j)^2 (NeighborList::build's own test); returns their number. out
// must have room for q1 - q0 + 8 entries, items[q1, q1 + 8) must be valid particle indices.
std::size_t list_candidates_lanes(const Vec3* x, const double* rad, const std::uint32_t* items, std::uint32_t q0,
                                  std::uint32_t q1, std::uint32_t self, const Vec3& xi, double ri, std::uint32_t* out);
// The scalar sweep calls this: the lane kernel's touching flags are stale after it.
inline void scalar_sweep_done(NeighborList& nl) {
  nl.lane_scratch().touch_valid = false;
  nl.wall_rows().touch_valid = false;
}

// The pair rows of the sweep (f, torque of the owned particles already zeroed): adds every
// pair contact of the list to f and torque and updates the pair histories.
PairSweep pair_rows_lanes(ParticleStore& s, NeighborList& nl, const HertzRestitution& m, bool rolling, double dt);
PairSweep pair_rows_lanes(ParticleStore& s, NeighborList& nl, const HertzMindlin& m, bool rolling, double dt);

struct WallSweep {
  double max_ratio = 0;  // largest dn / d of a wall contact, first to reach it
  std::size_t max_i = 0;
  int max_face = 0;
  std::int64_t n = 0;  // wall contacts
};
// The wall faces of the list's wall rows (NeighborList::WallRows::entries, after the pair
// rows): adds their forces and torques and updates the wall histories, in the scalar pass's
// order. A face's history is zeroed when it is apart and touched at the last lane sweep
// (WallRows::touching, valid while touch_valid).
WallSweep wall_rows_lanes(ParticleStore& s, NeighborList::WallRows& wr, const Walls& walls, const HertzRestitution& m,
                          bool rolling, double dt);
WallSweep wall_rows_lanes(ParticleStore& s, NeighborList::WallRows& wr, const Walls& walls, const HertzMindlin& m,
                          bool rolling, double dt);

}  // namespace ccdm::dem::detail
