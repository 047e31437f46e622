# DEM layer tests (serial; the kernels never call MPI). Reference data: tests/data/reference/.
set(dem_test_defs CCDM_DEM_TEST_DATA="${PROJECT_SOURCE_DIR}/tests/data")
foreach(t contact_laws neighbor_list insertion integrator)
  if(EXISTS ${PROJECT_SOURCE_DIR}/tests/unit/test_dem_${t}.cpp)
    ccdm_add_test(NAME dem_${t} SOURCES ${PROJECT_SOURCE_DIR}/tests/unit/test_dem_${t}.cpp
                  LIBS ccdm_dem nlohmann_json::nlohmann_json LABELS unit TIMEOUT 120)
    target_compile_definitions(dem_${t} PRIVATE ${dem_test_defs})
  endif()
endforeach()
foreach(t restitution friction momentum)
  if(EXISTS ${PROJECT_SOURCE_DIR}/tests/verification/test_dem_${t}.cpp)
    ccdm_add_test(NAME dem_${t} SOURCES ${PROJECT_SOURCE_DIR}/tests/verification/test_dem_${t}.cpp
                  LIBS ccdm_dem nlohmann_json::nlohmann_json LABELS verification TIMEOUT 120)
    target_compile_definitions(dem_${t} PRIVATE ${dem_test_defs})
  endif()
endforeach()
# Benchmark of a 25 000-particle settling bed (minutes; label long, not in CI).
ccdm_add_test(NAME dem_bench_settling SOURCES ${PROJECT_SOURCE_DIR}/tests/verification/test_dem_bench_settling.cpp
              LIBS ccdm_dem nlohmann_json::nlohmann_json LABELS long TIMEOUT 3600)
target_compile_definitions(dem_bench_settling PRIVATE ${dem_test_defs})
