# Case layer: YAML -> validated ccdm::Case (parsing, --set overrides, defaults, validation,
# physics inspection, packing CSV). Knows nothing of physics kernels, MPI or PETSc.
add_library(ccdm_case STATIC load.cpp reader.cpp overrides.cpp resolved.cpp inspect.cpp packing_csv.cpp)
target_link_libraries(ccdm_case PUBLIC ccdm_core PRIVATE yaml-cpp fmt::fmt)
