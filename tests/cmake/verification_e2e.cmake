# End-to-end verification of the coupled solver through the real `ccdm` binary
# (tests/verification/test_e2e_coupled.py; cases/verification/README.md says what each test
# verifies, the analytic value and the tolerance). Each test runs one or more short cases.
set(CCDM_E2E_SCRIPT ${CMAKE_SOURCE_DIR}/tests/verification/test_e2e_coupled.py)

function(ccdm_add_e2e_test what)
  cmake_parse_arguments(T "" "TIMEOUT;PROCESSORS" "LABELS" ${ARGN})
  if(NOT T_PROCESSORS)
    set(T_PROCESSORS 1)
  endif()
  if(NOT T_LABELS)
    set(T_LABELS verification)
  endif()
  add_test(NAME verification_${what}
           COMMAND /usr/bin/python3 ${CCDM_E2E_SCRIPT} --ccdm $<TARGET_FILE:ccdm> --mpiexec ${MPIEXEC_EXECUTABLE}
                   --test ${what} --work ${CMAKE_CURRENT_BINARY_DIR}/e2e/${what}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(verification_${what} PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT}
                       PROCESSORS ${T_PROCESSORS} ENVIRONMENT "${CCDM_TEST_ENV}")
endfunction()

# 1. terminal velocity, 1 and 2 mm, Di Felice and Schiller-Naumann (4 single-particle runs)
ccdm_add_e2e_test(terminal TIMEOUT 120)
# 2. packed bed below U_mf, every drag law (one 700-particle run each)
foreach(law di_felice_original di_felice_feng2004 ergun_wen_yu koch_hill beetstra)
  ccdm_add_e2e_test(packed_${law} TIMEOUT 150)
endforeach()
# 3. fluidized bed well above U_mf carries its buoyant weight (one 600-particle run)
ccdm_add_e2e_test(fluidized TIMEOUT 200)
# 4. formulations A, A-surface, B: packed bed (3 runs)
ccdm_add_e2e_test(formulations TIMEOUT 300)
# 4b. the fluidized bed under model A: the checks of 3
ccdm_add_e2e_test(fluidized_A TIMEOUT 300)
# 5. parallel consistency: the packed bed on 1, 2 and 4 ranks
ccdm_add_e2e_test(parallel TIMEOUT 300 PROCESSORS 4)
# 6. reduced Feng & Yu bed, shortened: Lacey index, pressure drop and species heights vs the
#    stored reference (tests/data/reference/e2e_feng_reduced_short.json)
ccdm_add_e2e_test(feng_regression TIMEOUT 300)
