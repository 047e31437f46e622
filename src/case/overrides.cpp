// --set KEY=VALUE: replaces (or adds) one key of the parsed case tree, by dotted path with list
// indices (phases.1.inlet_velocity); VALUE is parsed as YAML. Whether the key is allowed is
// decided by the validation that follows, which names the --set argument in its messages.
#include "overrides.hpp"

#include <charconv>

#include "ccdm/core/error.hpp"

namespace ccdm::input::detail {

namespace {

[[noreturn]] void set_error(const std::string& file, const std::string& arg, const std::string& what) {
  throw InputError(file + ": --set " + arg + ": " + what);
}

std::vector<std::string> split_path(const std::string& key) {
  std::vector<std::string> parts;
  std::string cur;
  for (char ch : key) {
    if (ch == '.') {
      parts.push_back(cur);
      cur.clear();
    } else {
      cur += ch;
    }
  }
  parts.push_back(cur);
  return parts;
}

std::optional<std::size_t> parse_index(const std::string& s) {
  std::size_t v = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || p != s.data() + s.size()) return std::nullopt;
  return v;
}

}  // namespace

std::vector<SetOrigin> apply_overrides(YAML::Node& root, const std::vector<std::string>& sets,
                                       const std::string& file) {
  std::vector<SetOrigin> origins;
  for (const std::string& arg : sets) {
    const auto eq = arg.find('=');
    if (eq == std::string::npos) set_error(file, arg, "expected KEY=VALUE (for example time.dt=1.0e-6)");
    const std::string key = arg.substr(0, eq);
    const std::string text = arg.substr(eq + 1);
    const std::vector<std::string> parts = split_path(key);
    for (const auto& p : parts)
      if (p.empty()) set_error(file, arg, "'" + key + "' is not a key path; expected names joined by '.' (gas.cells)");
    YAML::Node value;
    try {
      value = YAML::Load(text);
    } catch (const YAML::Exception& e) {
      set_error(file, arg, "the value '" + text + "' is not valid YAML (" + e.msg + ")");
    }
    if (!root.IsMap()) root = YAML::Node(YAML::NodeType::Map);

    // Walk to the parent of the last component, creating maps for keys that are absent.
    std::vector<YAML::Node> chain{root};
    std::string path;
    for (std::size_t i = 0; i < parts.size(); ++i) {
      YAML::Node node = chain.back();
      const std::string& part = parts[i];
      const std::string here = path.empty() ? part : path + "." + part;
      const bool last = i + 1 == parts.size();
      if (node.IsSequence()) {
        const auto idx = parse_index(part);
        if (!idx)
          set_error(file, arg,
                    "'" + path + "' is a list; expected an index 0.." + std::to_string(node.size() - 1) + " after '" +
                        path + ".', found '" + part + "'");
        if (*idx >= node.size())
          set_error(file, arg,
                    "index " + part + " is out of range: '" + path + "' has " + std::to_string(node.size()) +
                        " entries (0.." + std::to_string(node.size() - 1) + ")");
        if (last) {
          node[*idx] = value;
        } else {
          chain.push_back(node[*idx]);
        }
      } else if (node.IsMap() || node.IsNull()) {
        if (node.IsNull()) node = YAML::Node(YAML::NodeType::Map);
        bool found = false;
        for (auto it = node.begin(); it != node.end(); ++it)
          if (it->first.IsScalar() && it->first.Scalar() == part) found = true;
        if (last) {
          node[part] = value;
        } else {
          if (!found) {
            node[part] = YAML::Node(YAML::NodeType::Map);
            origins.push_back({here, arg});
          }
          chain.push_back(node[part]);
        }
      } else {
        set_error(file, arg,
                  "'" + path + "' is a single value (" + node.Scalar() + "), not a map or list; it has no key '" +
                      part + "'");
      }
      path = here;
    }
    origins.push_back({key, arg});
  }
  return origins;
}

}  // namespace ccdm::input::detail
