# Coupling layer tests (all fast, label unit). Drag laws: one test per law (STYLE.md).
set(ccdm_coupling_test_defs CCDM_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
foreach(law di_felice ergun_wen_yu koch_hill beetstra schiller_naumann)
  ccdm_add_test(NAME coupling_drag_${law} SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_drag_${law}.cpp
                LIBS ccdm_coupling nlohmann_json::nlohmann_json LABELS unit TIMEOUT 60)
  target_compile_definitions(coupling_drag_${law} PRIVATE ${ccdm_coupling_test_defs})
endforeach()
foreach(what sphere_box voidage interpolation forces decomposition batch)
  ccdm_add_test(NAME coupling_${what} SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_coupling_${what}.cpp
                LIBS ccdm_coupling nlohmann_json::nlohmann_json LABELS unit TIMEOUT 60)
  target_compile_definitions(coupling_${what} PRIVATE ${ccdm_coupling_test_defs})
endforeach()
# gas.interpolation: cell and trilinear both run (1 rank; trilinear also on 2), differ, and a
# wrong value is an input error (tests/coupling/test_interpolation_key.sh).
if(TARGET ccdm)
  add_test(NAME coupling_interpolation_key
           COMMAND sh ${PROJECT_SOURCE_DIR}/tests/coupling/test_interpolation_key.sh $<TARGET_FILE:ccdm>
                   ${PROJECT_SOURCE_DIR}/cases/verification/fluidized_bed.yaml
                   ${CMAKE_CURRENT_BINARY_DIR}/coupling_interpolation_key ${MPIEXEC_EXECUTABLE})
  set_tests_properties(coupling_interpolation_key PROPERTIES LABELS unit TIMEOUT 120 PROCESSORS 2
                       ENVIRONMENT "${CCDM_TEST_ENV}")
endif()
# Deposit across ranks (real MPI): volume conservation with particles straddling rank and cell
# boundaries, and the same cell fields as one rank (tests/coupling/test_coupling_deposit_mpi.cpp).
if(TARGET ccdm_gas)
  ccdm_add_mpi_test(NAME coupling_deposit_mpi SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/coupling/test_coupling_deposit_mpi.cpp
                    LIBS ccdm_coupling ccdm_gas LABELS unit RANKS 1 2 4 TIMEOUT 120)
endif()
