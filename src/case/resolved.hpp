// Private to the case layer: the resolved case as YAML text (every default filled in, keys in
// SPEC.md's order), which loads back to the same Case.
#pragma once
#include <string>

#include "ccdm/case/case.hpp"

namespace ccdm::input::detail {

std::string resolved_yaml(const Case& c);

}  // namespace ccdm::input::detail
