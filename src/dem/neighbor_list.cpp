// NeighborList: cell bins (counting sort) + Verlet half list; see neighbor_list.hpp.
#include "ccdm/dem/neighbor_list.hpp"

#include "ccdm/dem/contact_lanes.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "ccdm/core/error.hpp"

namespace ccdm::dem {
namespace {

struct BinGrid {
  Vec3 lo;
  double inv_h[3] = {1, 1, 1};
  int n[3] = {1, 1, 1};
  std::size_t count() const { return std::size_t(n[0]) * std::size_t(n[1]) * std::size_t(n[2]); }
  int coord(const Vec3& p, int a) const {
    const int c = int((p[a] - lo[a]) * inv_h[a]);
    return std::clamp(c, 0, n[a] - 1);
  }
  std::uint32_t bin(const Vec3& p) const {
    return std::uint32_t(coord(p, 0) + n[0] * (coord(p, 1) + n[1] * coord(p, 2)));
  }
};

// Grid over the bounding box of positions [0, m) with cell edge >= min_edge, and at most
// about max(64, 2 m) cells (a sparse cloud gets larger cells; still correct).
BinGrid make_grid(const std::vector<Vec3>& x, std::size_t m, double min_edge) {
  BinGrid g;
  Vec3 lo{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(), std::numeric_limits<double>::max()};
  Vec3 hi = -lo;
  for (std::size_t i = 0; i < m; ++i)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], x[i][a]);
      hi[a] = std::max(hi[a], x[i][a]);
    }
  if (m == 0) lo = hi = Vec3{};
  g.lo = lo;
  double edge = std::max(min_edge, 1e-300);
  const double cap = std::max(64.0, 2.0 * double(m));
  for (;;) {
    double cells = 1;
    for (int a = 0; a < 3; ++a) {
      const double ext = hi[a] - lo[a];
      g.n[a] = std::max(1, int(std::floor(ext / edge)));
      if (ext / edge > 1e7) g.n[a] = 1 << 23;  // overflow guard; reduced by the cap below
      cells *= g.n[a];
    }
    if (cells <= cap) break;
    edge *= 1.25;
  }
  for (int a = 0; a < 3; ++a) {
    const double ext = hi[a] - lo[a];
    g.inv_h[a] = ext > 0 ? g.n[a] / ext : 1.0;
  }
  return g;
}

double max_radius(const ParticleStore& s, std::size_t m) {
  double r = 0;
  for (std::size_t i = 0; i < m; ++i) r = std::max(r, s.radius[i]);
  return r;
}

bool key_less(const ContactHistoryEntry& a, const ContactHistoryEntry& b) {
  return a.id_lo != b.id_lo ? a.id_lo < b.id_lo : a.id_hi < b.id_hi;
}

}  // namespace

bool NeighborList::rows_match(const ParticleStore& s) const {
  const std::size_t n = s.size();
  return n_builds_ > 0 && n == s.n_owned && n_total_ == n && n_owned_ == n && ids_.size() == n &&
         hist_.size() == nbr_.size() && std::equal(ids_.begin(), ids_.end(), s.id.begin());
}

void NeighborList::rebuild_keep_history(const ParticleStore& s) {
  if (keep_history_ && rows_match(s))
    build(s, {}, true);  // by index: the extracted entries would not be read
  else
    build(s, extract_history(), true);
}

