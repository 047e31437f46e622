// Versions of ccdm and of the libraries it was built with, for `ccdm version` and run.json.
#pragma once
#include <string>

namespace ccdm::app {

std::string ccdm_version();  // PROJECT_VERSION
std::string git_revision();  // CCDM_GIT_REVISION at build time (-dirty: local changes)
// Multi-line report: ccdm, git, MPI (MPI_Get_library_version), PETSc, HDF5, METIS, Eigen.
std::string version_report();

}  // namespace ccdm::app
