# Coupling layer: voidage and moments, drag laws (header-only), formulations and schemes.
# Links only the core (no MPI: the driver does the halo sums).
add_library(ccdm_coupling STATIC
  sphere_box.cpp
  voidage.cpp
  coupling.cpp
  vector_math.cpp
  uniform_bed.cpp)
target_link_libraries(ccdm_coupling PUBLIC ccdm_core)
# glibc's vector math library (libmvec) for the batched drag sweep (vector_math.hpp)
target_link_libraries(ccdm_coupling PRIVATE mvec)
# The vector clones (AVX2, AVX-512F) must give the base clone's doubles: no contraction to FMA
# (AVX-512F implies FMA).
set_source_files_properties(coupling.cpp voidage.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)

# figure9: Feng & Yu (2004) Fig. 9 reconstruction computed with these kernels
# (tools/figure9.py runs it and plots figure9.png).
add_executable(figure9 figure9_main.cpp)
target_link_libraries(figure9 PRIVATE ccdm_coupling)

# bench_coupling: ns per particle of the coupling kernels on the Feng & Yu bed
# (tools/bench_coupling.cpp; not part of the tests). Build it explicitly.
add_executable(bench_coupling EXCLUDE_FROM_ALL ${PROJECT_SOURCE_DIR}/tools/bench_coupling.cpp)
target_link_libraries(bench_coupling PRIVATE ccdm_coupling)
