#!/usr/bin/python3
"""Repartitioning during a run (case key `parallel`, run.json `load_balance`; issue 3 / 8).

The bed of rebalance_bed.yaml is inserted in the upper half of its box and falls to the
floor, so the partition made at insertion ends up with most particles on few ranks. On
--ranks N (1, 2 or 4) with `rebalance_measure: particles` (deterministic) this checks:
  * N > 1: at least one repartition happens (run.json load_balance.repartitions >= 1, one
    event per repartition), every event lowers the particle imbalance (max/mean particles
    per rank) and leaves it at or below the threshold, and the final imbalance is below the
    one that triggered the first repartition; N = 1: no check fires (nothing to balance) and none is reported.
  * the particle set is preserved: the last snapshot holds ids 0..1199 once each, all centres
    inside the box, n_particles = 1200 in every timeseries row;
  * the results stay valid after the repartitions: the run completes healthy (ccdm's own
    health check every 10 steps: no NaN, no escape, overlaps < 10 % d), the largest overlap
    of every timeseries row is below 5 % of d (the impacts at ~1.3 m/s on soft glass give
    ~2 %; a pair missed by the neighbour list or a lost contact history after a migration
    shows as a deep overlap), and the particles have come down: mean centre height below
    25 mm after 0.025 s (inserted between 20 and 45 mm, mean 32.5 mm; free fall alone takes
    12.5 mm off in 0.025 s at g = 40; a rank whose particles stopped moving keeps it up);
  * with --time-measure also a run with `rebalance_measure: time` (per-rank compute CPU
    seconds): completes with the particle set preserved and reports both imbalances for
    each event (their values are timings and are not asserted).
With --gas the bed is rebalance_gas_bed.yaml (the same bed falling through gas blown in at
0.2 m/s, 10 x 1 x 15 gas cells): the METIS weights are the particles plus a measured gas
cost per cell, so each event must lower the imbalance of those weights (to <= the
threshold) rather than of the particles alone; and the gas state must move with its cells:
the same run without repartitioning (threshold 0, same ranks) must give the same
pressure_drop, mean height and kinetic energy in every timeseries row, to round-off grown
over the run (measured 2026-12-16 on 2 ranks: 4e-6, 3e-9, 4e-8 relative; asserted 1e-4,
1e-6, 1e-5; a gas field left on the wrong cells changes the pressure drop at once by O(1)).
"""
import csv
import glob
import json
import os
import sys

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "stability"))
import stability_common as sc  # noqa: E402

CASE = os.path.join(HERE, "rebalance_bed.yaml")
GAS_CASE = os.path.join(HERE, "rebalance_gas_bed.yaml")
N, D, BOX = 1200, 0.001, np.array([0.02, 0.005, 0.045])
THRESHOLD = 1.2


def extra(p):
    p.add_argument("--ranks", type=int, default=2)
    p.add_argument("--time-measure", action="store_true")
    p.add_argument("--gas", action="store_true")


def check_run(args, out, n, measure, extra_sets=()):
    tag = f"{n} ranks, measure {measure}" + (", gas" if args.gas else "")
    sets = [f"parallel.rebalance_measure={measure}"] + list(extra_sets)
    rc, text, _ = sc.run(args, GAS_CASE if args.gas else CASE, out, ranks=n, sets=sets, timeout=600)
    sc.require(rc == 0, f"{tag}: ccdm run exits 0", text)
    rj = json.load(open(os.path.join(out, "run.json")))
    lb = rj["load_balance"]
    print(f"{tag}: load_balance = {json.dumps(lb)}", flush=True)
    sc.check(lb["repartitions"] == len(lb["events"]), f"{tag}: one event per repartition ({lb['repartitions']})")
    with h5py.File(sorted(glob.glob(os.path.join(out, "particles_*.h5")))[-1], "r") as h:
        ids = np.array(h["id"])
        x = np.array(h["position"])
    sc.check(len(ids) == N and np.array_equal(np.sort(ids), np.arange(N)),
             f"{tag}: the last snapshot holds ids 0..{N - 1} once each ({len(ids)} particles)")
    sc.check(bool(np.all((x >= 0) & (x <= BOX))), f"{tag}: every particle inside the box")
    with open(os.path.join(out, "timeseries.csv")) as f:
        rows = list(csv.DictReader(f))
    sc.check(all(int(r["n_particles"]) == N for r in rows), f"{tag}: n_particles = {N} in every timeseries row")
    mo = max(float(r["max_overlap_ratio"]) for r in rows)
    sc.check(mo < 0.05, f"{tag}: largest overlap over the run {mo:.3%} of d < 5 %")
    zm = float(np.mean(x[:, 2]))
    sc.check(zm < 0.025, f"{tag}: the particles have come down, mean centre height {zm * 1e3:.2f} mm < 25 mm")
    return lb


