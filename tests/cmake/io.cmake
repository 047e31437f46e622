# I/O layer tests: parallel snapshots + XDMF, checkpoint/restart (same and other rank counts),
# run-folder text files.
set(io_test_dir ${CMAKE_CURRENT_SOURCE_DIR})
ccdm_add_mpi_test(NAME io_snapshot SOURCES ${io_test_dir}/mpi/test_io_snapshot.cpp
                  LIBS ccdm_io ccdm_hdf5 fmt::fmt LABELS unit RANKS 1 2 4)
ccdm_add_mpi_test(NAME io_checkpoint SOURCES ${io_test_dir}/mpi/test_io_checkpoint.cpp
                  LIBS ccdm_io fmt::fmt LABELS unit RANKS 1 2 4)
ccdm_add_test(NAME io_run_files SOURCES ${io_test_dir}/unit/test_io_run_files.cpp
              LIBS ccdm_io LABELS unit)

# XDMF check: the files io_snapshot_np2 wrote are valid XML and name existing HDF5 paths
# with the right dimensions.
set_tests_properties(io_snapshot_np2 PROPERTIES FIXTURES_SETUP io_snapshot_files)
add_test(NAME io_xdmf_valid
         COMMAND /usr/bin/python3 ${io_test_dir}/check_xdmf.py
                 io_snapshot_np2/run/particles.xdmf io_snapshot_np2/run/fields.xdmf
                 io_snapshot_np2/run/particles_rebuilt.xdmf io_snapshot_np2/run/fields_rebuilt.xdmf
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(io_xdmf_valid PROPERTIES LABELS unit FIXTURES_REQUIRED io_snapshot_files TIMEOUT 60)

# Restart on another rank count: written on 4 ranks, read on 1 and 2.
add_executable(io_checkpoint_stage ${io_test_dir}/mpi/test_io_checkpoint_stage.cpp)
target_link_libraries(io_checkpoint_stage PRIVATE ccdm_io fmt::fmt ccdm_gtest_main)
add_test(NAME io_checkpoint_stage_write_np4
         COMMAND ${CCDM_MPIEXEC} ${CCDM_MPI_FLAGS} -np 4 $<TARGET_FILE:io_checkpoint_stage>
                 --gtest_filter=CheckpointStage.Write
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(io_checkpoint_stage_write_np4 PROPERTIES LABELS "unit;mpi" PROCESSORS 4 TIMEOUT 120
                     ENVIRONMENT "${CCDM_TEST_ENV}" FIXTURES_SETUP io_checkpoint_np4_file)
foreach(np 1 2)
  add_test(NAME io_checkpoint_stage_read_np${np}
           COMMAND ${CCDM_MPIEXEC} ${CCDM_MPI_FLAGS} -np ${np} $<TARGET_FILE:io_checkpoint_stage>
                   --gtest_filter=CheckpointStage.Read
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(io_checkpoint_stage_read_np${np} PROPERTIES LABELS "unit;mpi" PROCESSORS ${np} TIMEOUT 120
                       ENVIRONMENT "${CCDM_TEST_ENV}" FIXTURES_REQUIRED io_checkpoint_np4_file)
endforeach()

# tools/plot_run.py on a synthetic run folder in the SPEC layout.
add_test(NAME io_plot_run COMMAND /usr/bin/python3 ${io_test_dir}/test_plot_run.py
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(io_plot_run PROPERTIES LABELS unit TIMEOUT 240)
