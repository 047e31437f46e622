#!/usr/bin/env bash
# The README's test command: installs what is missing, builds, runs the test suite (CTest),
# leaving out tests labelled `long`; then a second stage runs the unit and MPI tests (labels
# `unit`, `mpi`) again under AddressSanitizer + UndefinedBehaviorSanitizer in build-asan/
# (-DCCDM_SANITIZE=ON, -O1 -g; CCDM_ASAN_BUILD_DIR names its build folder). Measured on the
# 2-core VM (2026-12-16): the sanitizer build 18 min, its 106 tests 5 min.
# CCDM_SANITIZE_STAGE=0 skips the second stage. Extra arguments go to the first stage's ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
t0=$SECONDS
tools/build.sh
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
(cd build && ctest --output-on-failure -LE long -j"$(nproc)" "$@")
t1=$SECONDS
echo "test.sh: main stage (build + suite) $((t1 - t0)) s"
if [[ "${CCDM_SANITIZE_STAGE:-1}" == 1 ]]; then
  asan=${CCDM_ASAN_BUILD_DIR:-build-asan}
  # The libFuzzer target is already built with ASan + UBSan by the main stage: not again.
  cmake -S . -B "$asan" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" \
    -DCCDM_SANITIZE=ON -DCCDM_HAVE_LIBFUZZER=OFF >/dev/null
  cmake --build "$asan" -j"$(nproc)"
  t2=$SECONDS
  # Leak checking off: Open MPI and PETSc keep allocations until exit (known, not ours).
  # UBSan: stop at the first report, so that undefined behaviour fails the test.
  (cd "$asan" &&
    ASAN_OPTIONS=detect_leaks=0:abort_on_error=0:strict_string_checks=1 \
      UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 \
      ctest --output-on-failure -L 'unit|mpi' -LE long -j"$(nproc)")
  t3=$SECONDS
  echo "test.sh: sanitizer stage: build $((t2 - t1)) s, unit + mpi tests $((t3 - t2)) s"
fi
