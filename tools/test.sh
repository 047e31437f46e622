#!/usr/bin/env bash
# The README's test command: installs what is missing, builds, runs the test suite (CTest),
# leaving out tests labelled `long`.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
tools/build.sh
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
cd build
ctest --output-on-failure -LE long -j"$(nproc)" "$@"
