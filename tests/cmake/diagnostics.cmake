# Diagnostics layer tests (pure functions, no MPI).
ccdm_add_test(NAME diagnostics_stats SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_diagnostics_stats.cpp
              LIBS ccdm_diagnostics LABELS unit)
