#!/bin/bash
# PBS/Torque job script for one ccdm run; like slurm_run.sh it resumes from the newest
# checkpoint of its run folder, so resubmitting it continues the case.
#
#   qsub -l select=2:ncpus=32:mpiprocs=32 -l walltime=12:00:00 -v CASE=case.yaml,RUN=runs/x jobs/pbs_run.sh
#
#PBS -N ccdm
#PBS -j oe
set -euo pipefail
cd "${PBS_O_WORKDIR:-.}"
: "${CASE:?set CASE=path/to/case.yaml}" "${RUN:?set RUN=run folder}"
ccdm=${CCDM:-build/bin/ccdm}
restart=()
latest=$(ls "$RUN"/checkpoint_*.h5 2>/dev/null | sort -V | tail -n 1 || true)
if [ -n "$latest" ] && [ -f "$RUN/run.json" ] && ! grep -q '"status": "completed"' "$RUN/run.json"; then
  restart=(--restart "$latest")
fi
mpirun "$ccdm" run "$CASE" --out "$RUN" --quiet "${restart[@]}" ${CCDM_ARGS:-}
