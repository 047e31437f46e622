# Robustness and restart tests through the real `ccdm` binary (tests/stability/test_*.py on the
# small cases in tests/data/stability/). Labels: `verification` for restart exactness and
# determinism, `stability` for the stress tests; `long` for those left out of CI (reason given).
set(CCDM_STAB_PY /usr/bin/python3)
set(CCDM_STAB_DIR ${CMAKE_SOURCE_DIR}/tests/stability)

function(ccdm_add_stability_test)
  cmake_parse_arguments(T "" "NAME;SCRIPT;TIMEOUT;PROCESSORS" "ARGS;LABELS" ${ARGN})
  add_test(NAME stability_${T_NAME}
           COMMAND ${CCDM_STAB_PY} ${CCDM_STAB_DIR}/${T_SCRIPT} --ccdm $<TARGET_FILE:ccdm>
                   --mpiexec ${MPIEXEC_EXECUTABLE} ${T_ARGS}
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(stability_${T_NAME} PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT}
                       PROCESSORS ${T_PROCESSORS} ENVIRONMENT "${CCDM_TEST_ENV}")
endfunction()

# 1. Restart exactness, DEM only: checkpoint at step 6000 of 12000, restart in a fresh folder.
ccdm_add_stability_test(NAME restart_dem_np1 SCRIPT test_restart.py LABELS verification
                        TIMEOUT 120 PROCESSORS 1 ARGS --ranks 1 --ckpt-time 0.015)
ccdm_add_stability_test(NAME restart_dem_np2 SCRIPT test_restart.py LABELS verification
                        TIMEOUT 120 PROCESSORS 2 ARGS --ranks 2 --ckpt-time 0.015)
# Restart exactness with gas (checkpoint 400 steps into the fluidization, 400 more steps);
# the gas state holds the current voidage, which the cell velocities are computed with.
ccdm_add_stability_test(NAME restart_gas_np1 SCRIPT test_restart.py LABELS verification
                        TIMEOUT 180 PROCESSORS 1 ARGS --ranks 1 --case gas_small.yaml --ckpt-time 0.021)
ccdm_add_stability_test(NAME restart_gas_np2 SCRIPT test_restart.py LABELS verification
                        TIMEOUT 180 PROCESSORS 2 ARGS --ranks 2 --case gas_small.yaml --ckpt-time 0.021)
# Checkpoint on 2 ranks, restart on 1: 400 steps of continuation, positions within 1e-9 d.
ccdm_add_stability_test(NAME restart_dem_np2_to_np1 SCRIPT test_restart.py LABELS verification
                        TIMEOUT 120 PROCESSORS 2
                        ARGS --ranks 2 --restart-ranks 1 --ckpt-time 0.0145 --set phases.0.duration=0.0155 --tol 1e-9)
# The gas state read on another rank count: a 1-rank checkpoint in the fluidization continued on
# 2 and 4 ranks (the fields read for the reading partition, then moved to the rebalanced one).
foreach(np 2 4)
  ccdm_add_stability_test(NAME restart_gas_np1_to_np${np} SCRIPT test_restart.py LABELS verification
                          TIMEOUT 180 PROCESSORS ${np}
                          ARGS --ranks 1 --restart-ranks ${np} --case gas_small.yaml --ckpt-time 0.021 --tol 1e-9)
endforeach()

# 2. Determinism: the same case twice on the same rank count, every snapshot bit-identical.
ccdm_add_stability_test(NAME determinism_dem_np1 SCRIPT test_determinism.py LABELS verification
                        TIMEOUT 120 PROCESSORS 1 ARGS --ranks 1 --set phases.0.duration=0.015)
ccdm_add_stability_test(NAME determinism_dem_np2 SCRIPT test_determinism.py LABELS verification
                        TIMEOUT 120 PROCESSORS 2 ARGS --ranks 2 --set phases.0.duration=0.015)
ccdm_add_stability_test(NAME determinism_gas_np1 SCRIPT test_determinism.py LABELS verification
                        TIMEOUT 180 PROCESSORS 1 ARGS --ranks 1 --case gas_small.yaml)
ccdm_add_stability_test(NAME determinism_gas_np2 SCRIPT test_determinism.py LABELS verification
                        TIMEOUT 180 PROCESSORS 2 ARGS --ranks 2 --case gas_small.yaml)

# 3. SIGTERM after the first rows: exit 1, checkpoint named and readable, restart completes.
ccdm_add_stability_test(NAME sigterm_np1 SCRIPT test_sigterm.py LABELS stability
                        TIMEOUT 120 PROCESSORS 1 ARGS --ranks 1)
ccdm_add_stability_test(NAME sigterm_np2 SCRIPT test_sigterm.py LABELS stability
                        TIMEOUT 180 PROCESSORS 2 ARGS --ranks 2)

# 4. SIGKILL at random moments of a run checkpointing every 50 steps (4 tries, fixed seed).
ccdm_add_stability_test(NAME sigkill_ckpt_np2 SCRIPT test_sigkill.py LABELS stability
                        TIMEOUT 240 PROCESSORS 2 ARGS --ranks 2 --tries 4 --no-snapshots)
