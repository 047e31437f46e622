#include "ccdm/sim/simulation.hpp"

#include "ccdm/core/error.hpp"

namespace ccdm {

int run_simulation(const Case&, const RunOptions&) {
  throw Error(ExitCode::other, "ccdm run: the simulation driver is being integrated (not yet available)");
}

}  // namespace ccdm
