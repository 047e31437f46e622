# Parallel layer (particle side): partition, particle exchange, driver collectives.
foreach(t partition exchange collectives)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/mpi/test_parallel_${t}.cpp)
    ccdm_add_mpi_test(NAME parallel_${t} SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/mpi/test_parallel_${t}.cpp
                      LIBS ccdm_parallel LABELS unit RANKS 1 2 4)
  endif()
endforeach()
