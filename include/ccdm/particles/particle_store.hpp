// ParticleStore: the particles of one rank as a structure of arrays, owned particles first
// ([0, n_owned)), then ghosts ([n_owned, size())). One field list (for_each_field) drives
// sorting, ghost packing, migration, checkpoint and HDF5 output, so no field can be forgotten.
#pragma once
#include <array>
#include <cstdint>
#include <cstring>
#include <vector>

#include "ccdm/core/vec3.hpp"

namespace ccdm {

// What a field is used for (bit flags).
enum FieldRole : unsigned {
  field_state = 1u << 0,    // part of the particle's state: migrated, sorted, checkpointed
  field_ghost = 1u << 1,    // sent to ghost copies at every ghost rebuild
  field_forward = 1u << 2,  // refreshed on ghosts at every step between rebuilds
  field_output = 1u << 3,   // written to particles_NNNNNN.h5
};

// Per-wall tangential displacement (one per domain face: x-, x+, y-, y+, z-, z+).
using WallHistory = std::array<Vec3, 6>;

struct ParticleStore {
  // --- state (owned + ghost) ---
  std::vector<std::int64_t> id;           // global id, unique, stable for the run
  std::vector<std::int32_t> species;      // index into Case::species
  std::vector<double> radius;             // m
  std::vector<double> inv_mass;           // 1/kg
  std::vector<double> inv_inertia;        // 1/(kg m^2), solid sphere 2/5 m r^2
  std::vector<Vec3> x;                    // position, m
  std::vector<Vec3> v;                    // velocity, m/s
  std::vector<Vec3> omega;                // angular velocity, rad/s
  std::vector<Vec3> fluid_force;          // particle-fluid force held between gas steps, N
  std::vector<WallHistory> wall_history;  // optional (friction > 0): tangential wall springs
  // --- per-step accumulators: state too, because velocity Verlet's next half kick uses the
  // forces of the last step (a checkpoint must carry them for an exact restart) ---
  std::vector<Vec3> f;       // total contact force of the last step, N
  std::vector<Vec3> torque;  // total contact torque of the last step, N m

  std::size_t n_owned = 0;
  bool has_wall_history = false;  // set once at set-up; when false wall_history stays empty

  std::size_t size() const { return id.size(); }
  std::size_t n_ghost() const { return size() - n_owned; }

  // The one field list. `fn(name, vector&, roles)` is called for every enabled field.
  template <class Fn>
  void for_each_field(Fn&& fn) {
    fn("id", id, field_state | field_ghost | field_output);
    fn("species", species, field_state | field_ghost | field_output);
    fn("radius", radius, field_state | field_ghost);
    fn("inv_mass", inv_mass, field_state | field_ghost);
    fn("inv_inertia", inv_inertia, field_state | field_ghost);
    fn("position", x, field_state | field_ghost | field_forward | field_output);
    fn("velocity", v, field_state | field_ghost | field_forward | field_output);
    fn("angular_velocity", omega, field_state | field_ghost | field_forward | field_output);
    fn("fluid_force", fluid_force, field_state | field_output);
    if (has_wall_history) fn("wall_history", wall_history, field_state);
    fn("force", f, field_state);
    fn("torque", torque, field_state);
  }

  void resize(std::size_t n) {
    for_each_field([n](const char*, auto& vec, unsigned) { vec.resize(n); });
  }
  void reserve(std::size_t n) {
    for_each_field([n](const char*, auto& vec, unsigned) { vec.reserve(n); });
  }
  // Drop all ghosts.
  void clear_ghosts() { resize(n_owned); }

  // Copy particle `src` of `from` to slot `dst` of this store (same enabled fields).
  void copy_particle(std::size_t dst, ParticleStore& from, std::size_t src) {
    std::size_t k = 0;
    std::array<void*, 16> src_ptrs{};
    from.for_each_field([&](const char*, auto& vec, unsigned) { src_ptrs[k++] = &vec; });
    k = 0;
    for_each_field([&](const char*, auto& vec, unsigned) {
      using V = std::remove_reference_t<decltype(vec)>;
      vec[dst] = (*static_cast<V*>(src_ptrs[k++]))[src];
    });
  }

  // Reorder particles [0, perm.size()): new slot i holds old particle perm[i].
  void permute(const std::vector<std::size_t>& perm) {
    for_each_field([&](const char*, auto& vec, unsigned) {
      using V = std::remove_reference_t<decltype(vec)>;
      V tmp(vec.begin(), vec.end());
      for (std::size_t i = 0; i < perm.size(); ++i) tmp[i] = vec[perm[i]];
      vec.swap(tmp);
    });
  }

  // Bytes of one particle's fields with the given role (for packing buffers).
  std::size_t bytes_per_particle(unsigned role) {
    std::size_t b = 0;
    for_each_field([&](const char*, auto& vec, unsigned r) {
      if (r & role) b += sizeof(typename std::remove_reference_t<decltype(vec)>::value_type);
    });
    return b;
  }
  // Append the role fields of particle i to buf.
  void pack(std::size_t i, unsigned role, std::vector<char>& buf) {
    for_each_field([&](const char*, auto& vec, unsigned r) {
      if (!(r & role)) return;
      const auto* p = reinterpret_cast<const char*>(&vec[i]);
      buf.insert(buf.end(), p, p + sizeof(vec[i]));
    });
  }
  // Read the role fields of particle slot i from buf at offset pos (advanced).
  void unpack(std::size_t i, unsigned role, const char* buf, std::size_t& pos) {
    for_each_field([&](const char*, auto& vec, unsigned r) {
      if (!(r & role)) return;
      std::memcpy(static_cast<void*>(&vec[i]), buf + pos, sizeof(vec[i]));
      pos += sizeof(vec[i]);
    });
  }
};

}  // namespace ccdm
