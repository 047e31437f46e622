#!/bin/bash
# The Feng & Yu (2004) matrix as a Slurm array job (cases/feng2004/README.md): one job makes
# the shared settled packing, then one array task per case runs it from that packing, each
# into its own run folder under OUT (default runs/feng2004 in the submit directory).
#
# Submit from the repository root on the login node (the script submits itself twice):
#
#   jobs/feng2004_array.slurm [--out ROOT] [tools/feng2004_matrix.py options: --only PATTERN, --smoke, --set K=V]
#
#   -> job  feng2004-settle            (tools/feng2004_matrix.py --settle-only)
#   -> array feng2004[0-N] afterok:settle (tools/feng2004_matrix.py --task $SLURM_ARRAY_TASK_ID)
#
# Resources: the #SBATCH lines below, overridden by sbatch's own environment variables
# (SBATCH_PARTITION, SBATCH_ACCOUNT, SBATCH_TIMELIMIT, ...) or per job by
# FENG2004_SETTLE_SBATCH / FENG2004_CASE_SBATCH (extra sbatch options, e.g. "--ntasks=32").
# Each task runs ccdm with srun on all its tasks. CCDM=/path/to/ccdm picks the binary (default
# build/bin/ccdm), PYTHON the interpreter (python3 with PyYAML).
#
# Time limits and requeueing: Slurm sends SIGTERM 5 minutes before the limit (--signal
# below); ccdm writes a checkpoint and stops, the driver exits 3, and the task requeues itself
# (scontrol requeue) to continue from that checkpoint, at most FENG2004_MAX_REQUEUE times (20).
# A task that is requeued for any other reason (node failure, preemption; --requeue) also
# continues from the newest checkpoint of its run folder, and a completed run is skipped, so
# resubmitting the whole array is always safe. A task whose run failed numerically (ccdm exit
# 3) is not retried: see OUT/<case>/ccdm.log.
#
#SBATCH --job-name=feng2004
#SBATCH --ntasks=16
#SBATCH --time=24:00:00
#SBATCH --signal=TERM@300
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=feng2004-%A_%a.log
set -euo pipefail

if [ -z "${SLURM_JOB_ID:-}" ]; then
  # ---- submission (login node) ----
  repo=$(cd "$(dirname "$0")/.." && pwd)
  args=("$@")
  have_out=0
  for x in "${args[@]}"; do
    case "$x" in --out | --out=*) have_out=1 ;; esac
  done
  [ "$have_out" = 1 ] || args=(--out "$PWD/runs/feng2004" "${args[@]}")
  python=${PYTHON:-python3}
  n=$("$python" "$repo/tools/feng2004_matrix.py" --list "${args[@]}" | grep -c '^ *[0-9]') || true
  if [ "${n:-0}" -lt 1 ]; then
    echo "feng2004_array.slurm: no case selected" >&2
    exit 2
  fi
  export FENG2004_REPO=$repo
  # shellcheck disable=SC2086
  settle=$(sbatch --parsable --job-name=feng2004-settle --output=feng2004-settle-%j.log \
    --export=ALL,FENG2004_ROLE=settle ${FENG2004_SETTLE_SBATCH:-} "$0" "${args[@]}")
  settle=${settle%%;*}
  # shellcheck disable=SC2086
  array=$(sbatch --parsable --array=0-$((n - 1)) --dependency=afterok:"$settle" \
    --export=ALL,FENG2004_ROLE=case ${FENG2004_CASE_SBATCH:-} "$0" "${args[@]}")
  echo "feng2004_array.slurm: settle job $settle, array job ${array%%;*} with $n tasks (0-$((n - 1)))"
  echo "  status: $python $repo/tools/feng2004_matrix.py --status ${args[*]}"
  exit 0
fi

# ---- inside the job ----
repo=${FENG2004_REPO:-${SLURM_SUBMIT_DIR:-.}}
cd "${SLURM_SUBMIT_DIR:-.}"
export CCDM=${CCDM:-$repo/build/bin/ccdm}
python=${PYTHON:-python3}
ntasks=${SLURM_NTASKS:-1}
driver=("$python" "$repo/tools/feng2004_matrix.py" --launcher "srun" --ranks "$ntasks" --settle-ranks "$ntasks")
case "${FENG2004_ROLE:-}" in
  settle) what=(--settle-only) ;;
  case) what=(--task "${SLURM_ARRAY_TASK_ID:?not an array task}") ;;
  *)
    echo "feng2004_array.slurm: submit it with bash (not sbatch): jobs/feng2004_array.slurm [options]" >&2
    exit 2
    ;;
esac
echo "feng2004_array.slurm: job ${SLURM_JOB_ID} (${FENG2004_ROLE} ${SLURM_ARRAY_TASK_ID:-}) restart ${SLURM_RESTART_COUNT:-0} on $(hostname) $(date -u +%FT%TZ)"
rc=0
"${driver[@]}" "${what[@]}" "$@" || rc=$?
if [ "$rc" = 3 ]; then
  if [ "${SLURM_RESTART_COUNT:-0}" -lt "${FENG2004_MAX_REQUEUE:-20}" ]; then
    echo "feng2004_array.slurm: stopped with a checkpoint; requeueing job ${SLURM_JOB_ID}"
    scontrol requeue "${SLURM_JOB_ID}"
  else
    echo "feng2004_array.slurm: stopped with a checkpoint; FENG2004_MAX_REQUEUE reached: resubmit to continue"
  fi
fi
exit "$rc"
