#include "reader.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>

#include "ccdm/core/error.hpp"

namespace ccdm::input::detail {

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates) {
  std::size_t best = std::numeric_limits<std::size_t>::max();
  const std::string* best_name = nullptr;
  for (const auto& c : candidates) {
    const std::size_t d = edit_distance(word, c);
    if (d < best) {
      best = d;
      best_name = &c;
    }
  }
  const std::size_t limit = std::max<std::size_t>(2, word.size() / 3);
  if (best_name == nullptr || best > limit || best == 0) return {};
  return "did you mean '" + *best_name + "'? ";
}

std::string join_path(const std::string& parent, std::string_view key) {
  if (parent.empty()) return std::string(key);
  return parent + "." + std::string(key);
}

std::string fmt_number(double x) {
  // The shorter of the shortest round-trip text and the shortest round-trip %g text:
  // 2500, 0.001, 1e+08, 2.5e-06. Both read back to exactly x.
  const std::string plain = fmt::format("{}", x);
  for (int p = 1; p < 17; ++p) {
    std::string s = fmt::format("{:.{}g}", x, p);
    if (std::strtod(s.c_str(), nullptr) == x) return s.size() < plain.size() ? s : plain;
  }
  return plain;
}

std::string describe(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "nothing (null)";
  if (node.IsSequence()) return fmt::format("a list of {}", node.size());
  if (node.IsMap()) return "a map";
  if (node.Tag() == "!") return "the string \"" + node.Scalar() + "\"";
  return "'" + node.Scalar() + "'";
}

namespace {

bool starts_with_path(const std::string& path, const std::string& prefix) {
  if (path.size() < prefix.size() || path.compare(0, prefix.size(), prefix) != 0) return false;
  return path.size() == prefix.size() || path[prefix.size()] == '.';
}

bool looks_numeric(const std::string& s) {
  if (s.empty()) return false;
  return std::all_of(s.begin(), s.end(), [](char ch) {
    return (ch >= '0' && ch <= '9') || ch == '+' || ch == '-' || ch == '.' || ch == 'e' || ch == 'E';
  });
}

std::optional<double> parse_double(const std::string& s) {
  if (!looks_numeric(s)) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0' || !std::isfinite(v)) return std::nullopt;
  return v;
}

bool is_quoted(const YAML::Node& n) { return n.Tag() == "!"; }

}  // namespace

std::string Reader::where(const YAML::Node& node, const std::string& path) const {
  // The longest --set path that covers `path` names the argument.
  const SetOrigin* origin = nullptr;
  for (const auto& o : origins_)
    if (starts_with_path(path, o.path) && (origin == nullptr || o.path.size() >= origin->path.size())) origin = &o;
  if (origin != nullptr) return file_ + ": --set " + origin->arg;
  if (node.IsDefined()) {
    const YAML::Mark m = node.Mark();
    if (m.line >= 0) return fmt::format("{}:{}:{}", file_, m.line + 1, m.column + 1);
  }
  return file_;
}

void Reader::fail(const YAML::Node& node, const std::string& path, const std::string& what) const {
  std::string msg = where(node, path) + ": ";
  if (!path.empty()) msg += path + ": ";
  throw InputError(msg + what);
}

double Reader::number(const YAML::Node& n, const std::string& path, const std::string& allowed) const {
  if (n.IsScalar() && !is_quoted(n)) {
    if (auto v = parse_double(n.Scalar())) return *v;
  }
  std::string hint;
  if (n.IsScalar() && is_quoted(n) && parse_double(n.Scalar()))
    hint = " (remove the quotes: a quoted number is a string)";
  fail(n, path, "found " + describe(n) + hint + "; expected " + allowed);
}

std::int64_t Reader::integer(const YAML::Node& n, const std::string& path, const std::string& allowed) const {
  if (n.IsScalar() && !is_quoted(n)) {
    std::string s = n.Scalar();
    if (!s.empty() && s[0] == '+') s.erase(0, 1);
    std::int64_t v = 0;
    const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (!s.empty() && ec == std::errc() && p == s.data() + s.size()) return v;
    if (const auto d = parse_double(n.Scalar())) {
      if (*d == std::floor(*d) && std::fabs(*d) < 9e15)
        fail(n, path,
             fmt::format("found {}, written as a floating-point number; expected {} (write {:.0f})", describe(n),
                         allowed, *d));
      fail(n, path, "found " + describe(n) + ", which is not an integer; expected " + allowed);
    }
  }
  std::string hint;
  if (n.IsScalar() && is_quoted(n) && parse_double(n.Scalar()))
    hint = " (remove the quotes: a quoted number is a string)";
  fail(n, path, "found " + describe(n) + hint + "; expected " + allowed);
}

bool Reader::boolean(const YAML::Node& n, const std::string& path) const {
  if (n.IsScalar() && !is_quoted(n)) {
    static const std::array<std::string_view, 9> yes{"on", "On", "ON", "true", "True", "TRUE", "yes", "Yes", "YES"};
    static const std::array<std::string_view, 9> no{"off", "Off", "OFF", "false", "False", "FALSE", "no", "No", "NO"};
    const std::string& s = n.Scalar();
    if (std::find(yes.begin(), yes.end(), s) != yes.end()) return true;
    if (std::find(no.begin(), no.end(), s) != no.end()) return false;
  }
  fail(n, path, "found " + describe(n) + "; expected on or off (also true/false, yes/no)");
}

