#!/usr/bin/python3
"""End-to-end check of a run folder's diagnostics: recompute from every particles_*.h5
snapshot, independently of the C++ code (numpy), the timeseries.csv row with the same step:
n_particles, mean_z_<s>, fz_fluid_over_weight_<s> and lacey_index (PHYSICS.md 4.1 with the
case's output.lacey sampling); and the last phase's profile_<phase>.csv from the final
snapshot (PHYSICS.md 4.2, layers spanning the lowest to the highest centre).
Usage: check_run_diagnostics.py RUN_DIR [--rtol 1e-9]    (exit 0 when all agree)
Needs the resolved case in run.json (YAML text, parsed with python3-yaml, or a JSON object)."""
import argparse
import csv
import glob
import json
import math
import os
import sys

import h5py
import numpy as np


def fail(msg):
    print("check_run_diagnostics: FAIL:", msg)
    sys.exit(1)


def load_case(run):
    with open(os.path.join(run, "run.json")) as f:
        case = json.load(f)["case"]
    if isinstance(case, str):
        import yaml  # python3-yaml

        case = yaml.safe_load(case)
    return case


def close(a, b, rtol, atol=1e-14):
    if a is None or b is None or (isinstance(a, float) and math.isnan(a)):
        return (a is None or math.isnan(a)) and (b is None or math.isnan(b))
    return abs(a - b) <= atol + rtol * max(abs(a), abs(b))


def lacey(x, d, s, lo, hi, cells, nmin):
    n = np.array(cells)
    h = (hi - lo) / n
    ijk = np.clip(np.floor((x - lo) / h).astype(int), 0, n - 1)
    k = ijk[:, 0] + n[0] * (ijk[:, 1] + n[1] * ijk[:, 2])
    v = d ** 3
    cnt = np.bincount(k, minlength=n.prod())
    vf = np.bincount(k, weights=v * (s == 0), minlength=n.prod())
    vt = np.bincount(k, weights=v, minlength=n.prod())
    keep = (cnt >= nmin) & (cnt > 0)
    if keep.sum() == 0:
        return math.nan
    xk = vf[keep] / vt[keep]
    p = xk.mean()
    s2, s0 = np.mean((xk - p) ** 2), p * (1 - p)
    nbar = cnt[keep].mean()
    if not s0 > 0 or nbar <= 1:
        return math.nan
    return (s0 - s2) / (s0 - s0 / nbar)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("run")
    ap.add_argument("--rtol", type=float, default=1e-9)
    a = ap.parse_args()
    case = load_case(a.run)
    lo = np.array(case["domain"]["lo"], float)
    hi = np.array(case["domain"]["hi"], float)
    g = np.array(case["domain"].get("gravity", [0, 0, -9.81]), float)
    species = [sp["name"] for sp in case["species"]]
    mats = case["materials"]
    rho = []
    for sp in case["species"]:
        m = sp.get("material", list(mats)[0])
        rho.append(float(mats[m]["density"]) if isinstance(mats, dict) else float(mats[int(m)]["density"]))
    out = case.get("output", {})
    lc = out.get("lacey", {})
    cells, nmin = lc.get("cells", [10, 1, 20]), lc.get("min_particles", 5)
    with open(os.path.join(a.run, "timeseries.csv"), newline="") as f:
        rows = {int(r["step"]): r for r in csv.DictReader(f)}
    val = lambda r, k: float(r[k]) if r[k] != "" else math.nan  # noqa: E731
    snaps = sorted(glob.glob(os.path.join(a.run, "particles_*.h5")))
    if not snaps:
        fail("no snapshots")
    checked = 0
    for path in snaps:
        with h5py.File(path, "r") as h:
            step = int(np.ravel(h.attrs["step"])[0])
            x, d, s = h["position"][()], h["diameter"][()], h["species"][()]
            ff = h["fluid_force"][()]
        if step not in rows:
            continue
        r = rows[step]
        if int(r["n_particles"]) != len(x):
            fail(f"{path}: n_particles {r['n_particles']} vs {len(x)}")
        gn = np.linalg.norm(g)
        up = -g / gn if gn > 0 else np.array([0, 0, 1.0])
        for k, name in enumerate(species):
            m = s == k
            mz = x[m, 2].mean() if m.any() else math.nan
            if not close(mz, val(r, f"mean_z_{name}"), a.rtol):
                fail(f"{path}: mean_z_{name} {val(r, f'mean_z_{name}')} vs {mz}")
            mass = rho[k] * math.pi * d[m] ** 3 / 6
            w = (mass * gn).sum()
            fw = (ff[m] @ up).sum() / w if w > 0 else math.nan
            if not close(fw, val(r, f"fz_fluid_over_weight_{name}"), max(a.rtol, 1e-12)):
                fail(f"{path}: fz_fluid_over_weight_{name} {val(r, f'fz_fluid_over_weight_{name}')} vs {fw}")
        M = lacey(x, d, s, lo, hi, cells, nmin) if len(species) > 1 else math.nan
        if not close(M, val(r, "lacey_index"), max(a.rtol, 1e-10)):
            fail(f"{path}: lacey_index {r['lacey_index']} vs {M}")
        checked += 1
    if checked == 0:
        fail("no snapshot step has a timeseries row")
    # profile of the last phase from the final snapshot
    last = case["phases"][-1]["name"]
    prof = os.path.join(a.run, f"profile_{last}.csv")
    if os.path.exists(prof):
        with h5py.File(snaps[-1], "r") as h:
            x, d, s = h["position"][()], h["diameter"][()], h["species"][()]
        with open(prof, newline="") as f:
            pr = list(csv.DictReader(f))
        layers = len(pr)
        z0, z1 = x[:, 2].min(), x[:, 2].max()
        hgt = (z1 - z0) / layers
        lay = np.clip(np.floor((x[:, 2] - z0) / hgt).astype(int) if hgt > 0 else 0, 0, layers - 1)
        mass = np.array([rho[k] for k in s]) * d ** 3
        if not close(float(pr[0]["z_lo"]), z0, 1e-12) or not close(float(pr[-1]["z_hi"]), z1, 1e-12):
            fail(f"{prof}: bed extent {pr[0]['z_lo']}..{pr[-1]['z_hi']} vs {z0}..{z1} (is the last snapshot the end of the run?)")
        for l in range(layers):
            tot = mass[lay == l].sum()
            for k, name in enumerate(species):
                c = int(((lay == l) & (s == k)).sum())
                if float(pr[l][f"count_{name}"]) != c:
                    fail(f"{prof}: layer {l} count_{name} {pr[l][f'count_{name}']} vs {c}")
                mf = mass[(lay == l) & (s == k)].sum() / tot if tot > 0 else math.nan
                got = float(pr[l][f"mass_fraction_{name}"]) if pr[l][f"mass_fraction_{name}"] != "" else math.nan
                if not close(mf, got, 1e-10):
                    fail(f"{prof}: layer {l} mass_fraction_{name} {got} vs {mf}")
        print(f"check_run_diagnostics: {prof} OK ({layers} layers)")
    print(f"check_run_diagnostics: {checked} snapshots agree with timeseries.csv")


if __name__ == "__main__":
    main()
