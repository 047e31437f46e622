#!/usr/bin/env bash
# The README's main job: installs what is missing, builds the ccdm binary, runs the default
# case (a reduced Feng & Yu 2004 bed) on 2 ranks and turns its run folder into a page of plots.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build --target ccdm -j"$(nproc)"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
ranks=${CCDM_RANKS:-2}
out=runs/default-bed
rm -rf "$out"
mpirun --oversubscribe --bind-to none -np "$ranks" build/bin/ccdm run cases/feng2004/reduced.yaml --out "$out"
/usr/bin/python3 tools/plot_run.py "$out"
echo "run folder: $out (plots: $out/plots/index.html)"
