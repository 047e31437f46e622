// Random sequential insertion and particle properties (see insertion.hpp).
#include "ccdm/dem/insertion.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <sstream>

#include "ccdm/core/error.hpp"
#include "ccdm/dem/contact/contact_common.hpp"

namespace ccdm::dem {

std::vector<InsertedParticle> random_insertion(const Case& c, Vec3 lo, Vec3 hi, std::uint64_t seed,
                                               int max_attempts_per_particle) {
  std::vector<int> order;
  double r_max = 0;
  std::int64_t total = 0;
  for (std::size_t s = 0; s < c.species.size(); ++s) {
    if (c.species[s].count <= 0) continue;
    order.push_back(int(s));
    r_max = std::max(r_max, 0.5 * c.species[s].diameter);
    total += c.species[s].count;
  }
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return c.species[std::size_t(a)].diameter > c.species[std::size_t(b)].diameter;
  });
  std::vector<InsertedParticle> out;
  if (total == 0) return out;
  out.reserve(std::size_t(total));

  const auto region_str = [&] {
    std::ostringstream o;
    o << "[" << lo.x << ", " << lo.y << ", " << lo.z << "] - [" << hi.x << ", " << hi.y << ", " << hi.z << "]";
    return o.str();
  };
  // bins: edge >= 2 r_max over the region; linked lists head/next
  int nb[3];
  double inv_h[3];
  for (int a = 0; a < 3; ++a) {
    const double ext = hi[a] - lo[a];
    if (!(ext > 0))
      throw InputError("random insertion: the insertion region " + region_str() + " is empty along axis " +
                       std::string(1, char('x' + a)));
    nb[a] = std::max(1, std::min(1 << 20, int(std::floor(ext / (2.0 * r_max)))));
    inv_h[a] = nb[a] / ext;
  }
  const std::size_t n_cells = std::size_t(nb[0]) * std::size_t(nb[1]) * std::size_t(nb[2]);
  if (n_cells > std::size_t(64) * std::size_t(total) + 1000000)
    throw InputError("random insertion: the insertion region " + region_str() +
                     " is too large for the particle size (too many bins)");
  std::vector<std::int32_t> head(n_cells, -1), next(std::size_t(total), -1);
  const auto coord = [&](double p, int a) { return std::clamp(int((p - lo[a]) * inv_h[a]), 0, nb[a] - 1); };

  std::mt19937_64 rng(seed);
  double placed_volume = 0;
  const double region_volume = (hi.x - lo.x) * (hi.y - lo.y) * (hi.z - lo.z);
  for (int s : order) {
    const Species& sp = c.species[std::size_t(s)];
    const double r = 0.5 * sp.diameter;
    Vec3 base, span;
    for (int a = 0; a < 3; ++a) {
      base[a] = lo[a] + r;
      span[a] = hi[a] - lo[a] - 2.0 * r;
      if (span[a] < 0)
        throw InputError("random insertion: species '" + sp.name + "' (diameter " + std::to_string(sp.diameter) +
                         ") does not fit in the insertion region " + region_str());
    }
    for (std::int64_t q = 0; q < sp.count; ++q) {
      bool ok = false;
      Vec3 p;
      for (int attempt = 0; attempt < max_attempts_per_particle && !ok; ++attempt) {
        p = base + Vec3{span.x * uniform01(rng()), span.y * uniform01(rng()), span.z * uniform01(rng())};
        const int cx = coord(p.x, 0), cy = coord(p.y, 1), cz = coord(p.z, 2);
        ok = true;
        for (int kz = std::max(0, cz - 1); ok && kz <= std::min(nb[2] - 1, cz + 1); ++kz)
          for (int ky = std::max(0, cy - 1); ok && ky <= std::min(nb[1] - 1, cy + 1); ++ky)
            for (int kx = std::max(0, cx - 1); ok && kx <= std::min(nb[0] - 1, cx + 1); ++kx)
              for (std::int32_t j = head[std::size_t(kx + nb[0] * (ky + nb[1] * kz))]; j >= 0;
                   j = next[std::size_t(j)]) {
                const double rr = r + 0.5 * c.species[std::size_t(out[std::size_t(j)].species)].diameter;
                if (norm2(out[std::size_t(j)].x - p) < rr * rr) {
                  ok = false;
                  break;
                }
              }
      }
      if (!ok) {
        std::ostringstream o;
        o << "random insertion: could not place particle " << q + 1 << " of " << sp.count << " of species '" << sp.name
          << "' (diameter " << sp.diameter << " m) without overlap in the region " << region_str() << " after "
          << max_attempts_per_particle << " attempts; " << out.size() << " of " << total
          << " particles placed, solids fraction " << placed_volume / region_volume
          << ". Enlarge insertion.region or reduce the species counts.";
        throw InputError(o.str());
      }
      const std::size_t cell = std::size_t(coord(p.x, 0) + nb[0] * (coord(p.y, 1) + nb[1] * coord(p.z, 2)));
      next[out.size()] = head[cell];
      head[cell] = std::int32_t(out.size());
      out.push_back({s, p});
      placed_volume += 4.0 / 3.0 * std::numbers::pi * r * r * r;
    }
  }
  return out;
}

void init_particle_properties(ParticleStore& store, const Case& c) {
  const std::size_t n = store.size();
  for (std::size_t i = 0; i < n; ++i) {
    const int s = store.species[i];
    CCDM_CHECK(s >= 0 && std::size_t(s) < c.species.size(), "init_particle_properties: species index out of range");
    const Species& sp = c.species[std::size_t(s)];
    const double r = 0.5 * sp.diameter;
    const double m = c.materials.at(std::size_t(sp.material)).density * 4.0 / 3.0 * std::numbers::pi * r * r * r;
    store.radius[i] = r;
    store.inv_mass[i] = 1.0 / m;
    store.inv_inertia[i] = 1.0 / (0.4 * m * r * r);
  }
  if (case_has_friction(c)) {
    store.has_wall_history = true;
    store.wall_history.resize(n);
  }
}

}  // namespace ccdm::dem