std::string Reader::string(const YAML::Node& n, const std::string& path, const std::string& allowed) const {
  if (n.IsScalar()) return n.Scalar();
  fail(n, path, "found " + describe(n) + "; expected " + allowed);
}

Vec3 Reader::vec3(const YAML::Node& n, const std::string& path, const std::string& allowed) const {
  if (!n.IsSequence() || n.size() != 3) fail(n, path, "found " + describe(n) + "; expected " + allowed);
  Vec3 v;
  for (int i = 0; i < 3; ++i) v[i] = number(n[i], join_path(path, std::to_string(i)), "a number");
  return v;
}

std::array<int, 3> Reader::cells(const YAML::Node& n, const std::string& path) const {
  const std::string allowed = "a list of 3 positive integers [nx, ny, nz]";
  if (!n.IsSequence() || n.size() != 3) fail(n, path, "found " + describe(n) + "; expected " + allowed);
  std::array<int, 3> c{};
  for (int i = 0; i < 3; ++i) {
    const std::string p = join_path(path, std::to_string(i));
    const std::int64_t v = integer(n[i], p, "a positive integer");
    if (v < 1 || v > 100000000) fail(n[i], p, "found " + std::to_string(v) + "; expected a positive integer");
    c[static_cast<std::size_t>(i)] = static_cast<int>(v);
  }
  return c;
}

MapView::MapView(const Reader& r, const YAML::Node& node, std::string path, std::vector<std::string> allowed)
    : r_(r), node_(node), path_(std::move(path)) {
  std::string keys;
  for (const auto& k : allowed) keys += (keys.empty() ? "" : ", ") + k;
  if (!node.IsMap()) r.fail(node, path_, "found " + describe(node) + "; expected a map with keys " + keys);
  for (auto it = node.begin(); it != node.end(); ++it) {
    const YAML::Node k = it->first;
    if (!k.IsScalar()) r.fail(k, path_, "found a key that is " + describe(k) + "; keys are names");
    const std::string& name = k.Scalar();
    const std::string p = join_path(path_, name);
    for (const auto& e : entries_)
      if (e.first == name) r.fail(k, p, "duplicate key '" + name + "'; each key may appear once");
    if (std::find(allowed.begin(), allowed.end(), name) == allowed.end()) {
      const std::string where_text = path_.empty() ? "at the top level" : "in " + path_;
      r.fail(k, p,
             "unknown key '" + name + "'; " + did_you_mean(name, allowed) + "allowed keys " + where_text +
                 " are: " + keys);
    }
    entries_.emplace_back(name, it->second);
  }
}

bool MapView::has(std::string_view key) const {
  return std::any_of(entries_.begin(), entries_.end(), [&](const auto& e) { return e.first == key; });
}

YAML::Node MapView::get(std::string_view key) const {
  for (const auto& e : entries_)
    if (e.first == key) return e.second;
  return YAML::Node();
}

void MapView::missing(std::string_view key, const std::string& allowed) const {
  r_.fail(node_, path_of(key), "missing; this key is required (" + allowed + ")");
}

std::string MapView::Range::text() const {
  std::string s;
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (has_lo && has_hi)
    s = fmt::format("a number in {}{}, {}{}", lo_open ? "(" : "[", fmt_number(lo), fmt_number(hi), hi_open ? ")" : "]");
  else if (has_lo)
    s = fmt::format("a number {} {}", lo_open ? ">" : ">=", fmt_number(lo));
  else if (has_hi)
    s = fmt::format("a number {} {}", hi_open ? "<" : "<=", fmt_number(hi));
  else
    s = "a number";
  if (!unit.empty()) s += " (" + unit + ")";
  return s;
}

double MapView::number(std::string_view key, const Range& rule, std::optional<double> fallback) const {
  if (!has(key)) {
    if (!fallback) missing(key, rule.text());
    return *fallback;
  }
  const YAML::Node n = get(key);
  const std::string p = path_of(key);
  const double v = r_.number(n, p, rule.text());
  const bool ok = (rule.lo_open ? v > rule.lo : v >= rule.lo) && (rule.hi_open ? v < rule.hi : v <= rule.hi);
  if (!ok) r_.fail(n, p, "found " + n.Scalar() + "; expected " + rule.text());
  return v;
}

std::int64_t MapView::integer(std::string_view key, std::int64_t lo, std::int64_t hi,
                              std::optional<std::int64_t> fallback) const {
  std::string allowed;
  if (hi == std::numeric_limits<std::int64_t>::max())
    allowed = fmt::format("an integer >= {}", lo);
  else
    allowed = fmt::format("an integer in [{}, {}]", lo, hi);
  if (!has(key)) {
    if (!fallback) missing(key, allowed);
    return *fallback;
  }
  const YAML::Node n = get(key);
  const std::string p = path_of(key);
  const std::int64_t v = r_.integer(n, p, allowed);
  if (v < lo || v > hi) r_.fail(n, p, "found " + n.Scalar() + "; expected " + allowed);
  return v;
}

MapView::Range positive(std::string unit) {
  MapView::Range r;
  r.lo = 0;
  r.lo_open = true;
  r.unit = std::move(unit);
  return r;
}

MapView::Range non_negative(std::string unit) {
  MapView::Range r;
  r.lo = 0;
  r.unit = std::move(unit);
  return r;
}

}  // namespace ccdm::input::detail
