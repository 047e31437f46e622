# Case layer: load_case defaults/overrides/enums/round trip, inspect_case, packing CSV.
ccdm_add_test(NAME case_load SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_case_load.cpp
              LIBS ccdm_case LABELS unit TIMEOUT 60)
target_compile_definitions(case_load PRIVATE CCDM_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
