// The simulation driver: owns every piece of state, runs the case's phases (SPEC.md).
#pragma once
#include <string>
#include <vector>

#include "ccdm/case/case.hpp"

namespace ccdm {

struct RunOptions {
  std::string out_dir;                  // run folder (created if missing)
  std::string restart_file;             // empty: fresh start
  std::vector<std::string> petsc_args;  // everything after `--` on the command line
  bool quiet = false;
  std::string command_line;  // for run.json
};

// Runs the case on MPI_COMM_WORLD. Collective. Returns the process exit code (SPEC.md);
// errors are reported on rank 0 before returning.
int run_simulation(const Case& c, const RunOptions& opts);

}  // namespace ccdm
