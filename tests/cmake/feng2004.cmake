# The Feng & Yu 2004 matrix tooling end to end on tiny beds (tests/feng2004/test_matrix_smoke.py):
# tools/feng2004_matrix.py --smoke (shared settle run, two cases side by side, stopped by a
# SIGTERM to the driver, continued from their checkpoints, skipped once completed) and
# tools/feng2004_figures.py on the partial and on the completed runs.
add_test(NAME verification_feng2004_matrix_smoke
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/feng2004/test_matrix_smoke.py --ccdm $<TARGET_FILE:ccdm>
                 --launcher "${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} {ranks} --oversubscribe --bind-to none"
                 --work ${CMAKE_CURRENT_BINARY_DIR}/feng2004_matrix_smoke
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(verification_feng2004_matrix_smoke PROPERTIES LABELS verification TIMEOUT 180 PROCESSORS 2
                     ENVIRONMENT "${CCDM_TEST_ENV}")

# jobs/feng2004_array.slurm and .pbs with stand-ins for sbatch/srun/scontrol and qsub/qalter
# (tests/feng2004/test_array_mock.py): settle job, array tasks after it (afterok), requeue or
# resubmission at a time limit, a resubmitted matrix skips the completed runs.
foreach(scheduler slurm pbs)
  add_test(NAME verification_feng2004_array_mock_${scheduler}
           COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/feng2004/test_array_mock.py --ccdm $<TARGET_FILE:ccdm>
                   --scheduler ${scheduler} --work ${CMAKE_CURRENT_BINARY_DIR}/feng2004_array_mock_${scheduler}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(verification_feng2004_array_mock_${scheduler} PROPERTIES LABELS verification TIMEOUT 180
                       ENVIRONMENT "${CCDM_TEST_ENV}")
endforeach()

# The stored settled packing (cases/feng2004/feng2004-settled.csv) starts a full-bed case through
# tools/feng2004_matrix.py --packing (40 steps of the 25 000-particle bed, 1 rank).
add_test(NAME verification_feng2004_stored_packing
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/feng2004/test_stored_packing.py --ccdm $<TARGET_FILE:ccdm>
                 --launcher "${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} {ranks} --oversubscribe --bind-to none"
                 --work ${CMAKE_CURRENT_BINARY_DIR}/feng2004_stored_packing
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(verification_feng2004_stored_packing PROPERTIES LABELS verification TIMEOUT 300
                     ENVIRONMENT "${CCDM_TEST_ENV}")

# tools/fluidization_curve.py on a small Feng & Yu mixture under both Di Felice readings
# (tests/feng2004/test_fluidization_curve.py): a plateau near the bed weight, and U_mf of the
# paper's reading 1.4-2.2 x that of the original one (two runs of ~30 s each).
add_test(NAME verification_fluidization_curve
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/feng2004/test_fluidization_curve.py --ccdm $<TARGET_FILE:ccdm>
                 --work ${CMAKE_CURRENT_BINARY_DIR}/fluidization_curve
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(verification_fluidization_curve PROPERTIES LABELS verification TIMEOUT 300
                     ENVIRONMENT "${CCDM_TEST_ENV}")
