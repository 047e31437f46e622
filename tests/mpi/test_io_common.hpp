// Shared test data of the I/O tests: particles, history and cell fields defined by global
// index only (so every rank count builds the same global set), owner functions, helpers.
#pragma once
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <random>
#include <vector>

#include "ccdm/dem/contact_history_entry.hpp"
#include "ccdm/particles/particle_store.hpp"

namespace io_test {

using ccdm::Vec3;

inline int rank_of(MPI_Comm c) {
  int r = 0;
  MPI_Comm_rank(c, &r);
  return r;
}
inline int size_of(MPI_Comm c) {
  int s = 1;
  MPI_Comm_size(c, &s);
  return s;
}

// Particle g: every field an exact function of g (values chosen to exercise all bits).
inline Vec3 pos_of(std::int64_t g) {
  return {std::fmod(0.6180339887498949 * double(g) + 0.1, 1.0), std::fmod(0.1234567 * double(g), 1.0),
          std::fmod(0.7548776662466927 * double(g), 1.0)};
}
inline std::int64_t id_of(std::int64_t g) { return 1000 + 3 * g; }  // ids are not 0..N-1
inline void fill_particle(ccdm::ParticleStore& p, std::size_t i, std::int64_t g) {
  p.id[i] = id_of(g);
  p.species[i] = std::int32_t(g % 3);
  p.radius[i] = 0.0005 * (1 + double(g % 2)) + 1e-19 * double(g);
  p.inv_mass[i] = 1.0 / (1e-6 * (1 + double(g) / 7.0));
  p.inv_inertia[i] = 1.0 / (1e-12 * (1 + double(g) / 11.0));
  p.x[i] = pos_of(g);
  p.v[i] = {std::sin(double(g)), std::cos(double(g)), -1.0 / (1.0 + double(g))};
  p.omega[i] = {std::sqrt(double(g)), -double(g) * 1e-3, 3.0};
  p.fluid_force[i] = {1e-5 * double(g), std::exp(-double(g)), -2e-5};
  if (p.has_wall_history)
    for (int w = 0; w < 6; ++w)
      p.wall_history[i][std::size_t(w)] = {double(w) * 1e-7, double(g) * 1e-9, -double(w + g)};
}
inline std::int64_t g_of_id(std::int64_t id) { return (id - 1000) / 3; }

// Restart partitions: slabs in x, or slabs in z (a different layout for the same rank count).
inline int owner_x(const Vec3& x, int size) { return std::clamp(int(x.x * size), 0, size - 1); }
inline int owner_z(const Vec3& x, int size) { return std::clamp(int(x.z * size), 0, size - 1); }

// Build this rank's owned particles (those with owner(x) == rank) in a scrambled local order,
// followed by `ghosts` ghost copies of other particles.
template <class Owner>
ccdm::ParticleStore make_store(std::int64_t n_global, MPI_Comm comm, Owner owner, bool wall_history, int ghosts = 5) {
  const int rank = rank_of(comm);
  std::vector<std::int64_t> mine, others;
  for (std::int64_t g = 0; g < n_global; ++g) (owner(pos_of(g)) == rank ? mine : others).push_back(g);
  std::mt19937_64 rng(std::uint64_t(17 + rank));
  std::shuffle(mine.begin(), mine.end(), rng);
  ccdm::ParticleStore p;
  p.has_wall_history = wall_history;
  const std::size_t ng = std::min<std::size_t>(std::size_t(ghosts), others.size());
  p.resize(mine.size() + ng);
  p.n_owned = mine.size();
  for (std::size_t i = 0; i < mine.size(); ++i) fill_particle(p, i, mine[i]);
  for (std::size_t i = 0; i < ng; ++i) fill_particle(p, mine.size() + i, others[i]);
  return p;
}

// History pairs of the global set: (g, g + 1 + (g % 5)) for every third g, id_lo < id_hi.
inline std::vector<ccdm::ContactHistoryEntry> global_history(std::int64_t n_global) {
  std::vector<ccdm::ContactHistoryEntry> h;
  for (std::int64_t g = 0; g + 6 < n_global; g += 3) {
    const std::int64_t o = g + 1 + g % 5;
    h.push_back({id_of(g), id_of(o), {1e-7 * double(g), -std::sqrt(double(o)) * 1e-8, 1.0 / 3.0}});
  }
  return h;
}
// The entries a rank holds: those involving a particle it owns (pairs across ranks are then
// held twice, as with ghost contacts), in a scrambled order.
template <class Owner>
std::vector<ccdm::ContactHistoryEntry> local_history(std::int64_t n_global, int rank, Owner owner) {
  std::vector<ccdm::ContactHistoryEntry> h;
  for (const auto& e : global_history(n_global))
    if (owner(pos_of(g_of_id(e.id_lo))) == rank || owner(pos_of(g_of_id(e.id_hi))) == rank) h.push_back(e);
  std::mt19937_64 rng(std::uint64_t(5 + rank));
  std::shuffle(h.begin(), h.end(), rng);
  return h;
}

// Cell fields: an exact function of the global cell index.
inline double scalar_of(std::int64_t c) { return 0.4 + 1e-3 * double(c) + 1e-17; }
inline Vec3 vector_of(std::int64_t c) { return {double(c), -0.5 * double(c), std::sqrt(double(c))}; }
inline int cell_owner(std::int64_t c, int size) { return int((c * 31 + 7) % 97) % size; }

inline void make_dir(const std::string& d, MPI_Comm comm) {
  if (rank_of(comm) == 0) std::filesystem::create_directories(d);
  MPI_Barrier(comm);
}

}  // namespace io_test
