// The one file of the app that sees the PETSc, HDF5, METIS and Eigen headers (version macros).
#include "versions.hpp"

#include <H5public.h>
#include <fmt/format.h>
#include <metis.h>
#include <mpi.h>
#include <petscversion.h>

#include <Eigen/Core>

#ifndef CCDM_VERSION
#define CCDM_VERSION "unknown"
#endif
#include "ccdm_git_revision.hpp"  // CCDM_GIT_REVISION, written at build time

namespace ccdm::app {

std::string ccdm_version() { return CCDM_VERSION; }
std::string git_revision() { return CCDM_GIT_REVISION; }

std::string version_report() {
  char mpi[MPI_MAX_LIBRARY_VERSION_STRING] = {};
  int len = 0;
  MPI_Get_library_version(mpi, &len);
  std::string mpi_text(mpi, static_cast<std::size_t>(len));
  const auto nl = mpi_text.find_first_of(std::string("\r\n\0", 3));
  if (nl != std::string::npos) mpi_text.resize(nl);
  int mpi_major = 0, mpi_minor = 0;
  MPI_Get_version(&mpi_major, &mpi_minor);
  std::string s;
  s += fmt::format("ccdm {}\n", CCDM_VERSION);
  s += fmt::format("git revision: {}\n", CCDM_GIT_REVISION);
  s += fmt::format("MPI: {} (MPI standard {}.{})\n", mpi_text, mpi_major, mpi_minor);
  s += fmt::format("PETSc: {}.{}.{}\n", PETSC_VERSION_MAJOR, PETSC_VERSION_MINOR, PETSC_VERSION_SUBMINOR);
  s += fmt::format("HDF5: {}.{}.{}{}\n", H5_VERS_MAJOR, H5_VERS_MINOR, H5_VERS_RELEASE,
#ifdef H5_HAVE_PARALLEL
                   " (parallel)"
#else
                   ""
#endif
  );
  s += fmt::format("METIS: {}.{}.{}\n", METIS_VER_MAJOR, METIS_VER_MINOR, METIS_VER_SUBMINOR);
  s += fmt::format("Eigen: {}.{}.{}\n", EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION);
  return s;
}

}  // namespace ccdm::app
