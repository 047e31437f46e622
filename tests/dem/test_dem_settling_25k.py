#!/usr/bin/python3
"""Settling of the paper's 25 000-particle mixture (issue 3 verification; CTest label `long`).

Case: cases/feng2004/feng2004-A-1.3.yaml without its gas block and with one phase, `settle`,
0.6 s gas off (hertz-mindlin, the case's materials, dt, random insertion into the whole bed).
Run with the real `ccdm` binary on each of --ranks (default 1 2 4; 4 ranks oversubscribed).

Checks on every run (the settled bed, from the last snapshot and timeseries.csv):
  * at rest: kinetic energy (translational + rotational) at 0.6 s below 1e-4 M g d_min,
    M the bed's mass, d_min = 1 mm: a thousandth of the particle speed sqrt(2 g d_min) that
    a drop of one small diameter gives (KE/M = 0.5 v^2 -> v_rms < 1.4 mm/s). A bed still
    rearranging (avalanches, rattlers falling) is far above it.
  * packing fraction phi = V_solids / (A H) in [0.54, 0.64], A = 65 x 8.1 mm the box
    cross-section, H the bed height from the particles: twice the volume-weighted mean height
    of the particle centres (exact for a bed of uniform solids fraction from 0 to H; it does
    not depend on the roughness of the top surface or one particle lying on it).
  * largest overlap below 1 % of the diameter (the smaller of the pair), the maximum of
    timeseries.csv `max_overlap_ratio` over the last 0.1 s (the settled bed; during the
    first impacts at ~2 m/s the Hertz overlap is ~2 % d, which is not the bed).
  * no particle lost: n_particles = 25 000 in every timeseries row, and the last snapshot
    holds ids 0..24 999 once each, every centre inside the box.
Across rank counts (the first run is the reference):
  * identical particle count;
  * bed height H and the per-species mean heights within 4 standard errors of the mean,
    sigma_z / sqrt(N) of the reference bed (per species; for H twice that of the volume-weighted
    mean). Why: the partition changes the order in which contact forces are summed, so the
    runs differ by round-off from the first step; settling is chaotic and by 0.6 s the
    trajectories have decorrelated, so each run is another realization of the same random
    packing. The realization-to-realization spread of a mean height is at most that of N
    independent samples (a packed bed is more ordered than independent positions), so
    4 standard errors is a bound a correct code passes and a wrong bed (lost layer, wrong
    segregation, a rank's particles frozen) does not.

Usage: test_dem_settling_25k.py --ccdm BIN [--mpiexec mpirun] [--ranks 1 2 4] [--workdir DIR]
       [--duration 0.6]
"""
import copy
import csv
import glob
import json
import os
import sys

import h5py
import numpy as np
import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "stability"))
import stability_common as sc  # noqa: E402

ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))


def extra(p):
    p.add_argument("--ranks", type=int, nargs="+", default=[1, 2, 4])
    p.add_argument("--duration", type=float, default=0.6)
    p.add_argument("--reuse", action="store_true",
                   help="skip the run of a rank count whose folder holds a completed run (run.json) of this case")


def settling_case(duration):
    with open(os.path.join(ROOT, "cases", "feng2004", "feng2004-A-1.3.yaml")) as f:
        c = yaml.safe_load(f)
    c = copy.deepcopy(c)
    c["name"] = "dem-settling-25k"
    c.pop("gas", None)
    c["phases"] = [{"name": "settle", "duration": duration, "gas": False}]
    c["output"]["snapshot_every"] = duration
    c["output"]["checkpoint_every"] = 0
    return c


