# DEM layer: contact laws (header-only, include/ccdm/dem/contact/), neighbour list with
# contact history, walls, the contact sweep, velocity Verlet, random insertion, health checks.
# Links only ccdm_core: no MPI, no gas (DESIGN.md).
add_library(ccdm_dem STATIC
  contact_forces.cpp
  contact_lanes.cpp
  health.cpp
  insertion.cpp
  integrator.cpp
  neighbor_list.cpp)
target_link_libraries(ccdm_dem PUBLIC ccdm_core)
# sqrt never sets errno in the kernels' use (arguments are >= 0): lets the compiler inline
# sqrtsd without the error branch. Results are bitwise unchanged (sqrt is exact-rounded).
target_compile_options(ccdm_dem PRIVATE -fno-math-errno)
# The lane kernel must repeat the scalar sweep's operations exactly: no contraction to FMA.
set_source_files_properties(contact_lanes.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
