# Benchmark tools (tools/scaling.py, tools/workprec.py, tools/bench_throughput.py): only the
# scaling chain is tested here (generate + local submit on 1 and 2 ranks + collect on a tiny
# bed); the benchmarks themselves write numbers to tools/results/, never assertions.
add_test(NAME bench_scaling_chain
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/bench/test_scaling_chain.py --ccdm $<TARGET_FILE:ccdm>
                 --mpiexec ${MPIEXEC_EXECUTABLE} --work ${CMAKE_CURRENT_BINARY_DIR}/bench/scaling_chain
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(bench_scaling_chain PROPERTIES LABELS "verification" TIMEOUT 120 PROCESSORS 2
                     ENVIRONMENT "${CCDM_TEST_ENV}")
