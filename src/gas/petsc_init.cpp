// PETSc start-up and shut-down for the gas layer (after MPI_Init; PETSc then leaves MPI alone).
#include <petscsys.h>

#include <string>
#include <vector>

#include "ccdm/core/error.hpp"
#include "ccdm/gas/gas_solver.hpp"

namespace ccdm::gas {

void petsc_initialize(const std::vector<std::string>& args) {
  PetscBool done = PETSC_FALSE;
  PetscInitialized(&done);
  if (done) return;
  static std::vector<std::string> storage;  // PETSc keeps pointers into argv
  static std::vector<char*> argv;
  storage.clear();
  storage.push_back("ccdm");
  storage.insert(storage.end(), args.begin(), args.end());
  argv.clear();
  for (auto& s : storage) argv.push_back(s.data());
  argv.push_back(nullptr);
  int argc = int(storage.size());
  char** pargv = argv.data();
  const PetscErrorCode ierr = PetscInitialize(&argc, &pargv, nullptr, nullptr);
  if (ierr != 0) throw Error(ExitCode::other, "PetscInitialize failed");
}

void petsc_finalize() {
  PetscBool done = PETSC_FALSE;
  PetscInitialized(&done);
  PetscBool finalized = PETSC_FALSE;
  PetscFinalized(&finalized);
  if (done && !finalized) PetscFinalize();
}

}  // namespace ccdm::gas
