# Parallel layer. Two libraries so the particle exchange (parallel helper) and the cell halo
# (used by the gas solver and the coupling) can grow independently:
#   ccdm_cell_halo: cell_halo*.cpp   ccdm_parallel: every other .cpp here
file(GLOB halo_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cell_halo*.cpp)
file(GLOB parallel_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM parallel_sources ${halo_sources} "")
if(halo_sources)
  add_library(ccdm_cell_halo STATIC ${halo_sources})
  target_link_libraries(ccdm_cell_halo PUBLIC ccdm_core MPI::MPI_CXX PkgConfig::PETSC)
endif()
if(parallel_sources)
  add_library(ccdm_parallel STATIC ${parallel_sources})
  target_link_libraries(ccdm_parallel PUBLIC ccdm_core MPI::MPI_CXX PRIVATE ccdm_metis)
endif()
