#!/usr/bin/python3
"""The Verlet skin (case key contact.neighbor_skin) changes the cost, never the physics.

The bed of tests/parallel/rebalance_bed.yaml (1200 beads of 1 mm falling onto the floor of
a 20 x 5 x 45 mm box, impacts at ~1.3 m/s from t ~ 0.03 s) runs for 0.045 s:
  * reference: 1 rank, the default skin (0.2 d = 0.2 mm);
  * --ranks N with a large skin (0.8 mm: ghosts and bins must grow with it) and with a
    small one (0.05 mm: rebuilds every few steps).
Every pair in contact is in every list, so the forces are the same up to the order of the
sums; the runs must agree in every timeseries row (kinetic energy, mean height, largest
overlap) to round-off grown by the collisions (measured 2026-12-16 on 1, 2 and 4 ranks:
KE 2.6e-6, height 6.9e-9, overlap 3.5e-6 relative; asserted 1e-4, 1e-7, 1e-4: a pair the
list misses, or ghosts too thin for the skin, gives deep overlaps and O(1) changes at the
first impacts). The rebuild count must fall with the skin (the point of a larger skin):
run.json neighbor_rebuilds with 0.8 mm below half that with 0.2 mm, with 0.05 mm above
twice; and run.json's resolved case carries the skin.
"""
import csv
import json
import os
import sys

import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "stability"))
import stability_common as sc  # noqa: E402

CASE = os.path.join(HERE, "..", "parallel", "rebalance_bed.yaml")
SETS = ["parallel.rebalance_threshold=0", "phases.0.duration=0.045", "output.snapshot_every=0"]
TOL = {"kinetic_energy": 1e-4, "mean_z_beads": 1e-7, "max_overlap_ratio": 1e-4}


def extra(p):
    p.add_argument("--ranks", type=int, default=1)


def run(args, tag, ranks, skin):
    out = os.path.join(args.workdir, tag)
    sets = SETS + ([f"contact.neighbor_skin={skin}"] if skin else [])
    rc, text, _ = sc.run(args, CASE, out, ranks=ranks, sets=sets, timeout=600)
    sc.require(rc == 0, f"{tag}: ccdm run exits 0", text)
    with open(os.path.join(out, "run.json")) as f:
        info = json.load(f)
    info["case"] = yaml.safe_load(info["case"])  # the resolved case, as YAML text
    with open(os.path.join(out, "timeseries.csv")) as f:
        rows = list(csv.DictReader(f))
    return info, rows


def rel(a, b):
    a, b = float(a), float(b)
    return abs(a - b) / abs(a) if a != 0 else abs(b)


def main():
    args = sc.parse_args(extra)
    n = args.ranks
    ref_info, ref = run(args, "ref_np1_default", 1, None)
    skin_ref = float(ref_info["case"]["contact"]["neighbor_skin"])  # PyYAML reads 5e-05 as text
    sc.check(abs(skin_ref - 0.2e-3) < 1e-15, f"default skin in the resolved case: {skin_ref} m = 0.2 d")
    for skin in (0.8e-3, 0.05e-3):
        tag = f"np{n}_skin{skin * 1e3:g}mm"
        info, rows = run(args, tag, n, skin)
        sc.check(abs(float(info["case"]["contact"]["neighbor_skin"]) - skin) < 1e-15, f"{tag}: the resolved case has the skin")
        sc.require(len(rows) == len(ref), f"{tag}: {len(rows)} timeseries rows, as the reference ({len(ref)})")
        for k, tol in TOL.items():
            dev = max(rel(a[k], b[k]) for a, b in zip(ref, rows))
            sc.check(dev < tol, f"{tag}: {k} equals the reference in every row (largest relative difference "
                                f"{dev:.2e} < {tol:g})")
        r, r0 = info["neighbor_rebuilds"], ref_info["neighbor_rebuilds"]
        if skin > skin_ref:
            sc.check(2 * r < r0, f"{tag}: {r} neighbour rebuilds, fewer than half the reference's {r0}")
        else:
            sc.check(r > 2 * r0, f"{tag}: {r} neighbour rebuilds, more than twice the reference's {r0}")
    sc.finish(args)


if __name__ == "__main__":
    main()