void NeighborList::build(const ParticleStore& s, const std::vector<ContactHistoryEntry>& history,
                         bool history_is_extract) {
  const std::size_t n = s.size();
  // History by index (see the header): the same particles, in the same order, no ghosts.
  const bool by_index = keep_history_ && history_is_extract && rows_match(s);
  if (by_index) {
    old_offsets_.swap(offsets_);
    old_nbr_.swap(nbr_);
    old_hist_.swap(hist_);
  }
  n_owned_ = s.n_owned;
  n_total_ = n;
  ++n_builds_;
  CCDM_CHECK(n < std::numeric_limits<std::uint32_t>::max(), "NeighborList: too many particles for 32-bit indices");
  CCDM_CHECK(s.radius.size() == n && s.x.size() == n, "NeighborList: store fields not sized");
  offsets_.assign(n_owned_ + 1, 0);
  ghost_begin_.assign(n_owned_, 0);
  nbr_.clear();

  // Bins of about half the largest cutoff (2 r_max + skin); particle i's candidates are the
  // particles of the bins its box [x_i - reach_i, x_i + reach_i], reach_i = r_i + r_max + skin,
  // overlaps: every j closer than r_i + r_j + skin is there (coord is monotone). For a 1 mm
  // sphere among 2 mm ones that box is ~1/3 of the 27 full-size bins around it. Bins are
  // numbered x fastest, so the bins of one (y, z) row of the box are one contiguous range of
  // bin_items_. Candidates j <= i are skipped (owned pairs once; ghosts have j >= n_owned > i).
  const double r_max = max_radius(s, n);
  const BinGrid g = make_grid(s.x, n, 0.5 * (2.0 * r_max + skin_));
  const std::size_t nc = g.count();
  bin_of_.resize(n);
  bin_start_.assign(nc + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    bin_of_[i] = g.bin(s.x[i]);
    ++bin_start_[bin_of_[i] + 1];
  }
  for (std::size_t c = 0; c < nc; ++c) bin_start_[c + 1] += bin_start_[c];
  bin_items_.assign(n + 8, 0);  // 8 valid indices past the end: the lane tests load 8 at a time
  {
    std::vector<std::uint32_t> fill(bin_start_.begin(), bin_start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) bin_items_[fill[bin_of_[i]]++] = std::uint32_t(i);
  }

  const Vec3* __restrict x = s.x.data();
  const double* __restrict rad = s.radius.data();
  const std::uint32_t* __restrict items = bin_items_.data();
  const std::uint32_t* __restrict start = bin_start_.data();
  // The candidates' distance tests eight at a time where the CPU has the lanes (the same
  // tests, the same pairs: detail::list_candidates_lanes); nbr_ is then filled through `pos`.
  const bool lanes = detail::pair_lanes_enabled() && detail::lanes_fit(n, 0);
  std::size_t pos = 0;
  if (lanes) nbr_.resize(std::max<std::size_t>(nbr_.capacity(), 64));
  for (std::size_t i = 0; i < n_owned_; ++i) {
    const Vec3 xi = x[i];
    const double ri = rad[i] + skin_;
    const double reach = ri + r_max;
    const Vec3 box_lo{xi.x - reach, xi.y - reach, xi.z - reach}, box_hi{xi.x + reach, xi.y + reach, xi.z + reach};
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = g.coord(box_lo, a);
      hi[a] = g.coord(box_hi, a);
    }
    const std::size_t row_begin = lanes ? pos : nbr_.size();
    const std::uint32_t self = std::uint32_t(i);
    for (int kz = lo[2]; kz <= hi[2]; ++kz)
      for (int ky = lo[1]; ky <= hi[1]; ++ky) {
        const std::size_t row = std::size_t(g.n[0]) * (std::size_t(ky) + std::size_t(g.n[1]) * std::size_t(kz));
        const std::uint32_t q0 = start[row + std::size_t(lo[0])], q1 = start[row + std::size_t(hi[0]) + 1];
        if (lanes) {
          if (pos + (q1 - q0) + 8 > nbr_.size()) nbr_.resize(std::max(2 * nbr_.size(), pos + (q1 - q0) + 8));
          pos += detail::list_candidates_lanes(x, rad, items, q0, q1, self, xi, ri, nbr_.data() + pos);
          continue;
        }
        for (std::uint32_t q = q0; q < q1; ++q) {
          const std::uint32_t j = items[q];
          if (j <= self) continue;
          const Vec3 d = x[j] - xi;
          const double cut = ri + rad[j];
          if (norm2(d) < cut * cut) nbr_.push_back(j);
        }
      }
    const auto row_end = nbr_.begin() + std::ptrdiff_t(lanes ? pos : nbr_.size());
    std::sort(nbr_.begin() + std::ptrdiff_t(row_begin), row_end);
    offsets_[i + 1] = std::uint32_t(row_end - nbr_.begin());
    ghost_begin_[i] = std::uint32_t(
        std::lower_bound(nbr_.begin() + std::ptrdiff_t(row_begin), row_end, std::uint32_t(n_owned_)) - nbr_.begin());
  }
  if (lanes) nbr_.resize(pos);

  ids_.assign(s.id.begin(), s.id.begin() + std::ptrdiff_t(n));
  x0_.assign(s.x.begin(), s.x.begin() + std::ptrdiff_t(n_owned_));

  hist_.clear();
  if (!keep_history_) return;
  hist_.assign(nbr_.size(), Vec3{});
  if (by_index) {
    for (std::size_t i = 0; i < n_owned_; ++i) {
      std::uint32_t ko = old_offsets_[i];
      const std::uint32_t ko1 = old_offsets_[i + 1];
      for (std::uint32_t k = offsets_[i]; k < offsets_[i + 1] && ko < ko1; ++k) {
        const std::uint32_t j = nbr_[k];
        while (ko < ko1 && old_nbr_[ko] < j) ++ko;
        if (ko < ko1 && old_nbr_[ko] == j) hist_[k] = old_hist_[ko++];
      }
    }
    return;
  }
  if (history.empty()) return;
  const std::vector<ContactHistoryEntry>* h = &history;
  std::vector<ContactHistoryEntry> sorted;
  if (!std::is_sorted(history.begin(), history.end(), key_less)) {
    sorted = history;
    std::sort(sorted.begin(), sorted.end(), key_less);
    h = &sorted;
  }
  for (std::size_t i = 0; i < n_owned_; ++i)
    for (std::uint32_t k = offsets_[i]; k < offsets_[i + 1]; ++k) {
      const std::int64_t a = ids_[i], b = ids_[nbr_[k]];
      ContactHistoryEntry key;
      key.id_lo = std::min(a, b);
      key.id_hi = std::max(a, b);
      const auto it = std::lower_bound(h->begin(), h->end(), key, key_less);
      if (it != h->end() && it->id_lo == key.id_lo && it->id_hi == key.id_hi) hist_[k] = it->delta_t;
    }
}

