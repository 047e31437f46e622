// Health checks (see health.hpp).
#include "ccdm/dem/health.hpp"

#include <cmath>
#include <sstream>

namespace ccdm::dem {
namespace {
bool finite(const Vec3& a) { return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z); }
std::string str(const Vec3& a) {
  std::ostringstream o;
  o.precision(9);
  o << "(" << a.x << ", " << a.y << ", " << a.z << ")";
  return o.str();
}
}  // namespace

int find_unhealthy(const ParticleStore& s, Vec3 lo, Vec3 hi, std::string* message, std::array<bool, 3> check_axis) {
  for (std::size_t i = 0; i < s.n_owned; ++i) {
    const char* what = nullptr;
    Vec3 value;
    if (!finite(s.x[i])) {
      what = "position";
      value = s.x[i];
    } else if (!finite(s.v[i])) {
      what = "velocity";
      value = s.v[i];
    } else if (!finite(s.omega[i])) {
      what = "angular velocity";
      value = s.omega[i];
    }
    if (what) {
      if (message)
        *message = "particle id " + std::to_string(s.id[i]) + ": non-finite " + what + " " + str(value) +
                   " (likely remedy: a smaller time.dt)";
      return int(i);
    }
    for (int a = 0; a < 3; ++a) {
      if (!check_axis[std::size_t(a)]) continue;
      const double p = s.x[i][a];
      if (p < lo[a] || p > hi[a]) {
        if (message) {
          std::ostringstream o;
          o << "particle id " << s.id[i] << " escaped through the " << char('x' + a) << (p < lo[a] ? "-" : "+")
            << " wall: position " << str(s.x[i]) << ", velocity " << str(s.v[i]) << ", domain " << char('x' + a)
            << " in [" << lo[a] << ", " << hi[a] << "] (likely remedy: a smaller time.dt)";
          *message = o.str();
        }
        return int(i);
      }
    }
  }
  return -1;
}

bool overlap_exceeded(const ContactStats& st, double limit, std::string* message) {
  if (!(st.max_overlap_ratio > limit)) return false;
  if (message) {
    std::ostringstream o;
    o << "overlap " << st.max_overlap_ratio << " of the smaller diameter exceeds the limit " << limit
      << " in the contact of particle id " << st.max_overlap_id_a;
    if (st.max_overlap_id_b >= 0)
      o << " with particle id " << st.max_overlap_id_b;
    else
      o << " with the "
        << "xxyyzz"[-1 - st.max_overlap_id_b] << ((-1 - st.max_overlap_id_b) % 2 ? "+" : "-") << " wall";
    o << " (likely remedy: a smaller time.dt or stiffer/softer contact parameters)";
    *message = o.str();
  }
  return true;
}

}  // namespace ccdm::dem
