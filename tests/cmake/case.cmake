# Case layer: load_case defaults/overrides/enums/round trip, inspect_case, packing CSV.
ccdm_add_test(NAME case_load SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_case_load.cpp
              LIBS ccdm_case LABELS unit TIMEOUT 60)
target_compile_definitions(case_load PRIVATE CCDM_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")

# The error table: every tests/data/bad_cases/*.yaml (and bad --set arguments) through the real
# `ccdm check` binary. Its own main (no MPI in the driver: it spawns ccdm, which inits MPI).
add_executable(case_bad_inputs ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_case_bad_inputs.cpp)
target_link_libraries(case_bad_inputs PRIVATE GTest::gtest_main ccdm_options)
target_compile_definitions(case_bad_inputs PRIVATE CCDM_EXE="$<TARGET_FILE:ccdm>"
                                                   CCDM_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
add_dependencies(case_bad_inputs ccdm)
add_test(NAME case_bad_inputs COMMAND case_bad_inputs WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(case_bad_inputs PROPERTIES LABELS unit TIMEOUT 120 ENVIRONMENT "${CCDM_TEST_ENV}")