bool NeighborList::needs_rebuild(const ParticleStore& s) const {
  if (layout_changed(s)) return true;
  const double lim2 = rebuild_limit2();
  for (std::size_t i = 0; i < n_owned_; ++i)
    if (norm2(s.x[i] - x0_[i]) > lim2) return true;
  return false;
}

std::vector<ContactHistoryEntry> NeighborList::extract_history() const {
  std::vector<ContactHistoryEntry> out;
  if (hist_.empty()) return out;
  for (std::size_t i = 0; i < n_owned_; ++i)
    for (std::uint32_t k = offsets_[i]; k < offsets_[i + 1]; ++k) {
      const Vec3& d = hist_[k];
      if (d.x == 0.0 && d.y == 0.0 && d.z == 0.0) continue;
      const std::int64_t a = ids_[i], b = ids_[nbr_[k]];
      out.push_back({std::min(a, b), std::max(a, b), d});
    }
  std::sort(out.begin(), out.end(), key_less);
  out.erase(std::unique(out.begin(), out.end(),
                        [](const ContactHistoryEntry& a, const ContactHistoryEntry& b) {
                          return a.id_lo == b.id_lo && a.id_hi == b.id_hi;
                        }),
            out.end());
  return out;
}

void NeighborList::sort_by_bin(ParticleStore& s) const {
  const std::size_t m = s.n_owned;
  if (m < 2) return;
  const BinGrid g = make_grid(s.x, m, 2.0 * max_radius(s, m) + skin_);
  const std::size_t nc = g.count();
  std::vector<std::uint32_t> start(nc + 1, 0), bin(m);
  for (std::size_t i = 0; i < m; ++i) {
    bin[i] = g.bin(s.x[i]);
    ++start[bin[i] + 1];
  }
  for (std::size_t c = 0; c < nc; ++c) start[c + 1] += start[c];
  std::vector<std::size_t> perm(m);
  for (std::size_t i = 0; i < m; ++i) perm[start[bin[i]]++] = i;  // stable
  s.permute(perm);
}

}  // namespace ccdm::dem
