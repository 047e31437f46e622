cmake_minimum_required(VERSION 3.25)
project(ccdm VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CCDM_NATIVE "Tune for this machine's CPU (-march=native)" OFF)
option(CCDM_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(CCDM_TESTS "Build the test suite" ON)
option(CCDM_WERROR "Treat warnings as errors" OFF)

# ---- dependencies (all Debian packages; tools/setup.sh installs them) ----
find_package(MPI REQUIRED COMPONENTS C CXX)
find_package(PkgConfig REQUIRED)
pkg_check_modules(PETSC REQUIRED IMPORTED_TARGET PETSc)
set(HDF5_PREFER_PARALLEL TRUE)
find_package(HDF5 REQUIRED COMPONENTS C)
if(NOT HDF5_IS_PARALLEL)
  message(FATAL_ERROR "ccdm needs parallel HDF5 (Debian: libhdf5-openmpi-dev), but the HDF5 found "
                      "(${HDF5_INCLUDE_DIRS}) is serial. Run tools/setup.sh.")
endif()
find_path(METIS_INCLUDE_DIR metis.h REQUIRED)
find_library(METIS_LIBRARY metis REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_library(ccdm_metis INTERFACE)
target_include_directories(ccdm_metis INTERFACE ${METIS_INCLUDE_DIR})
target_link_libraries(ccdm_metis INTERFACE ${METIS_LIBRARY})
add_library(ccdm_hdf5 INTERFACE)
target_include_directories(ccdm_hdf5 INTERFACE ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS})
target_link_libraries(ccdm_hdf5 INTERFACE ${HDF5_C_LIBRARIES} MPI::MPI_C)
target_compile_definitions(ccdm_hdf5 INTERFACE ${HDF5_C_DEFINITIONS})

# ---- common compile settings ----
add_library(ccdm_options INTERFACE)
target_compile_options(ccdm_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow)
# errno is never read after a math call: without this a std::sqrt is a branch (the errno path)
# and keeps loops with square roots from vectorizing. The results are the same IEEE doubles.
target_compile_options(ccdm_options INTERFACE -fno-math-errno)
if(CCDM_WERROR)
  target_compile_options(ccdm_options INTERFACE -Werror)
endif()
if(CCDM_NATIVE)
  target_compile_options(ccdm_options INTERFACE -march=native)
endif()
if(CCDM_SANITIZE)
  target_compile_options(ccdm_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer)
  target_link_options(ccdm_options INTERFACE -fsanitize=address,undefined)
endif()
target_include_directories(ccdm_options INTERFACE ${PROJECT_SOURCE_DIR}/include)

# git revision, for `ccdm version` and run.json: taken at build time (every build checks it, and
# a changed revision recompiles the two files that print it), with -dirty for local changes
set(CCDM_GIT_REVISION_HEADER ${PROJECT_BINARY_DIR}/generated/ccdm_git_revision.hpp)
add_custom_target(ccdm_git_revision
                  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${CCDM_GIT_REVISION_HEADER}
                          -P ${PROJECT_SOURCE_DIR}/cmake/git_revision.cmake
                  BYPRODUCTS ${CCDM_GIT_REVISION_HEADER}
                  COMMENT "git revision")

add_subdirectory(src)

if(CCDM_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
