# Gas layer: staggered finite volumes + PETSc pressure solve. Links the core and the cell halo,
# never the DEM or the particles (DESIGN.md).
add_library(ccdm_gas STATIC gas_solver.cpp pressure_solver.cpp band_cholesky.cpp row_mult.cpp fused_cg.cpp petsc_init.cpp)
target_link_libraries(ccdm_gas PUBLIC ccdm_core ccdm_cell_halo PkgConfig::PETSC MPI::MPI_CXX)
# The gas step timed phase by phase with the TSC (bench_gas prints the table; off by default:
# a profiling build, x86-64 only).
option(CCDM_GAS_PHASE_TIMERS "Time the gas step's phases with the TSC (bench_gas prints them)" OFF)
if(CCDM_GAS_PHASE_TIMERS)
  if(NOT CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
    message(FATAL_ERROR "CCDM_GAS_PHASE_TIMERS reads the x86-64 TSC; this is ${CMAKE_SYSTEM_PROCESSOR}")
  endif()
  target_compile_definitions(ccdm_gas PUBLIC CCDM_GAS_PHASE_TIMERS=1)
endif()
# The predictor's, the band solve's and the fused CG's AVX-512F kernels repeat the baseline's operations exactly:
# no contraction to FMA (AVX-512F implies FMA).
set_source_files_properties(gas_solver.cpp band_cholesky.cpp row_mult.cpp fused_cg.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)

# Benchmark: cost per gas step and KSP iterations (tools/bench_gas.cpp).
add_executable(bench_gas ${PROJECT_SOURCE_DIR}/tools/bench_gas.cpp)
target_link_libraries(bench_gas PRIVATE ccdm_gas)