def analyse(folder, c):
    lo, hi = np.array(c["domain"]["lo"]), np.array(c["domain"]["hi"])
    files = sorted(glob.glob(os.path.join(folder, "particles_*.h5")))
    with h5py.File(files[-1], "r") as h:
        ids = np.array(h["id"])
        sp = np.array(h["species"])
        x = np.array(h["position"])
        t_snap = float(h.attrs["time"]) if "time" in h.attrs else float("nan")
    diam = np.array([s["diameter"] for s in c["species"]])
    rho = c["materials"]["glass"]["density"]
    d = diam[sp]
    vol = np.pi / 6 * d ** 3
    z = x[:, 2]
    zbar_v = float(np.sum(vol * z) / np.sum(vol))
    H = 2.0 * zbar_v
    # standard error of H: 2 * weighted std / sqrt(effective N)
    w = vol / vol.sum()
    var_v = float(np.sum(w * (z - zbar_v) ** 2))
    n_eff = 1.0 / float(np.sum(w ** 2))
    area = (hi[0] - lo[0]) * (hi[1] - lo[1])
    phi = float(vol.sum() / (area * H))
    with open(os.path.join(folder, "timeseries.csv")) as f:
        rows = list(csv.DictReader(f))
    t = np.array([float(r["time"]) for r in rows])
    t_end = t[-1]
    ke = float(rows[-1]["kinetic_energy"])
    late = [float(r["max_overlap_ratio"]) for r in rows if float(r["time"]) >= t_end - 0.1 - 1e-12]
    out = {
        "n": int(len(ids)), "ids_ok": bool(np.array_equal(np.sort(ids), np.arange(sum(s["count"] for s in c["species"])))),
        "inside": bool(np.all((x >= lo) & (x <= hi))), "n_rows_ok": all(int(r["n_particles"]) == len(ids) for r in rows),
        "t_end": float(t_end), "t_snap": t_snap, "ke": ke, "mass": float(rho * vol.sum()), "H": H,
        "H_se": 2.0 * np.sqrt(var_v / n_eff), "phi": phi, "max_overlap_late": max(late),
        "species": {},
    }
    for k, s in enumerate(c["species"]):
        zs = z[sp == k]
        out["species"][s["name"]] = {"n": int(len(zs)), "mean_z": float(zs.mean()),
                                     "se": float(zs.std() / np.sqrt(len(zs)))}
    return out


def main():
    args = sc.parse_args(extra)
    c = settling_case(args.duration)
    cpath = os.path.join(args.workdir, "settling_25k.yaml")
    with open(cpath, "w") as f:
        yaml.safe_dump(c, f)
    d_min = min(s["diameter"] for s in c["species"])
    g = abs(c["domain"]["gravity"][2])
    results = {}
    for n in args.ranks:
        out = os.path.join(args.workdir, f"np{n}")
        done = os.path.join(out, "run.json")
        if args.reuse and os.path.exists(done) and json.load(open(done)).get("status") == "completed":
            print(f"{n} ranks: reusing the completed run in {out}", flush=True)
            wall = json.load(open(done))["wall_seconds"]
        else:
            rc, text, wall = sc.run(args, cpath, out, ranks=n, timeout=4 * 3600)
            sc.require(rc == 0, f"{n} ranks: ccdm run exits 0", text)
        r = analyse(out, c)
        r["wall_s"] = wall
        rj = json.load(open(os.path.join(out, "run.json")))
        r["particle_steps_per_s"] = rj.get("particle_steps_per_second")
        results[n] = r
        ke_bound = 1e-4 * r["mass"] * g * d_min
        print(f"{n} ranks: {json.dumps(r)}", flush=True)
        sc.check(abs(r["t_end"] - args.duration) < 1e-9, f"{n} ranks: ran to t = {r['t_end']:.6g} s")
        sc.check(r["ke"] < ke_bound, f"{n} ranks: kinetic energy {r['ke']:.3e} J < 1e-4 M g d_min = {ke_bound:.3e} J")
        sc.check(0.54 <= r["phi"] <= 0.64, f"{n} ranks: packing fraction {r['phi']:.4f} in [0.54, 0.64] "
                 f"(bed height {r['H'] * 1e3:.2f} mm)")
        sc.check(r["max_overlap_late"] < 0.01, f"{n} ranks: largest overlap over the last 0.1 s "
                 f"{r['max_overlap_late']:.4%} of d < 1 %")
        sc.check(r["ids_ok"] and r["inside"] and r["n_rows_ok"],
                 f"{n} ranks: no particle lost (ids 0..N-1 once each, all inside, n_particles constant)")
    ref_n = args.ranks[0]
    ref = results[ref_n]
    for n in args.ranks[1:]:
        r = results[n]
        sc.check(r["n"] == ref["n"], f"{n} vs {ref_n} ranks: particle count {r['n']} == {ref['n']}")
        tol = 4 * ref["H_se"]
        sc.check(abs(r["H"] - ref["H"]) <= tol, f"{n} vs {ref_n} ranks: bed height {r['H'] * 1e3:.3f} vs "
                 f"{ref['H'] * 1e3:.3f} mm (tolerance 4 s.e. = {tol * 1e3:.3f} mm)")
        for name, s in ref["species"].items():
            tol = 4 * s["se"]
            z = r["species"][name]["mean_z"]
            sc.check(abs(z - s["mean_z"]) <= tol, f"{n} vs {ref_n} ranks: mean height of {name} {z * 1e3:.3f} vs "
                     f"{s['mean_z'] * 1e3:.3f} mm (tolerance 4 s.e. = {tol * 1e3:.3f} mm)")
    with open(os.path.join(args.workdir, "settling_25k_results.json"), "w") as f:
        json.dump(results, f, indent=1)
    sc.finish(args)


if __name__ == "__main__":
    main()
