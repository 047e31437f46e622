# The `ccdm` command line: version, check report, misuse exit codes, run writes nothing for an
# invalid case, single message under mpirun (the driver spawns the real binary).
add_executable(app_cli ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_app_cli.cpp)
target_link_libraries(app_cli PRIVATE GTest::gtest_main ccdm_options)
target_compile_definitions(app_cli PRIVATE CCDM_EXE="$<TARGET_FILE:ccdm>" CCDM_MPIEXEC="${CCDM_MPIEXEC}"
                                           CCDM_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
add_dependencies(app_cli ccdm)
add_test(NAME app_cli COMMAND app_cli WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(app_cli PROPERTIES LABELS unit TIMEOUT 120 ENVIRONMENT "${CCDM_TEST_ENV}")

# `ccdm check` on every case file under cases/ (globbed at configure time; new files re-glob).
file(GLOB_RECURSE ccdm_case_files CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/cases/*.yaml)
foreach(case_file ${ccdm_case_files})
  file(RELATIVE_PATH rel ${PROJECT_SOURCE_DIR}/cases ${case_file})
  string(REGEX REPLACE "\\.yaml$" "" rel "${rel}")
  string(REGEX REPLACE "[^A-Za-z0-9_.-]" "_" test_name "${rel}")
  ccdm_add_cli_test(NAME app_check_${test_name} COMMAND $<TARGET_FILE:ccdm> check ${case_file}
                    LABELS unit TIMEOUT 60)
endforeach()
