// Helpers for the parallel-layer MPI tests: random particle stores and an all-gather of every
// rank's owned particles (brute-force reference, test only).
#pragma once
#include <mpi.h>

#include <cstdint>
#include <random>
#include <vector>

#include "ccdm/core/cell_grid.hpp"
#include "ccdm/particles/particle_store.hpp"

namespace ccdm::parallel::test {

inline int world_rank() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r;
}
inline int world_size() {
  int s = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &s);
  return s;
}

// n particles with ids rank * 1000000 + i and every field random; positions uniform in
// [lo - pad * L, hi + pad * L) along axes with pad > 0.
inline ParticleStore random_store(int rank, std::size_t n, const Vec3& lo, const Vec3& hi, std::uint64_t seed,
                                  bool wall_history, Vec3 pad = {}) {
  ParticleStore s;
  s.has_wall_history = wall_history;
  s.resize(n);
  s.n_owned = n;
  std::mt19937_64 rng(seed * 7919 + std::uint64_t(rank));
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto rv = [&] { return Vec3{u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5}; };
  for (std::size_t i = 0; i < n; ++i) {
    s.id[i] = std::int64_t(rank) * 1000000 + std::int64_t(i);
    s.species[i] = std::int32_t(rng() % 3);
    s.radius[i] = 1e-3 * (1 + u(rng));
    s.inv_mass[i] = 1e5 * u(rng);
    s.inv_inertia[i] = 1e9 * u(rng);
    for (int a = 0; a < 3; ++a) {
      const double len = hi[a] - lo[a];
      s.x[i][a] = lo[a] - pad[a] * len + u(rng) * len * (1 + 2 * pad[a]);
    }
    s.v[i] = rv();
    s.omega[i] = rv() * 100.0;
    s.fluid_force[i] = rv() * 1e-4;
    if (wall_history)
      for (auto& w : s.wall_history[i]) w = rv() * 1e-6;
    s.f[i] = rv();
    s.torque[i] = rv();
  }
  return s;
}

// Every rank's owned particles (field_state), concatenated in rank order on every rank.
struct Gathered {
  ParticleStore all;
  std::vector<int> rank_of;  // owning rank of each gathered particle
  std::vector<char> bytes;   // packed field_state of all, particle-major
  std::size_t bpp = 0;
};

inline Gathered gather_all(ParticleStore& s, MPI_Comm comm = MPI_COMM_WORLD) {
  int size = 1;
  MPI_Comm_size(comm, &size);
  Gathered g;
  g.bpp = s.bytes_per_particle(field_state);
  std::vector<char> mine;
  for (std::size_t i = 0; i < s.n_owned; ++i) s.pack(i, field_state, mine);
  int n = int(s.n_owned);
  const auto usize = static_cast<std::size_t>(size);
  std::vector<int> counts(usize, 0), bytes(usize, 0), displ(usize + 1, 0);
  MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, comm);
  for (int r = 0; r < size; ++r) {
    bytes[std::size_t(r)] = counts[std::size_t(r)] * int(g.bpp);
    displ[std::size_t(r) + 1] = displ[std::size_t(r)] + bytes[std::size_t(r)];
  }
  g.bytes.resize(std::size_t(displ[std::size_t(size)]));
  MPI_Allgatherv(mine.data(), int(mine.size()), MPI_BYTE, g.bytes.data(), bytes.data(), displ.data(), MPI_BYTE, comm);
  const std::size_t total = g.bytes.size() / (g.bpp ? g.bpp : 1);
  g.all.has_wall_history = s.has_wall_history;
  g.all.resize(total);
  g.all.n_owned = total;
  std::size_t pos = 0;
  for (std::size_t i = 0; i < total; ++i) g.all.unpack(i, field_state, g.bytes.data(), pos);
  for (int r = 0; r < size; ++r) g.rank_of.insert(g.rank_of.end(), std::size_t(counts[std::size_t(r)]), r);
  return g;
}

}  // namespace ccdm::parallel::test
