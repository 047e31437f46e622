# Diagnostics: statistics as plain functions over arrays (no MPI, no I/O).
add_library(ccdm_diagnostics STATIC diagnostics.cpp)
target_link_libraries(ccdm_diagnostics PUBLIC ccdm_core)
