// libFuzzer target for the case loader: any input must either load or throw ccdm::InputError
// (exit 2); any other exception, crash or sanitizer report is a bug. An input whose first line
// starts with "=" uses the rest of that line as one --set argument.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "ccdm/case/load.hpp"
#include "ccdm/core/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> sets;
  if (!text.empty() && text[0] == '=') {
    const auto nl = text.find('\n');
    sets.push_back(text.substr(1, nl == std::string::npos ? std::string::npos : nl - 1));
    text = nl == std::string::npos ? std::string() : text.substr(nl + 1);
  }
  try {
    const ccdm::Case c = ccdm::input::load_case_text(text, "/tmp/ccdm_fuzz/case.yaml", sets);
    (void)ccdm::input::inspect_case(c);
    // The resolved case must load back.
    (void)ccdm::input::load_case_text(c.resolved_yaml, "/tmp/ccdm_fuzz/resolved.yaml");
  } catch (const ccdm::InputError&) {
  }
  return 0;
}
