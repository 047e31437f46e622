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

# libFuzzer target for load_case, built only when clang++ and its libFuzzer runtime are found
# (Debian: clang, libclang-rt-14-dev); runs for 20 s from the valid and malformed cases.
find_program(CCDM_CLANGXX NAMES clang++ clang++-14)
if(CCDM_CLANGXX AND NOT DEFINED CCDM_HAVE_LIBFUZZER)
  set(probe_dir ${CMAKE_CURRENT_BINARY_DIR}/libfuzzer_probe)
  file(WRITE ${probe_dir}/probe.cpp
       "#include <cstddef>\n#include <cstdint>\nextern \"C\" int LLVMFuzzerTestOneInput(const uint8_t*, size_t) { return 0; }\n")
  execute_process(COMMAND ${CCDM_CLANGXX} -fsanitize=fuzzer ${probe_dir}/probe.cpp -o ${probe_dir}/probe
                  RESULT_VARIABLE probe_rc OUTPUT_QUIET ERROR_QUIET)
  if(probe_rc EQUAL 0)
    set(CCDM_HAVE_LIBFUZZER ON CACHE BOOL "clang++ can build libFuzzer targets")
  else()
    set(CCDM_HAVE_LIBFUZZER OFF CACHE BOOL "clang++ can build libFuzzer targets")
  endif()
endif()
if(CCDM_HAVE_LIBFUZZER)
  get_target_property(case_sources ccdm_case SOURCES)
  set(fuzz_sources ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_case_fuzz_load.cpp)
  foreach(s ${case_sources})
    list(APPEND fuzz_sources ${PROJECT_SOURCE_DIR}/src/case/${s})
  endforeach()
  set(fuzz_exe ${CMAKE_CURRENT_BINARY_DIR}/case_fuzz_load)
  add_custom_command(OUTPUT ${fuzz_exe}
                     COMMAND ${CCDM_CLANGXX} -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined
                             -I${PROJECT_SOURCE_DIR}/include ${fuzz_sources} -lyaml-cpp -lfmt -o ${fuzz_exe}
                     DEPENDS ${fuzz_sources} COMMENT "Building the libFuzzer target case_fuzz_load (clang++)" VERBATIM)
  add_custom_target(case_fuzz_load_build ALL DEPENDS ${fuzz_exe})
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/case_fuzz_corpus)
  add_test(NAME case_fuzz_load
           COMMAND ${fuzz_exe} -max_total_time=20 -timeout=10 -rss_limit_mb=2048 -print_final_stats=1
                   ${CMAKE_CURRENT_BINARY_DIR}/case_fuzz_corpus ${CMAKE_CURRENT_SOURCE_DIR}/data/cases
                   ${CMAKE_CURRENT_SOURCE_DIR}/data/bad_cases
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(case_fuzz_load PROPERTIES LABELS unit TIMEOUT 90)
endif()
