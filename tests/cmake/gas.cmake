# Gas layer and its cell halo (tests/mpi, tests/verification, tests/stability: test_gas_*).
if(TARGET ccdm_gas)
  ccdm_add_mpi_test(NAME gas_cell_halo SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/mpi/test_gas_cell_halo.cpp
                    LIBS ccdm_gas LABELS unit RANKS 1 2 4)
endif()
if(TARGET ccdm_gas)
  ccdm_add_mpi_test(NAME gas_channel SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/verification/test_gas_channel.cpp
                    LIBS ccdm_gas LABELS verification RANKS 1 2 4)
endif()
if(TARGET ccdm_gas)
  ccdm_add_mpi_test(NAME gas_porous SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/verification/test_gas_porous.cpp
                    LIBS ccdm_gas LABELS verification RANKS 1 2 4)
endif()
if(TARGET ccdm_gas)
  ccdm_add_mpi_test(NAME gas_parallel SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/mpi/test_gas_parallel.cpp
                    LIBS ccdm_gas LABELS unit RANKS 1 2 4)
endif()
if(TARGET ccdm_gas)
  # 1 rank in the default suite; the same run on 2 ranks (about 4x slower per step on a shared
  # 2-core machine: MPI latency dominates a 1600-cell grid) is labelled long.
  ccdm_add_mpi_test(NAME gas_stability SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/stability/test_gas_packed_bed.cpp
                    LIBS ccdm_gas LABELS stability RANKS 1)
  ccdm_add_mpi_test(NAME gas_stability_mpi SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/stability/test_gas_packed_bed.cpp
                    LIBS ccdm_gas LABELS "stability;long" RANKS 2)
endif()
if(TARGET ccdm_gas)
  ccdm_add_test(NAME gas_band_cholesky SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_gas_band_cholesky.cpp
                LIBS ccdm_gas LABELS unit)
endif()
