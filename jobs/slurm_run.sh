#!/bin/bash
# Slurm job script for one ccdm run; resumes from the newest checkpoint of its run folder, so
# the same script can be resubmitted (or chained with --dependency=afterany) until the case
# is done. Slurm sends SIGTERM at the time limit; with --signal below it comes 5 minutes
# early, ccdm writes a checkpoint and exits 1, and the next submission continues from it.
#
#   sbatch --nodes=2 --ntasks-per-node=32 --time=12:00:00 jobs/slurm_run.sh CASE.yaml RUN_DIR [ccdm options]
#
#SBATCH --job-name=ccdm
#SBATCH --signal=TERM@300
#SBATCH --output=%x-%j.log
set -euo pipefail
case_file=${1:?usage: slurm_run.sh CASE.yaml RUN_DIR [ccdm options]}
run_dir=${2:?usage: slurm_run.sh CASE.yaml RUN_DIR [ccdm options]}
shift 2
ccdm=${CCDM:-$(dirname "$0")/../build/bin/ccdm}
restart=()
latest=$(ls "$run_dir"/checkpoint_*.h5 2>/dev/null | sort -V | tail -n 1 || true)
if [ -n "$latest" ] && [ -f "$run_dir/run.json" ] && ! grep -q '"status": "completed"' "$run_dir/run.json"; then
  restart=(--restart "$latest")
fi
srun "$ccdm" run "$case_file" --out "$run_dir" --quiet "${restart[@]}" "$@"