# The same with a snapshot every 50 steps too (a snapshot cut short by a kill is left out of
# the XDMF series on restart and rewritten).
ccdm_add_stability_test(NAME sigkill_snapshots_np2 SCRIPT test_sigkill.py LABELS stability
                        TIMEOUT 240 PROCESSORS 2 ARGS --ranks 2 --tries 4)

# 5. NaN injected at step 255 (caught at 260; last good state 200) on 1, 2, 4 ranks.
foreach(np 1 2 4)
  ccdm_add_stability_test(NAME nan_injection_np${np} SCRIPT test_nan_injection.py LABELS stability
                          TIMEOUT 120 PROCESSORS ${np} ARGS --ranks ${np} --inject 255)
endforeach()

# 6. time.dt = 1.5 x the Hertz collision time stops (exit 3) within 2000 steps; t_c/20 is bounded.
ccdm_add_stability_test(NAME dt_too_large SCRIPT test_dt_too_large.py LABELS stability
                        TIMEOUT 120 PROCESSORS 1 ARGS --factor 1.5 --max-steps 2000)

# 7. Unwritable run folder (file in the way, /proc): exit 1 naming the folder, no crash.
ccdm_add_stability_test(NAME unwritable_out_np1 SCRIPT test_unwritable_out.py LABELS stability
                        TIMEOUT 120 PROCESSORS 1 ARGS --ranks 1)
ccdm_add_stability_test(NAME unwritable_out_np2 SCRIPT test_unwritable_out.py LABELS stability
                        TIMEOUT 120 PROCESSORS 2 ARGS --ranks 2)

# 8. Inlet 10 x U_mf (Wen & Yu) on a small bed in a 15 mm tall box: no particle escapes.
ccdm_add_stability_test(NAME inlet_10umf SCRIPT test_inlet_fast.py LABELS stability
                        TIMEOUT 180 PROCESSORS 1 ARGS --ranks 1 --factor 10)

# 9. Size ratio 10 settling; initially overlapping particles from an insertion file.
ccdm_add_stability_test(NAME extreme_geometry SCRIPT test_extreme_geometry.py LABELS stability
                        TIMEOUT 120 PROCESSORS 1 ARGS --ranks 1)

# 4b. The same crash made deterministic: a snapshot after the checkpoint cut to 100 bytes.
ccdm_add_stability_test(NAME broken_snapshot_restart SCRIPT test_broken_snapshot.py LABELS stability
                        TIMEOUT 120 PROCESSORS 1 ARGS)

# 3b. SIGTERM to one rank process only (the driver reduces the stop flag over all ranks).
ccdm_add_stability_test(NAME sigterm_one_rank_np2 SCRIPT test_sigterm.py LABELS stability
                        TIMEOUT 180 PROCESSORS 2 ARGS --ranks 2 --target one-rank)

# 10. DEM step sweep 1/50 .. 1.5 x t_c on beads that collide at once: up to t_c/5 bounded
#     overlap and energy; from t_c/2 exit 3 at the first health check naming the step, the
#     particle and a safe step, which then runs.
ccdm_add_stability_test(NAME dt_sweep_np1 SCRIPT test_dt_sweep.py LABELS stability
                        TIMEOUT 120 PROCESSORS 1 ARGS --ranks 1)
ccdm_add_stability_test(NAME dt_sweep_np2 SCRIPT test_dt_sweep.py LABELS stability
                        TIMEOUT 180 PROCESSORS 2 ARGS --ranks 2)

# 11. Disk full (test-only RLIMIT_FSIZE hook): a checkpoint or timeseries.csv write fails ->
#     exit 1 naming the file, partial file removed, earlier outputs intact, restart continues.
ccdm_add_stability_test(NAME disk_full_np2 SCRIPT test_disk_full.py LABELS stability
                        TIMEOUT 240 PROCESSORS 2 ARGS --ranks 2)

# 12. One rank failing alone (test-only hook) -> MPI_Abort: the job ends, nonzero, no hang.
ccdm_add_stability_test(NAME rank_failure_np2 SCRIPT test_rank_failure.py LABELS stability
                        TIMEOUT 240 PROCESSORS 2 ARGS --ranks 2 --timeout 60)
ccdm_add_stability_test(NAME rank_failure_np4 SCRIPT test_rank_failure.py LABELS stability
                        TIMEOUT 300 PROCESSORS 4 ARGS --ranks 4 --timeout 90)

# 13. Gas pressure solve that cannot converge (one CG iteration): exit 3 naming the KSP reason,
#     the residual and the cell (i, j, k); last good state checkpointed.
ccdm_add_stability_test(NAME gas_failure_np2 SCRIPT test_gas_failure.py LABELS stability
                        TIMEOUT 180 PROCESSORS 2 ARGS --ranks 2)

# 14. Extreme voidage with gas: packed corner (eps 0.41), beads exactly on cell faces / rank
#     boundaries, a lone bead, empty cells; and a dense corner at eps 0.313 (2471 half-size
#     rock-salt particles); 1, 2 and 4 ranks give the same initial voidage.
ccdm_add_stability_test(NAME extreme_voidage SCRIPT test_extreme_voidage.py LABELS stability
                        TIMEOUT 600 PROCESSORS 4 ARGS --ranks 1 2 4)
