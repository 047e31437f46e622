# The `ccdm` executable: command line (CLI11), MPI init, exit codes, `check` report, `version`.
# versions.cpp is the only file that sees the PETSc/HDF5/METIS/Eigen headers (version macros).
add_library(ccdm_app_versions STATIC versions.cpp)
target_link_libraries(ccdm_app_versions PRIVATE ccdm_options fmt::fmt MPI::MPI_CXX PkgConfig::PETSC ccdm_hdf5
                                                ccdm_metis Eigen3::Eigen)
target_compile_definitions(ccdm_app_versions PRIVATE CCDM_VERSION="${PROJECT_VERSION}")
add_dependencies(ccdm_app_versions ccdm_git_revision)
target_include_directories(ccdm_app_versions PRIVATE ${PROJECT_BINARY_DIR}/generated)

add_executable(ccdm main.cpp check_report.cpp)
target_link_libraries(ccdm PRIVATE ccdm_case ccdm_sim ccdm_gas ccdm_parallel ccdm_cell_halo ccdm_io ccdm_app_versions CLI11::CLI11 fmt::fmt MPI::MPI_CXX)
set_target_properties(ccdm PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
