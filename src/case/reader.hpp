// Private to the case layer: typed, path-aware access to a YAML tree with SPEC-style errors
//   FILE:LINE:COL: key.path: <found>; <allowed>
// Values that came from a --set override are located by the --set argument instead.
#pragma once
#include <yaml-cpp/yaml.h>

#include <array>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ccdm/case/registry.hpp"
#include "ccdm/core/vec3.hpp"

namespace ccdm::input::detail {

// A key path created or replaced by a --set argument.
struct SetOrigin {
  std::string path;  // dotted, e.g. "phases.1.inlet_velocity"
  std::string arg;   // the argument as given, e.g. "phases.1.inlet_velocity=1.2"
};

std::size_t edit_distance(std::string_view a, std::string_view b);
// "did you mean 'x'? " for the closest candidate within a small edit distance, else "".
std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates);
std::string join_path(const std::string& parent, std::string_view key);
// How a node reads in a message: 'text' for strings, the number itself, "a list of 2",
// "a map", "nothing (null)".
std::string describe(const YAML::Node& node);
std::string fmt_number(double x);  // shortest text that reads back to the same double

class Reader {
 public:
  Reader(std::string file, std::vector<SetOrigin> origins) : file_(std::move(file)), origins_(std::move(origins)) {}

  // "FILE:LINE:COL" of the node, or "FILE: --set ARG" when `path` came from --set.
  std::string where(const YAML::Node& node, const std::string& path) const;
  [[noreturn]] void fail(const YAML::Node& node, const std::string& path, const std::string& what) const;
  const std::string& file() const { return file_; }

  // Typed scalar reads; `allowed` is the "what is allowed" part of a type error.
  double number(const YAML::Node& n, const std::string& path, const std::string& allowed) const;
  std::int64_t integer(const YAML::Node& n, const std::string& path, const std::string& allowed) const;
  bool boolean(const YAML::Node& n, const std::string& path) const;
  std::string string(const YAML::Node& n, const std::string& path, const std::string& allowed) const;
  Vec3 vec3(const YAML::Node& n, const std::string& path, const std::string& allowed) const;
  std::array<int, 3> cells(const YAML::Node& n, const std::string& path) const;

  template <class E>
  E choice(const YAML::Node& n, const std::string& path) const {
    const std::string allowed = "valid choices are: " + valid_choices<E>();
    if (!n.IsScalar() || n.Scalar().empty()) fail(n, path, "found " + describe(n) + "; " + allowed);
    std::vector<std::string> names;
    for (const auto& row : EnumTable<E>::rows) {
      if (row.name == n.Scalar()) return row.value;
      names.emplace_back(row.name);
    }
    fail(n, path, "found " + describe(n) + "; " + did_you_mean(n.Scalar(), names) + allowed);
  }

 private:
  std::string file_;
  std::vector<SetOrigin> origins_;
};

// A YAML map checked against its allowed keys (unknown keys fail with "did you mean"; duplicate
// keys fail), with lookups by key. Keeps the file's key order.
class MapView {
 public:
  MapView(const Reader& r, const YAML::Node& node, std::string path, std::vector<std::string> allowed);

  bool has(std::string_view key) const;
  YAML::Node get(std::string_view key) const;  // a null Node when absent: check has() first
  std::string path_of(std::string_view key) const { return join_path(path_, key); }
  const std::string& path() const { return path_; }
  const YAML::Node& node() const { return node_; }
  const std::vector<std::pair<std::string, YAML::Node>>& entries() const { return entries_; }
  const Reader& reader() const { return r_; }
  [[noreturn]] void missing(std::string_view key, const std::string& allowed) const;

  // Convenience reads of one key; the rule text is the "allowed" part of the message.
  struct Range {
    double lo = -std::numeric_limits<double>::infinity();
    double hi = std::numeric_limits<double>::infinity();
    bool lo_open = false, hi_open = false;
    std::string unit;
    std::string text() const;
  };
  double number(std::string_view key, const Range& rule, std::optional<double> fallback) const;
  std::int64_t integer(std::string_view key, std::int64_t lo, std::int64_t hi,
                       std::optional<std::int64_t> fallback) const;

 private:
  const Reader& r_;
  YAML::Node node_;
  std::string path_;
  std::vector<std::pair<std::string, YAML::Node>> entries_;
};

MapView::Range positive(std::string unit = {});
MapView::Range non_negative(std::string unit = {});

}  // namespace ccdm::input::detail
