#!/usr/bin/python3
"""packing_from_snapshot.py: write a particles snapshot of a run as a packing CSV for
`insertion: {method: file, file: ...}` (SPEC.md: species,x,y,z,vx,vy,vz,wx,wy,wz; species by
name), particles in id order.

    tools/packing_from_snapshot.py RUN_FOLDER [--snapshot particles_NNNNNN.h5] [--out FILE]
                                   [--positions-only] [--digits N]

Default: the run's newest particles_*.h5, written to RUN_FOLDER/packing.csv with positions,
velocities and angular velocities to 17 significant digits (the same doubles read back).
--positions-only writes species,x,y,z (a settled bed: the velocities left are noise) and
--digits N rounds to N significant digits (10: 0.3 nm in a 0.26 m bed), for a packing to
store (cases/feng2004/feng2004-settled.csv). The species names come from the case stored in
RUN_FOLDER/run.json. A packing has no contact history (a checkpoint has): a run started from
it rebuilds its contacts with zero tangential springs.
"""
import argparse
import glob
import json
import os
import sys

import h5py
import numpy as np
import yaml


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run")
    ap.add_argument("--snapshot", default=None)
    ap.add_argument("--out", default=None)
    ap.add_argument("--positions-only", action="store_true")
    ap.add_argument("--digits", type=int, default=17)
    a = ap.parse_args()
    snaps = sorted(glob.glob(os.path.join(a.run, "particles_*.h5")))
    snap = os.path.join(a.run, a.snapshot) if a.snapshot else (snaps[-1] if snaps else None)
    if not snap or not os.path.isfile(snap):
        sys.exit(f"packing_from_snapshot: no particles snapshot in {a.run}")
    with open(os.path.join(a.run, "run.json")) as f:
        case = yaml.safe_load(json.load(f)["case"])
    names = [s["name"] for s in case["species"]]
    with h5py.File(snap, "r") as h:
        order = np.argsort(np.array(h["id"]))
        sp = np.array(h["species"])[order]
        x = np.array(h["position"])[order]
        v = np.array(h["velocity"])[order]
        w = np.array(h["angular_velocity"])[order]
        t = float(h.attrs["time"])
    out = a.out or os.path.join(a.run, "packing.csv")
    fmt = "%%.%dg" % a.digits
    with open(out, "w") as f:
        f.write("species,x,y,z\n" if a.positions_only else "species,x,y,z,vx,vy,vz,wx,wy,wz\n")
        for i in range(len(sp)):
            vals = x[i] if a.positions_only else (*x[i], *v[i], *w[i])
            f.write(names[int(sp[i])] + "," + ",".join(fmt % float(q) for q in vals) + "\n")
    print(f"packing_from_snapshot: {len(sp)} particles of {snap} (t = {t:.6g} s) -> {out}")


if __name__ == "__main__":
    main()
