# DEM layer tests (serial; the kernels never call MPI). Reference data: tests/data/reference/.
set(dem_test_defs CCDM_DEM_TEST_DATA="${PROJECT_SOURCE_DIR}/tests/data")
foreach(t contact_laws contact_lanes neighbor_list insertion integrator)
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
# Settling of the paper's 25 000-particle mixture for 0.6 s without gas on 1, 2 and 4 ranks
# (tests/dem/test_dem_settling_25k.py: at rest, packing fraction, overlap, no particle lost,
# same bed across rank counts). About 12 core-minutes per run: label long, not in CI.
add_test(NAME dem_settling_25k
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/dem/test_dem_settling_25k.py --ccdm $<TARGET_FILE:ccdm>
                 --mpiexec ${MPIEXEC_EXECUTABLE} --ranks 1 2 4
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(dem_settling_25k PROPERTIES LABELS long TIMEOUT 14400 PROCESSORS 2 ENVIRONMENT "${CCDM_TEST_ENV}")
# The Verlet skin (contact.neighbor_skin) changes the cost, not the result: a large and a
# small skin on 1, 2 and 4 ranks against the default skin on 1 rank (tests/dem/test_neighbor_skin.py).
# Label verification only: under ASan its nine runs take ~3.5 min of the sanitizer stage, and
# every other run exercises the skin code there.
foreach(np 1 2 4)
  add_test(NAME dem_neighbor_skin_np${np}
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/dem/test_neighbor_skin.py --ccdm $<TARGET_FILE:ccdm>
                   --mpiexec ${MPIEXEC_EXECUTABLE} --ranks ${np}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(dem_neighbor_skin_np${np} PROPERTIES LABELS verification TIMEOUT 300 PROCESSORS ${np}
                       ENVIRONMENT "${CCDM_TEST_ENV}")
endforeach()
