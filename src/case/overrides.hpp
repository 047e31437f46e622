// Private to the case layer: applies --set KEY=VALUE arguments to a parsed YAML case tree.
#pragma once
#include <string>
#include <vector>

#include "reader.hpp"

namespace ccdm::input::detail {

// Applies every override in order; returns the key paths they created or replaced, so errors
// found later in those values name the --set argument. Throws InputError for malformed
// arguments, values that are not YAML, list indices out of range, and paths through a scalar.
std::vector<SetOrigin> apply_overrides(YAML::Node& root, const std::vector<std::string>& sets, const std::string& file);

}  // namespace ccdm::input::detail
