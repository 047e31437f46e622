# Test registration helpers, then every tests/cmake/*.cmake (one file per layer/area).
#
#   ccdm_add_test(NAME <n> SOURCES <files> LIBS <libs> LABELS <labels> [TIMEOUT s])
#       one GoogleTest executable, run once.
#   ccdm_add_mpi_test(NAME <n> SOURCES <files> LIBS <libs> LABELS <labels> [RANKS 1 2 4])
#       one GoogleTest executable, run under mpirun at each rank count (<n>_np<k>);
#       the main() comes from tests/mpi_gtest_main.cpp (MPI_Init + PETSc-free).
#   ccdm_add_cli_test(NAME <n> COMMAND <args...> LABELS <labels> [RANKS k])
#       a command (typically $<TARGET_FILE:ccdm> ...) run as a test.
set(CCDM_MPIEXEC ${MPIEXEC_EXECUTABLE})
set(CCDM_MPI_FLAGS --oversubscribe --bind-to none)
set(CCDM_TEST_ENV "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1;OMPI_MCA_btl_vader_single_copy_mechanism=none")

add_library(ccdm_gtest_main STATIC ${CMAKE_CURRENT_SOURCE_DIR}/mpi_gtest_main.cpp)
target_link_libraries(ccdm_gtest_main PUBLIC GTest::gtest MPI::MPI_CXX ccdm_options)

function(ccdm_add_test)
  cmake_parse_arguments(T "" "NAME;TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} ccdm_gtest_main)
  add_test(NAME ${T_NAME} COMMAND ${T_NAME} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  set_tests_properties(${T_NAME} PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT}
                       ENVIRONMENT "${CCDM_TEST_ENV}")
endfunction()

function(ccdm_add_mpi_test)
  cmake_parse_arguments(T "" "NAME;TIMEOUT" "SOURCES;LIBS;LABELS;RANKS" ${ARGN})
  if(NOT T_RANKS)
    set(T_RANKS 1 2 4)
  endif()
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} ccdm_gtest_main)
  foreach(np ${T_RANKS})
    add_test(NAME ${T_NAME}_np${np}
             COMMAND ${CCDM_MPIEXEC} ${CCDM_MPI_FLAGS} -np ${np} $<TARGET_FILE:${T_NAME}>
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(${T_NAME}_np${np} PROPERTIES LABELS "${T_LABELS};mpi" TIMEOUT ${T_TIMEOUT}
                         PROCESSORS ${np} ENVIRONMENT "${CCDM_TEST_ENV}")
  endforeach()
endfunction()

function(ccdm_add_cli_test)
  cmake_parse_arguments(T "" "NAME;TIMEOUT;RANKS;WILL_FAIL_CODE" "COMMAND;LABELS" ${ARGN})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  if(T_RANKS)
    add_test(NAME ${T_NAME} COMMAND ${CCDM_MPIEXEC} ${CCDM_MPI_FLAGS} -np ${T_RANKS} ${T_COMMAND}
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(${T_NAME} PROPERTIES PROCESSORS ${T_RANKS})
  else()
    add_test(NAME ${T_NAME} COMMAND ${T_COMMAND} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  endif()
  set_tests_properties(${T_NAME} PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT}
                       ENVIRONMENT "${CCDM_TEST_ENV}")
endfunction()

file(GLOB ccdm_test_cmake_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmake/*.cmake)
foreach(f ${ccdm_test_cmake_files})
  include(${f})
endforeach()
