#!/usr/bin/python3
"""The stored Feng settled packing (cases/feng2004/feng2004-settled.csv) starts a full matrix
case: tools/feng2004_matrix.py --packing runs feng2004-B-1.3 with both phases cut to 20 steps,
the inlet closed (1 rank). Checks: the run completes; 25 000 particles (22 223 flotsam, 2 777 jetsam); the
first snapshot (t = 0) holds the packing's positions (to the 10 digits stored); the bed is
settled: largest overlap of the first row < 1 % of the smaller diameter and, 40 steps later,
every particle has moved less than 1 % of the smaller diameter (10 µm; the gas is still, and
the bed, started without its tangential contact history, compacts by up to about 1 µm:
2026-12-16, median 0.08 µm; a packing that was not settled falls by millimetres)."""
import argparse
import csv
import glob
import json
import os
import subprocess
import sys

import h5py
import numpy as np

ap = argparse.ArgumentParser()
ap.add_argument("--ccdm", required=True)
ap.add_argument("--launcher", required=True)
ap.add_argument("--work", required=True)
a = ap.parse_args()
root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
packing = os.path.join(root, "cases", "feng2004", "feng2004-settled.csv")
fails = []


def check(ok, what):
    print(("ok: " if ok else "FAIL: ") + what, flush=True)
    if not ok:
        fails.append(what)


if os.path.isdir(a.work):
    subprocess.run(["rm", "-rf", a.work], check=True)
cmd = [sys.executable, os.path.join(root, "tools", "feng2004_matrix.py"), "--packing", packing, "--only",
       "feng2004-B-1.3", "--ranks", "1", "--ccdm", a.ccdm, "--launcher", a.launcher, "--out", a.work,
       "--set", "phases.0.duration=5.0e-5", "--set", "phases.0.inlet_velocity=0", "--set", "phases.1.duration=5.0e-5",
       "--set", "output.snapshot_every=5.0e-5", "--set", "output.timeseries_every=2.5e-6"]
r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
print(r.stdout[-2000:], r.stderr[-2000:])
check(r.returncode == 0, f"feng2004_matrix.py --packing exits 0 ({r.returncode})")
run = os.path.join(a.work, "feng2004-B-1.3")
rj = json.load(open(os.path.join(run, "run.json")))
check(rj["status"] == "completed" and rj["n_particles"] == 25000,
      f"run completed with 25000 particles ({rj['status'][:80]}, {rj['n_particles']})")
rows = list(csv.DictReader(open(packing)))
xp = np.array([[float(q[k]) for k in "xyz"] for q in rows])
names = np.array([q["species"] for q in rows])
check((names == "flotsam").sum() == 22223 and (names == "jetsam").sum() == 2777,
      "the packing holds 22223 flotsam and 2777 jetsam")
snaps = sorted(glob.glob(os.path.join(run, "particles_*.h5")))
with h5py.File(snaps[0], "r") as h:
    o = np.argsort(np.array(h["id"]))
    x0 = np.array(h["position"])[o]
    t0 = float(h.attrs["time"])
with h5py.File(snaps[-1], "r") as h:
    o = np.argsort(np.array(h["id"]))
    x1 = np.array(h["position"])[o]
dx0 = float(np.max(np.abs(x0 - xp)))
check(t0 == 0.0 and dx0 < 1e-10, f"the first snapshot (t = {t0}) holds the packing (max |dx| {dx0:.2g} m)")
ts = list(csv.DictReader(open(os.path.join(run, "timeseries.csv"))))
mo = float(ts[0]["max_overlap_ratio"])
check(mo < 0.01, f"settled: largest overlap at t = 0 is {mo:.3%} of d (< 1 %)")
moved = float(np.max(np.linalg.norm(x1 - x0, axis=1)))
check(len(snaps) >= 2 and moved < 1e-5, f"settled: largest displacement over the run {moved:.3g} m (< 10 um)")
print("all checks passed" if not fails else f"{len(fails)} check(s) failed")
sys.exit(1 if fails else 0)