def series(out):
    with open(os.path.join(out, "timeseries.csv")) as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) if r[k] not in ("", "nan") else np.nan for r in rows])
            for k in ("pressure_drop", "mean_z_beads", "kinetic_energy")}


def check_gas(args, n, lb):
    if n == 1:
        sc.check(lb["checks"] == 0 and lb["repartitions"] == 0, "gas, 1 rank: no imbalance check and no repartition")
        return
    sc.check(lb["repartitions"] >= 1, f"gas, {n} ranks: the fallen bed is repartitioned ({lb['repartitions']} times)")
    for e in lb["events"]:
        sc.check(e["cell_cost"] > 0 and e["weighted_imbalance_after"] < e["weighted_imbalance_before"]
                 and e["weighted_imbalance_after"] <= THRESHOLD,
                 f"gas, {n} ranks, step {e['step']}: imbalance of the METIS weights (particles + {e['cell_cost']:.3g} "
                 f"per cell) {e['weighted_imbalance_before']:.3f} -> {e['weighted_imbalance_after']:.3f} <= {THRESHOLD}")
    off = os.path.join(args.workdir, f"np{n}_off")
    rc, text, _ = sc.run(args, GAS_CASE, off, ranks=n, sets=["parallel.rebalance_threshold=0"], timeout=600)
    sc.require(rc == 0, f"gas, {n} ranks, no repartitioning: ccdm run exits 0", text)
    a, b = series(os.path.join(args.workdir, f"np{n}_particles")), series(off)
    for k, tol in (("pressure_drop", 1e-4), ("mean_z_beads", 1e-6), ("kinetic_energy", 1e-5)):
        ok = len(a[k]) == len(b[k]) and np.array_equal(np.isnan(a[k]), np.isnan(b[k]))
        dev = float(np.nanmax(np.abs(a[k] - b[k])) / np.nanmax(np.abs(b[k]))) if ok else float("inf")
        sc.check(ok and dev < tol, f"gas, {n} ranks: {k} with repartitioning equals the run without, every row "
                 f"(max deviation {dev:.2g} of its largest value, tol {tol:g})")


def main():
    args = sc.parse_args(extra)
    n = args.ranks
    lb = check_run(args, os.path.join(args.workdir, f"np{n}_particles"), n, "particles")
    if args.gas:
        check_gas(args, n, lb)
    elif n == 1:
        sc.check(lb["checks"] == 0 and lb["repartitions"] == 0, "1 rank: no imbalance check and no repartition")
    else:
        sc.check(lb["repartitions"] >= 1, f"{n} ranks: the fallen bed is repartitioned ({lb['repartitions']} times)")
        for e in lb["events"]:
            sc.check(e["particle_imbalance_after"] < e["particle_imbalance_before"],
                     f"{n} ranks, step {e['step']}: particle imbalance falls "
                     f"{e['particle_imbalance_before']:.3f} -> {e['particle_imbalance_after']:.3f}")
            sc.check(e["particle_imbalance_after"] <= THRESHOLD,
                     f"{n} ranks, step {e['step']}: imbalance after the repartition "
                     f"{e['particle_imbalance_after']:.3f} <= {THRESHOLD}")
        if lb["events"]:
            first = lb["events"][0]["particle_imbalance_before"]
            sc.check(lb["particle_imbalance"] < first,
                     f"{n} ranks: final particle imbalance {lb['particle_imbalance']:.3f} below the one that triggered "
                     f"the first repartition ({first:.3f}; the bed keeps moving between checks)")
    if args.time_measure and n > 1:
        lb = check_run(args, os.path.join(args.workdir, f"np{n}_time"), n, "time")
        for e in lb["events"]:
            sc.check(all(k in e for k in ("time_imbalance_before", "time_imbalance_after",
                                          "particle_imbalance_before", "particle_imbalance_after")),
                     f"{n} ranks, time measure, step {e['step']}: both imbalances reported "
                     f"(time {e['time_imbalance_before']:.2f} -> {e['time_imbalance_after']}, particles "
                     f"{e['particle_imbalance_before']:.2f} -> {e['particle_imbalance_after']:.2f})")
    sc.finish(args)


if __name__ == "__main__":
    main()
