# Parallel layer (particle side): partition, particle exchange, driver collectives.
foreach(t partition exchange collectives)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/mpi/test_parallel_${t}.cpp)
    ccdm_add_mpi_test(NAME parallel_${t} SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/mpi/test_parallel_${t}.cpp
                      LIBS ccdm_parallel LABELS unit RANKS 1 2 4)
  endif()
endforeach()
# Repartitioning during a run (case key `parallel`, run.json `load_balance`): a bed inserted in
# the upper half of its box falls to the floor; on 2 and 4 ranks the run must repartition, the
# particle imbalance must fall and the particle set must be preserved (1 rank: no check fires).
# The same with the gas on (suffix _gas, rebalance_gas_bed.yaml): the gas state moves with its
# cells (the run equals the one without repartitioning to round-off).
foreach(variant "" _gas)
  foreach(np 1 2 4)
    set(extra_args "")
    if(np EQUAL 2)
      set(extra_args --time-measure)
    endif()
    if(variant STREQUAL "_gas")
      list(APPEND extra_args --gas)
    endif()
    add_test(NAME parallel_rebalance${variant}_np${np}
             COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/parallel/test_parallel_rebalance.py
                     --ccdm $<TARGET_FILE:ccdm> --mpiexec ${MPIEXEC_EXECUTABLE} --ranks ${np} ${extra_args}
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(parallel_rebalance${variant}_np${np} PROPERTIES LABELS "verification;mpi" TIMEOUT 600
                         PROCESSORS ${np} ENVIRONMENT "${CCDM_TEST_ENV}")
  endforeach()
endforeach()
# The set-up's partition by estimated work (run.json load_balance.setup): a packed block under
# loose beads on 2 and 4 ranks is repartitioned by work once, deterministically, with the
# 1-rank physics.
foreach(np 2 4)
  add_test(NAME parallel_setup_balance_np${np}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/parallel/test_parallel_setup_balance.py
                   --ccdm $<TARGET_FILE:ccdm> --mpiexec ${MPIEXEC_EXECUTABLE} --ranks ${np}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(parallel_setup_balance_np${np} PROPERTIES LABELS "verification;mpi" TIMEOUT 300
                       PROCESSORS ${np} ENVIRONMENT "${CCDM_TEST_ENV}")
endforeach()
# Exact restart with repartitioning on: checkpoint at step 4000 of the bed above (after two
# repartitions, before the third), restart on 2 ranks, particles bit-identical at the end.
add_test(NAME parallel_rebalance_restart_np2
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/stability/test_restart.py --ccdm $<TARGET_FILE:ccdm>
                 --mpiexec ${MPIEXEC_EXECUTABLE} --ranks 2 --case ${CMAKE_CURRENT_SOURCE_DIR}/parallel/rebalance_bed.yaml
                 --ckpt-time 0.01
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(parallel_rebalance_restart_np2 PROPERTIES LABELS "verification;mpi" TIMEOUT 300 PROCESSORS 2
                     ENVIRONMENT "${CCDM_TEST_ENV}")
# Exact restart across a repartition with the gas on (particles and gas fields bit-identical).
add_test(NAME parallel_rebalance_gas_restart_np2
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/stability/test_restart.py --ccdm $<TARGET_FILE:ccdm>
                 --mpiexec ${MPIEXEC_EXECUTABLE} --ranks 2
                 --case ${CMAKE_CURRENT_SOURCE_DIR}/parallel/rebalance_gas_bed.yaml --ckpt-time 0.02
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(parallel_rebalance_gas_restart_np2 PROPERTIES LABELS "verification;mpi" TIMEOUT 300 PROCESSORS 2
                     ENVIRONMENT "${CCDM_TEST_ENV}")
