// What `ccdm check` prints after the resolved case: the modules that run and those skipped,
// the physics warnings, the memory estimate and the cost in particle-steps.
#pragma once
#include <string>
#include <vector>

#include "ccdm/case/case.hpp"

namespace ccdm::app {

constexpr double kBytesPerParticle = 400;  // ParticleStore fields + neighbour lists + history, rough
constexpr double kBytesPerGasCell = 400;   // gas fields + PETSc matrix rows, rough

// One line per module ("gas: off — no gas block").
std::vector<std::string> module_lines(const Case& c);
// Total simulated time of all phases (s).
double total_duration(const Case& c);
// The full report (lines prefixed "# " so the output of check stays valid YAML).
std::string check_report(const Case& c, const std::vector<std::string>& warnings);

}  // namespace ccdm::app
