#!/usr/bin/python3
"""feng2004_window.py: the window metrics that cases/feng2004/README.md quotes, from the
timeseries.csv of matrix runs.

    tools/feng2004_window.py T0 T1 RUN_DIR [RUN_DIR...] [--weight-over-area PA]

For each run folder, over T0 <= time <= T1 (seconds after the gas came on; the fluidize
phase only): pressure drop mean +- standard deviation (Pa) and as a fraction of W/A, the Lacey
index (mean, minimum, the last value in the window and its time), the mean heights of flotsam
and jetsam at the window's end and the flotsam-minus-jetsam height gap averaged over the
window (mm), the mean fluid force / weight per species, and the kinetic energy's maximum.
Rows are equally weighted (timeseries rows are written at a fixed interval).
"""
import argparse
import csv
import json
import math
import os
import sys

import yaml


def gas_on_time(run):
    """Seconds of the phases before the first with an inlet velocity (run.json's case)."""
    try:
        with open(os.path.join(run, "run.json")) as f:
            case = json.load(f).get("case")
        if isinstance(case, str):
            case = yaml.safe_load(case)
        t0 = 0.0
        for p in (case or {}).get("phases") or []:
            if p.get("inlet_velocity") is not None:
                return t0
            t0 += float(p.get("duration", 0))
    except (OSError, ValueError, yaml.YAMLError):
        pass
    return 0.0


def load(run):
    path = os.path.join(run, "timeseries.csv")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"feng2004_window: {path} has no rows")
    return rows


def stats(xs):
    m = sum(xs) / len(xs)
    sd = math.sqrt(sum((x - m) ** 2 for x in xs) / len(xs)) if len(xs) > 1 else 0.0
    return m, sd


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("t0", type=float)
    ap.add_argument("t1", type=float)
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--weight-over-area", type=float, default=1084.0,
                    help="the bed's weight over the cross-section, Pa (the paper's bed: 1084)")
    a = ap.parse_args()
    print("| run | window (s) | rows | pressure drop (Pa) | / (W/A) | Lacey mean / min / last (at s) |"
          " flotsam, jetsam height at end (mm) | gap mean (mm) | F/W flotsam / jetsam | KE max (J) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for run in a.runs:
        tg = gas_on_time(run)
        rows = []
        for r in load(run):
            r["time"] = float(r["time"]) - tg
            if r["phase"] == "fluidize" and a.t0 <= r["time"] <= a.t1:
                rows.append(r)
        name = os.path.basename(os.path.normpath(run))
        if not rows:
            print(f"| {name} | {a.t0}-{a.t1} | 0 | - | - | - | - | - | - | - |")
            continue
        dp, dp_sd = stats([float(r["pressure_drop"]) for r in rows])
        lac = [float(r["lacey_index"]) for r in rows]
        gap = [1e3 * (float(r["mean_z_flotsam"]) - float(r["mean_z_jetsam"])) for r in rows]
        ff = stats([float(r["fz_fluid_over_weight_flotsam"]) for r in rows])[0]
        fj = stats([float(r["fz_fluid_over_weight_jetsam"]) for r in rows])[0]
        ke = max(float(r["kinetic_energy"]) for r in rows)
        last = rows[-1]
        print(f"| {name} | {float(rows[0]['time']):.3f}-{float(last['time']):.3f} | {len(rows)} "
              f"| {dp:.0f} +- {dp_sd:.0f} | {dp / a.weight_over_area:.3f} "
              f"| {sum(lac) / len(lac):.3f} / {min(lac):.3f} / {lac[-1]:.3f} ({float(last['time']):.3f}) "
              f"| {1e3 * float(last['mean_z_flotsam']):.1f}, {1e3 * float(last['mean_z_jetsam']):.1f} "
              f"| {sum(gap) / len(gap):.1f} | {ff:.3f} / {fj:.3f} | {ke:.2e} |")


if __name__ == "__main__":
    main()
