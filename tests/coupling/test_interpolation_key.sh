#!/bin/sh
# gas.interpolation (SPEC.md): each value is accepted, printed by `ccdm check`, recorded in
# run.json and runs a short coupled case (the fluidized verification bed, 1 rank, and
# trilinear also on 2 ranks); the two values give different fluid forces (the key takes
# effect); an invalid value is an input error (exit 2) naming the valid choices.
# usage: test_interpolation_key.sh CCDM CASE WORKDIR MPIEXEC
set -eu
CCDM=$1 CASE=$2 WORK=$3 MPIEXEC=$4
rm -rf "$WORK"
mkdir -p "$WORK"
PHASES='phases=[{name: settle, duration: 0.004, gas: off}, {name: fluidize, duration: 0.02, inlet_velocity: 1.5}]'
fail() { echo "FAIL: $*"; exit 1; }
for v in cell trilinear; do
  "$CCDM" check "$CASE" --set gas.interpolation=$v >"$WORK/check_$v.txt" || fail "check with $v"
  grep -q "^  interpolation: $v\$" "$WORK/check_$v.txt" || fail "ccdm check does not print interpolation: $v"
  "$CCDM" run "$CASE" --quiet --out "$WORK/run_$v" --set gas.interpolation=$v --set "$PHASES" \
    --set output.snapshot_every=0 --set output.timeseries_every=0.004 || fail "run with $v"
  grep -q 'interpolation: '$v'\\n' "$WORK/run_$v/run.json" || fail "run.json (resolved case) lacks interpolation: $v"
  grep -q '"status": *"completed"' "$WORK/run_$v/run.json" || fail "run with $v did not complete"
done
"$MPIEXEC" --oversubscribe -n 2 "$CCDM" run "$CASE" --quiet --out "$WORK/run_trilinear_2" \
  --set gas.interpolation=trilinear --set "$PHASES" --set output.snapshot_every=0 \
  --set output.timeseries_every=0.004 || fail "2-rank run with trilinear"
grep -q '"status": *"completed"' "$WORK/run_trilinear_2/run.json" || fail "2-rank trilinear run did not complete"
# the last rows' fluid force must differ between the options (same particles until the gas starts)
a=$(tail -n 1 "$WORK/run_cell/timeseries.csv")
b=$(tail -n 1 "$WORK/run_trilinear/timeseries.csv")
[ "$a" != "$b" ] || fail "cell and trilinear give identical timeseries rows: the key has no effect"
set +e
"$CCDM" check "$CASE" --set gas.interpolation=linear >"$WORK/bad.txt" 2>&1
rc=$?
set -e
[ $rc -eq 2 ] || fail "invalid gas.interpolation exits $rc, expected 2"
grep -q "valid choices are: cell, trilinear" "$WORK/bad.txt" || fail "no list of valid choices: $(cat "$WORK/bad.txt")"
echo "gas.interpolation: cell and trilinear run, differ, and invalid values are rejected"
