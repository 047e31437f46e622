// The contact sweep (see contact_forces.hpp). One template instantiation per
// (law, friction, rolling); the inner loops contain no dispatch and no allocation.
#include "ccdm/dem/contact_forces.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <type_traits>

#include "ccdm/core/error.hpp"
#include "ccdm/dem/contact_lanes.hpp"

namespace ccdm::dem {
namespace {

// The wall rows of the list's current build (NeighborList::WallRows), made on the first
// sweep after a build from the build positions: a particle-face pair is listed when its
// overlap at the build exceeds -skin; the others cannot touch before the next build (no
// particle moves more than skin/2 in between), so their tangential history is zeroed here,
// once, instead of at every step.
NeighborList::WallRows& wall_rows(NeighborList& nl, ParticleStore& s, const Walls& walls) {
  NeighborList::WallRows& wr = nl.wall_rows();
  std::array<double, 6> plane{};
  for (int a = 0; a < 3; ++a) {
    plane[std::size_t(2 * a)] = walls.lo[a];
    plane[std::size_t(2 * a + 1)] = walls.hi[a];
  }
  if (wr.build == nl.builds() && wr.plane == plane && wr.active == walls.active) return wr;
  wr.build = nl.builds();
  wr.plane = plane;
  wr.active = walls.active;
  wr.row.clear();
  wr.faces.clear();
  wr.entries.clear();
  wr.touch_valid = false;
  const std::vector<Vec3>& x0 = nl.build_positions();
  const double margin = nl.skin();
  const bool clear_history = s.has_wall_history && s.wall_history.size() >= x0.size();
  for (std::size_t i = 0; i < x0.size(); ++i) {
    unsigned bits = 0;
    for (int face = 0; face < 6; ++face) {
      if (!walls.active[std::size_t(face)]) continue;
      if (s.radius[i] - wall_gap(walls, face, x0[i]) > -margin)
        bits |= 1u << face;
      else if (clear_history)
        s.wall_history[i][std::size_t(face)] = Vec3{};
    }
    if (bits != 0) {
      wr.row.push_back(std::uint32_t(i));
      wr.faces.push_back(std::uint8_t(bits));
      for (int face = 0; face < 6; ++face)
        if (bits >> face & 1u) wr.entries.push_back(std::uint32_t(i) << 3 | std::uint32_t(face));
    }
  }
  return wr;
}

// fl(dn / d) > M implies dn > M d exactly, and fl(M d) is within half an ulp of M d, so
// dn > fl(fl(M d) * (1 - 1e-15)) holds for every pair whose ratio can exceed M.
constexpr double kRatioFilter = 1.0 - 1e-15;

template <class Model, bool Friction, bool Rolling>
ContactStats sweep(ParticleStore& s, NeighborList& nl, const Model& model, const Walls& walls, double dt) {
  const std::size_t no = s.n_owned;
  Vec3* __restrict f = s.f.data();
  Vec3* __restrict t = s.torque.data();
  for (std::size_t i = 0; i < no; ++i) {
    f[i] = Vec3{};
    t[i] = Vec3{};
  }
  const Vec3* __restrict x = s.x.data();
  const Vec3* __restrict v = s.v.data();
  const Vec3* __restrict w = s.omega.data();
  const double* __restrict r = s.radius.data();
  const double* __restrict im = s.inv_mass.data();
  const std::int32_t* __restrict sp = s.species.data();
  const std::int64_t* __restrict id = s.id.data();
  const std::uint32_t* __restrict off = nl.offsets().data();
  const std::uint32_t* __restrict gb = nl.ghost_begin().data();
  const std::uint32_t* __restrict nbr = nl.neighbors().data();
  Vec3* __restrict hist = Friction ? nl.history().data() : nullptr;

  ContactStats st;
  double max_ratio = 0.0;
  std::size_t max_a = 0, max_b = 0;
  bool max_wall = false;
  int max_face = 0;
  std::int64_t n_contacts = 0, n_wall = 0;
  double max_wall_ratio = 0.0;
  std::size_t max_wall_i = 0;
  int max_wall_face = 0;

  // One pair (i, nbr[k]); WriteB: the neighbour is owned and receives its reaction.
  auto pair = [&]<bool WriteB>(std::size_t i, std::uint32_t k, Vec3 & fi, Vec3 & ti) __attribute__((always_inline)) {
    const std::size_t j = nbr[k];
    const double rs = r[i] + r[j];
    const double d2 = norm2(x[j] - x[i]);
    if (d2 >= rs * rs) {
      if constexpr (Friction) hist[k] = Vec3{};
      return;
    }
    // canonical orientation: a = lower global id
    const bool i_lo = id[i] < id[j];
    const std::size_t a = i_lo ? i : j, b = i_lo ? j : i;
    const double dist = std::sqrt(d2);
    const double inv_dist = 1.0 / dist;
    ContactState cs;
    cs.n = (x[b] - x[a]) * inv_dist;
    cs.dn = rs - dist;
    const double ims = im[a] + im[b];
    const double inv = 1.0 / (rs * ims);  // one division for R* = ra rb / rs and m* = 1 / ims
    cs.r_star = r[a] * r[b] * ims * inv;
    cs.m_star = rs * inv;
    cs.v_rel = v[a] - v[b] + cross(r[a] * w[a] + r[b] * w[b], cs.n);
    if constexpr (Rolling) cs.omega_rel = w[a] - w[b];
    Vec3 dummy;
    Vec3& h = Friction ? hist[k] : dummy;
    const ContactForce cf = model.template force<Friction, Rolling>(model.table.at(sp[a], sp[b]), cs, h, dt);
    const Vec3 F = cf.fn + cf.ft;
    Vec3 ta, tb;
    if constexpr (Friction) {
      const Vec3 nxft = cross(cs.n, cf.ft);
      ta = r[a] * nxft;
      tb = r[b] * nxft;
    }
    if constexpr (Rolling) {
      ta += cf.mr;
      tb -= cf.mr;
    }
    if (i_lo) {
      fi += F;
      ti += ta;
      if constexpr (WriteB) {
        f[j] -= F;
        t[j] += tb;
      }
    } else {
      fi -= F;
      ti += tb;
      if constexpr (WriteB) {
        f[j] += F;
        t[j] += ta;
      }
    }
    ++n_contacts;
    // The largest overlap ratio; the division only for a pair that may beat it (the filter
    // passes every pair whose rounded ratio exceeds max_ratio, so the result is the same).
    const double dmin = 2.0 * std::min(r[a], r[b]);
    if (cs.dn > max_ratio * dmin * kRatioFilter) {
      const double ratio = cs.dn / dmin;
      if (ratio > max_ratio) {
        max_ratio = ratio;
        max_a = a;
        max_b = b;
        max_wall = false;
      }
    }
  };

  // Wall face `face` of particle i, added to f[i] and t[i]. Called after all pair rows, for
  // the wall rows of this build only: f[i] is final for pairs once row i is done (rows write
  // only to higher-index neighbours), so the additions are the same, in the same order, as
  // right after row i.
  WallHistory* wh = Friction ? s.wall_history.data() : nullptr;
  auto wall_face = [&](std::size_t i, int face) __attribute__((always_inline)) {
    const int ax = face >> 1;
    const bool hi_face = face & 1;
    const double dn = r[i] - wall_gap(walls, face, x[i]);
    if (dn <= 0.0) {
      if constexpr (Friction) wh[i][std::size_t(face)] = Vec3{};
      return;
    }
    ContactState cs;
    cs.n[ax] = hi_face ? 1.0 : -1.0;
    cs.dn = dn;
    cs.r_star = r[i];
    cs.m_star = 1.0 / im[i];
    cs.v_rel = v[i] + cross(r[i] * w[i], cs.n);
    if constexpr (Rolling) cs.omega_rel = w[i];
    Vec3 dummy;
    Vec3& h = Friction ? wh[i][std::size_t(face)] : dummy;
    const ContactForce cf = model.template force<Friction, Rolling>(model.table.at_wall(sp[i]), cs, h, dt);
    f[i] += cf.fn + cf.ft;
    if constexpr (Friction) t[i] += r[i] * cross(cs.n, cf.ft);
    if constexpr (Rolling) t[i] += cf.mr;
    ++n_wall;
    if (dn > max_wall_ratio * (2.0 * r[i]) * kRatioFilter) {
      const double ratio = dn / (2.0 * r[i]);
      if (ratio > max_wall_ratio) {
        max_wall_ratio = ratio;
        max_wall_i = i;
        max_wall_face = face;
      }
    }
  };

  // The pair rows: in AVX-512 lanes where the law has a lane kernel and the CPU the lanes
  // (bitwise the same sums; contact_lanes.hpp), else row by row here.
  bool lanes = false;
  if constexpr (Friction && (std::is_same_v<Model, HertzRestitution> || std::is_same_v<Model, HertzMindlin>)) {
    if (detail::pair_lanes_enabled() && detail::lanes_fit(s.size(), nl.n_pairs())) {
      const detail::PairSweep ps = detail::pair_rows_lanes(s, nl, model, Rolling, dt);
      max_ratio = ps.max_ratio;
      max_a = ps.max_a;
      max_b = ps.max_b;
      n_contacts = ps.n_contacts;
      lanes = true;
    }
  }
  bool collected = false;
  if (!lanes && detail::lane_mode() != detail::LaneMode::scalar && detail::lanes_fit(s.size(), nl.n_pairs())) {
    // The collect pass in lanes, then this law over the touching pairs in list order (rows
    // without contacts skipped: adding their zero sums changes no bit).
    detail::collect_prepare(s, nl);
    const NeighborList::LaneScratch& ls = nl.lane_scratch();
    for (std::size_t i0 = 0, i1 = 0; i0 < no; i0 = i1) {
      const std::size_t nc = detail::collect_next_batch(s, nl, i0, i1);
      const std::uint32_t* ck = ls.ck.data();
      const std::uint32_t* ci = ls.ci.data();
      Vec3 fi, ti;
      for (std::size_t q = 0; q < nc; ++q) {
        const std::size_t i = ci[q];
        const std::uint32_t k = ck[q];
        if (nbr[k] < no)
          pair.template operator()<true>(i, k, fi, ti);
        else
          pair.template operator()<false>(i, k, fi, ti);
        if (ci[q + 1] != i) {
          f[i] += fi;
          t[i] += ti;
          fi = Vec3{};
          ti = Vec3{};
        }
      }
    }
    detail::collect_done(nl);
    collected = true;
  }
  if (!lanes && !collected) {
    for (std::size_t i = 0; i < no; ++i) {
      Vec3 fi, ti;
      const std::uint32_t k0 = off[i], k1 = gb[i], k2 = off[i + 1];
      for (std::uint32_t k = k0; k < k1; ++k) pair.template operator()<true>(i, k, fi, ti);
      for (std::uint32_t k = k1; k < k2; ++k) pair.template operator()<false>(i, k, fi, ti);
      f[i] += fi;
      t[i] += ti;
    }
    detail::scalar_sweep_done(nl);
  }
  if (walls.any() && lanes) {
    if constexpr (Friction && (std::is_same_v<Model, HertzRestitution> || std::is_same_v<Model, HertzMindlin>)) {
      const detail::WallSweep ws = detail::wall_rows_lanes(s, wall_rows(nl, s, walls), walls, model, Rolling, dt);
      n_wall = ws.n;
      max_wall_ratio = ws.max_ratio;
      max_wall_i = ws.max_i;
      max_wall_face = ws.max_face;
    }
  } else if (walls.any()) {
    const NeighborList::WallRows& wr = wall_rows(nl, s, walls);
    const std::size_t nw = wr.row.size();
    for (std::size_t q = 0; q < nw; ++q) {
      const std::size_t i = wr.row[q];
      const unsigned bits = wr.faces[q];
      for (int face = 0; face < 6; ++face)
        if (bits >> face & 1u) wall_face(i, face);
    }
  }
  // Walls after pairs, as the separate pass did: a wall overlap wins only if strictly larger.
  if (max_wall_ratio > max_ratio) {
    max_ratio = max_wall_ratio;
    max_a = max_wall_i;
    max_wall = true;
    max_face = max_wall_face;
  }

  st.max_overlap_ratio = max_ratio;
  st.n_contacts = n_contacts;
  st.n_wall_contacts = n_wall;
  if (max_ratio > 0.0) {
    st.max_overlap_id_a = id[max_a];
    st.max_overlap_id_b = max_wall ? -1 - max_face : id[max_b];
  }
  return st;
}

}  // namespace

ContactStats compute_contact_forces(ParticleStore& store, NeighborList& list, const ContactModel& model,
                                    const Walls& walls, double dt) {
  CCDM_CHECK(list.n_rows() == store.n_owned && list.builds() > 0,
             "compute_contact_forces: the neighbour list was not built for this store");
  CCDM_CHECK(store.f.size() == store.size() && store.torque.size() == store.size(),
             "compute_contact_forces: force arrays not sized");
  const bool friction = has_friction(model);
  if (friction) {
    CCDM_CHECK(list.keeps_history() && list.history().size() == list.n_pairs(),
               "compute_contact_forces: the law has friction but the neighbour list keeps no tangential history");
    if (walls.any())
      CCDM_CHECK(store.has_wall_history && store.wall_history.size() == store.size(),
                 "compute_contact_forces: the law has friction but store.has_wall_history is off "
                 "(call dem::enable_wall_history or dem::init_particle_properties at set-up)");
  }
  return std::visit(
      [&](const auto& m) {
        using M = std::decay_t<decltype(m)>;
        if (m.friction)
          return m.rolling ? sweep<M, true, true>(store, list, m, walls, dt)
                           : sweep<M, true, false>(store, list, m, walls, dt);
        return m.rolling ? sweep<M, false, true>(store, list, m, walls, dt)
                         : sweep<M, false, false>(store, list, m, walls, dt);
      },
      model);
}

bool enable_wall_history(ParticleStore& store, const ContactModel& model) {
  if (!has_friction(model)) return store.has_wall_history;
  store.has_wall_history = true;
  store.wall_history.resize(store.size());
  return true;
}

}  // namespace ccdm::dem
