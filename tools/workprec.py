#!/usr/bin/python3
"""workprec.py: work-precision study of ccdm: run time against error for the settings that
trade accuracy for time.

    tools/workprec.py run    [--problems bed,packed,fluidized,terminal,restitution,poiseuille] [--settings dt,...]
                             (fullbed, the paper's bed, only when named: hours of runs)
                             [--repeats 3] [--np 1] [--quick] [--bed-fluidize 0.35] [--spread]
                             [--fullbed-fluidize 1.0] [--fullbed-reference RUNDIR]
                             [--ccdm EXE] [--work DIR] [--results DIR]
    tools/workprec.py reference [--spread] [--rerun]  the fine reference of the bed (a complete
                                                      run in --work is reused unless --rerun;
                                                      --spread adds the 2-rank run)
    tools/workprec.py front  [--results DIR]          Pareto fronts -> pareto.csv
    tools/workprec.py plot   [--results DIR]          workprec_<problem>.png
    tools/workprec.py all    [run options]            run + front + plot
    tools/workprec.py list                            the points of each problem

Problems (errors are relative, |value / reference - 1|):
  bed        cases/feng2004/reduced.yaml (1800 particles, model B, 1.3 m/s, the README's
             default bed), shortened: every point starts from ONE settled packing (the
             case's settle phase, 0.15 s, run once at the case's own settings, used through
             insertion.method checkpoint) and fluidizes for --bed-fluidize seconds (default
             0.35 s, so t = 0.5 s from the start of the case). Errors against a fine
             reference run (time.dt halved, KSP rtol 1e-10, otherwise the case's settings) of
             three quantities: the mean pressure drop over the second half of the
             fluidization, the Lacey index at its end (a fixed time) and the mean bed height
             (count-weighted mean particle height, mean over the same window). With
             --spread a second run of the reference on 2 ranks measures the chaotic spread
             (round-off only). --bed-fluidize 0.85 puts the Lacey index at t = 1 s.
  fullbed    the paper's bed, cases/feng2004/feng2004-B-1.3-di-felice-original.yaml (25 000
             particles, model B, Di Felice original, 1.3 m/s): every point fluidizes the shared
             settled packing (cases/feng2004/feng2004-settled.csv) for --fullbed-fluidize
             seconds (default 1.0: the Lacey index at 1 s of gas). The quantities of `bed`,
             against the case's OWN settings (reference_fullbed.json: --fullbed-reference, an
             existing run folder of those settings, e.g. the matrix's run of this case, or run
             here); the base point, the own settings run again by the binary under study, is
             then the realisation spread. A shorter list of points (fullbed_points).
  packed     cases/verification/packed_bed.yaml: time-averaged pressure_drop against the
             drag law at the measured layer voidage (as tests/verification/test_e2e_coupled.py).
  fluidized  cases/verification/fluidized_bed.yaml: time-averaged pressure_drop against the
             momentum- and bottom-layer-corrected buoyant weight over the area (as the e2e test).
  terminal   cases/verification/terminal_velocity.yaml (1 mm, Di Felice, model B): slip against
             the terminal velocity at the particle's voidage (as the e2e test).
  restitution cases/verification/restitution_pairs.yaml: 400 head-on pairs of 1 mm spheres
             (no gas, no gravity), contact onsets spread over the phases of a step: the mean
             restitution coefficient against the analytic 0.5449 (YU6, damping 0.2).
  poiseuille cases/verification/poiseuille_channel.yaml: the gas alone in a developing
             channel; the relative L2 error of the developed u_z profile against the
             parabola (reported as value 1 + error against 1).

Settings (one at a time around the problem's own settings; `combo` points combine some):
  dt        time.dt
  coupling  gas.coupling_interval (DEM steps per gas step; this is also the gas step)
  cells     gas.cells (grid)
  voidage   gas.voidage centroid | divided
  rtol      gas.solver.rtol (KSP)
  skin      contact.neighbor_skin (Verlet skin; 0.05, 0.1, 0.4, 0.8 x the smallest diameter
            around the default 0.2): changes only the cost (more or fewer neighbour rebuilds
            against longer lists), the results only by round-off
  youngs    materials.*.youngs_modulus reduced, with time.dt scaled by sqrt(E0/E) (the
            Rayleigh-time limit): a PHYSICS CHANGE (contact stiffness), flagged in the CSV
  combo     Young's modulus reduction together with a longer coupling interval

Each point: wall time (run.json wall_seconds, median of --repeats runs; the repeats cycle
through all points so that the load of the machine hits every point alike; --jobs N runs N
side by side, the bed's reference alongside the first round) and the errors;
the base point (the case's own settings) is run in the same invocation, so time ratios are
taken within one invocation. Results (small files only) under tools/results/workprec/:
points.csv, pareto.csv, workprec_<problem>.png, reference_bed.json.
"""
import argparse
import concurrent.futures
import copy
import csv
import glob
import json
import math
import os
import shutil
import statistics
import subprocess
import sys
import threading
import time

import numpy as np
import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "tests", "verification"))
import test_e2e_coupled as e2e  # noqa: E402  (analytic checks of the verification cases)

RESULTS = os.path.join(ROOT, "tools", "results", "workprec")
BED_CASE = os.path.join(ROOT, "cases", "feng2004", "reduced.yaml")
FULLBED_CASE = os.path.join(ROOT, "cases", "feng2004", "feng2004-B-1.3-di-felice-original.yaml")
FULLBED_PACKING = os.path.join(ROOT, "cases", "feng2004", "feng2004-settled.csv")
VER = os.path.join(ROOT, "cases", "verification")
METRICS = {"bed": ["pressure_drop", "lacey", "bed_height"], "fullbed": ["pressure_drop", "lacey", "bed_height"],
           "packed": ["pressure_drop"],
           "fluidized": ["pressure_drop"], "terminal": ["slip"], "restitution": ["restitution"],
           "poiseuille": ["profile"]}
RESTITUTION_TARGETS = os.path.join(ROOT, "tests", "data", "reference", "restitution_targets.json")


# ------------------------------------------------------------------------------------------
# cases and points

def set_path(case, path, value):
    keys = path.split(".")
    d = case
    for k in keys[:-1]:
        d = d[int(k)] if isinstance(d, list) else d.setdefault(k, {})
    last = keys[-1]
    if isinstance(d, list):
        d[int(last)] = value
    else:
        d[last] = value


def get_path(case, path):
    d = case
    for k in path.split("."):
        d = d[int(k)] if isinstance(d, list) else d[k]
    return d


def youngs_mods(case, e):
    """Young's modulus e for every material, dt scaled by sqrt(E0/e) (Rayleigh time ~ E^-1/2)."""
    mats = list(case["materials"])
    e0 = float(case["materials"][mats[0]]["youngs_modulus"])
    dt = float(case["time"]["dt"]) * math.sqrt(e0 / e)
    mods = {"materials.%s.youngs_modulus" % m: float(e) for m in mats}
    mods["time.dt"] = float("%.3g" % dt)
    return mods


QUICK = {"dt": ("x1.5", "x2"), "coupling": (2, 5, 10), "cells": (0.5,), "rtol": (1e-3,), "skin": ("0.1d", "0.4d"),
         "youngs": (0.1, 0.01), "combo": ((0.05, 4), (0.01, 2), (0.01, 5))}


def points_for(problem, case, quick=False):
    """(setting, label, mods, physics_change) around the case's own settings; quick: a
    shorter list (QUICK) for a loaded machine."""
    if problem == "fullbed":
        return fullbed_points(case)
    if problem in ("restitution", "poiseuille"):
        return small_points(problem, case)
    P = full_points(problem, case)
    if not quick:
        return P
    dt = float(case["time"]["dt"])
    ci = int(case.get("gas", {}).get("coupling_interval", 1))
    keep = []
    for p in P:
        s, label, mods = p[0], p[1], p[2]
        if s == "dt":
            ok = any(abs(mods["time.dt"] - dt * float(f[1:])) < 1e-3 * dt for f in QUICK["dt"])
        elif s == "coupling":
            ok = mods["gas.coupling_interval"] in [ci * c if ci > 1 else c for c in QUICK["coupling"]]
        elif s == "cells":
            ok = "0.5" in [str(f) for f in QUICK["cells"]] and p == [q for q in P if q[0] == "cells"][0]
        elif s == "rtol":
            ok = mods["gas.solver.rtol"] in QUICK["rtol"]
        elif s == "skin":
            ok = label.split("=")[1] in QUICK["skin"]
        elif s == "youngs":
            ok = label.split()[0] in ["E=%.2g" % (e0_of(case) * f) for f in QUICK["youngs"]]
        elif s == "combo":
            ok = label.split()[0] + " " + label.split()[2] in ["E=%.2g ci=%d" % (e0_of(case) * f, ci * c)
                                                               for f, c in QUICK["combo"]]
        else:
            ok = True
        if ok:
            keep.append(p)
    return keep


def e0_of(case):
    return float(case["materials"][list(case["materials"])[0]]["youngs_modulus"])


def full_points(problem, case):
    """(setting, label, mods, physics_change) around the case's own settings."""
    dt = float(case["time"]["dt"])
    g = case.get("gas", {})
    ci = int(g.get("coupling_interval", 1))
    cells = list(g.get("cells", [1, 1, 1]))
    mats = list(case["materials"])
    e0 = float(case["materials"][mats[0]]["youngs_modulus"])
    P = [("base", "own settings", {}, False)]
    for f in (0.5, 1.5, 2.0):
        if problem == "bed" and f == 0.5:
            continue  # that is the reference's step
        P.append(("dt", "dt=%.3g" % (dt * f), {"time.dt": float("%.3g" % (dt * f))}, False))
    for c in sorted({1, 2, 5, 10, 20} - {ci} | ({2 * ci, 4 * ci} if ci > 1 else set())):
        P.append(("coupling", "coupling_interval=%d" % c, {"gas.coupling_interval": c}, False))
    if problem != "terminal":
        for f in (0.5, 2.0):
            cc = [max(1, int(round(n * f))) if n > 1 else 1 for n in cells]
            if problem == "packed" or problem == "fluidized":
                cc = [cells[0], cells[1], max(1, int(round(cells[2] * f)))]
            P.append(("cells", "cells=%s" % "x".join(map(str, cc)), {"gas.cells": cc}, False))
        other = "centroid" if g.get("voidage", "divided") == "divided" else "divided"
        P.append(("voidage", "voidage=" + other, {"gas.voidage": other}, False))
    for r in (1e-6, 1e-4, 1e-3):
        P.append(("rtol", "rtol=%g" % r, {"gas.solver.rtol": r}, False))
    if problem != "terminal":  # one particle: no neighbour list to speak of
        d_min = min(float(s["diameter"]) for s in case["species"])
        for f in (0.05, 0.1, 0.4, 0.8):  # x the smallest diameter (default 0.2)
            P.append(("skin", "skin=%.2gd" % f, {"contact.neighbor_skin": float("%.3g" % (f * d_min))}, False))
    if problem != "terminal":
        bed = problem == "bed"
        for f in ((0.1, 0.05, 0.01) if bed else (0.1, 0.01)):
            e = e0 * f
            P.append(("youngs", "E=%.2g dt=%.3g" % (e, youngs_mods(case, e)["time.dt"]), youngs_mods(case, e), True))
        for f, c in (((0.1, 2), (0.05, 4), (0.01, 2), (0.01, 5)) if bed else ((0.1, 2),)):
            m = youngs_mods(case, e0 * f)
            m["gas.coupling_interval"] = ci * c
            P.append(("combo", "E=%.2g dt=%.3g ci=%d" % (e0 * f, m["time.dt"], ci * c), m, True))
    return P


def fullbed_points(case):
    """The paper's bed: the settings worth a 1 s run of 25 000 particles, dearest first (so
    that side-by-side jobs end together). Left out, from the reduced bed's study: the grid
    (coarser cells were 12-63 % off there; finer than 3.25 mm cells are below the 2 mm
    spheres' size), KSP rtol (1e-3 was no faster), the skin (cost only, results by round-off)
    and the coupling interval 2 (between 1 and 5; ~45 core-minutes)."""
    dt = float(case["time"]["dt"])
    e0 = e0_of(case)
    P = [("base", "own settings", {}, False),
         ("voidage", "voidage=centroid", {"gas.voidage": "centroid"}, False),
         ("dt", "dt=%.3g" % (1.5 * dt), {"time.dt": float("%.3g" % (1.5 * dt))}, False),
         ("coupling", "coupling_interval=5", {"gas.coupling_interval": 5}, False),
         ("coupling", "coupling_interval=10", {"gas.coupling_interval": 10}, False),
         ("dt", "dt=%.3g" % (2.0 * dt), {"time.dt": float("%.3g" % (2.0 * dt))}, False)]
    for f in (0.1, 0.01):
        m = youngs_mods(case, e0 * f)
        P.append(("youngs", "E=%.2g dt=%.3g" % (e0 * f, m["time.dt"]), m, True))
    for f, c in ((0.05, 4), (0.01, 5)):
        m = youngs_mods(case, e0 * f)
        m["gas.coupling_interval"] = c
        P.append(("combo", "E=%.2g dt=%.3g ci=%d" % (e0 * f, m["time.dt"], c), m, True))
    return P


def small_points(problem, case):
    """The two problems without a bed. restitution (no gas): the DEM step, from half the
    paper's to 8x it (17.5 down to 2.2 steps per collision), and the Young's modulus reduction
    with dt scaled by sqrt(E0/E) (e does not depend on E analytically; the collision lasts
    ~E^-2/5, so it gets fewer steps: 11 at E/100).
    poiseuille (no particles): the step (= the gas step), the grid across and along the
    channel (x 1/2, 2, 4), the KSP tolerance."""
    dt = float(case["time"]["dt"])
    P = [("base", "own settings", {}, False)]
    if problem == "restitution":
        for f in (0.5, 1.5, 2.0, 4.0, 8.0):
            P.append(("dt", "dt=%.3g" % (dt * f), {"time.dt": float("%.3g" % (dt * f))}, False))
        e0 = e0_of(case)
        for f in (0.1, 0.01):
            m = youngs_mods(case, e0 * f)
            P.append(("youngs", "E=%.2g dt=%.3g" % (e0 * f, m["time.dt"]), m, True))
        return P
    for f in (0.5, 2.0, 5.0, 10.0):
        P.append(("dt", "dt=%.3g" % (dt * f), {"time.dt": float("%.3g" % (dt * f))}, False))
    cells = list(case["gas"]["cells"])
    for f in (0.5, 2.0, 4.0):
        cc = [max(1, int(round(cells[0] * f))), cells[1], max(1, int(round(cells[2] * f)))]
        P.append(("cells", "cells=%s" % "x".join(map(str, cc)), {"gas.cells": cc}, False))
    for r in (1e-6, 1e-4, 1e-3):
        P.append(("rtol", "rtol=%g" % r, {"gas.solver.rtol": r}, False))
    return P


def sets_text(mods):
    return " ".join("--set %s=%s" % (k, json.dumps(v).replace(" ", "")) for k, v in mods.items())


# ------------------------------------------------------------------------------------------
# running

class Runner:
    def __init__(self, a):
        self.a = a
        os.makedirs(a.work, exist_ok=True)

    def run(self, case, tag, np_=None):
        np_ = np_ or self.a.np
        d = os.path.join(self.a.work, tag)
        shutil.rmtree(d, ignore_errors=True)
        os.makedirs(d)
        cf = os.path.join(d, "case.yaml")
        with open(cf, "w") as fh:
            yaml.safe_dump(case, fh, default_flow_style=None, sort_keys=False)
        out = os.path.join(d, "run")
        env = dict(os.environ)
        env.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
        env.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        cmd = [self.a.mpiexec, "--oversubscribe", "--bind-to", "none", "-np", str(np_), self.a.ccdm, "run", cf,
               "--out", out, "--quiet"]
        t0 = time.time()
        p = subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        if p.returncode != 0:
            print("  %s: exit %d (%.1f s): %s" % (tag, p.returncode, time.time() - t0,
                                                  p.stdout.strip().splitlines()[-1:] if p.stdout else ""), flush=True)
            return None
        return out


def bed_metrics(run, case_file, t_end=None):
    """The bed quantities of a run's fluidization up to t_end (its end when None): the mean
    pressure drop and mean particle height over the second half, the Lacey index at t_end."""
    fl = run.phase == "fluidize"
    if t_end is not None:
        fl = fl & (run.ts["time"] <= t_end + 1e-9)
    t = run.ts["time"][fl]
    if t_end is not None and abs(t.max() - t_end) > 1e-6:
        raise SystemExit("%s: its fluidization ends at %.6g s, before %.6g s" % (run.out, t.max(), t_end))
    win = fl & (run.ts["time"] >= t.min() + 0.5 * (t.max() - t.min()) - 1e-12)
    # species counts of the case file (the resolved case of a checkpoint insertion has none)
    bed = {s["name"]: s["count"] for s in yaml.safe_load(open(case_file))["species"]}
    names = [s["name"] for s in run.case["species"]]
    counts = [bed[n] for n in names]
    mz = sum(c * run.ts["mean_z_" + n] for c, n in zip(counts, names)) / sum(counts)
    last = np.where(fl)[0][-1]
    return {"pressure_drop": float(np.mean(run.ts["pressure_drop"][win])),
            "lacey": float(run.ts["lacey_index"][last]),
            "bed_height": float(np.mean(mz[win]))}


def run_metrics(problem, out):
    """Measured values of the problem's quantities, and their analytic targets (verification)."""
    run = e2e.Run(out)
    if problem in ("bed", "fullbed"):
        return bed_metrics(run, BED_CASE if problem == "bed" else FULLBED_CASE), None
    if problem == "packed":
        win = run.phase_window("flow", 0.5)
        dp = float(np.mean(run.ts["pressure_drop"][win]))
        pred, _ = e2e.packed_prediction(run, run.last("fields"))
        return {"pressure_drop": dp}, {"pressure_drop": pred}
    if problem == "fluidized":
        dp, expect, _ = e2e.fluidized_check(run, "workprec")
        return {"pressure_drop": dp}, {"pressure_drop": expect}
    if problem == "restitution":
        # e per head-on pair (ids 2k, 2k+1 in the file's order, closing at 1 m/s along z)
        p = run.last("particles")
        order = np.argsort(p["id"][:])
        v = p["velocity"][:][order]
        e = (v[1::2, 2] - v[0::2, 2]) / 1.0
        tg = json.load(open(RESTITUTION_TARGETS))["yu_cn0.2_1mm_pair_v1"]["YU6"]["e_overlap"]
        return {"restitution": float(np.mean(e))}, {"restitution": float(tg)}
    if problem == "poiseuille":
        # u_z at the cell centres, averaged over the rows between 50 and 80 mm, against the
        # parabola 1.5 U (1 - (2x/W - 1)^2) at the same centres; relative L2 error. As a value
        # / reference pair: value = 1 + error, reference = 1, so |value / reference - 1| = error.
        f = run.last("fields")
        u = f["gas_velocity"][:]
        sp, org = f.attrs["spacing"], f.attrs["origin"]
        nz, nx = u.shape[0], u.shape[2]
        zc = org[2] + (np.arange(nz) + 0.5) * sp[2]
        xc = org[0] + (np.arange(nx) + 0.5) * sp[0]
        lo, hi = run.case["domain"]["lo"], run.case["domain"]["hi"]
        w = hi[0] - lo[0]
        big_u = float(run.case["phases"][0]["inlet_velocity"])
        ua = 1.5 * big_u * (1.0 - (2.0 * (xc - lo[0]) / w - 1.0) ** 2)
        rows = (zc >= 0.05) & (zc <= 0.08)
        prof = u[rows, 0, :, 2].mean(axis=0)
        err = float(np.sqrt(np.sum((prof - ua) ** 2) / np.sum(ua ** 2)))
        return {"profile": 1.0 + err}, {"profile": 1.0}
    if problem == "terminal":
        s, rho_p = run.species()
        d = s["diameter"]
        gas = run.gas()
        p, f = run.last("particles"), run.last("fields")
        z = p["position"][0, 2]
        v = p["velocity"][0]
        eps = f["voidage"][:, 0, 0]
        u = f["gas_velocity"][:, 0, 0, :]
        dz = float(f.attrs["spacing"][2])
        wts = np.array([e2e.sphere_slab_fraction(z, 0.5 * d, k * dz, (k + 1) * dz) for k in range(len(eps))])
        eps_p = float(np.dot(wts, eps))
        slip = float(np.linalg.norm(wts @ u - v))
        wt = e2e.terminal_slip(gas["drag"], gas.get("di_felice_form", "original"), d, rho_p, eps_p, run.gravity())
        return {"slip": slip}, {"slip": wt}
    raise ValueError(problem)


def base_case(problem, a, runner):
    """The problem's case (dict) with its set-up; for the bed, the settled packing first."""
    if problem == "bed":
        case = yaml.safe_load(open(BED_CASE))
        settle = [p for p in case["phases"] if p.get("gas", True) is False][0]
        pack = os.path.join(a.work, "bed_settled_packing.h5")
        if not os.path.exists(pack):
            c = copy.deepcopy(case)
            c["phases"] = [settle]
            c["output"].update({"snapshot_every": 0, "checkpoint_every": 0})
            print("bed: settling the shared packing (%.3g s at the case's settings)" % settle["duration"], flush=True)
            out = runner.run(c, "bed_settle", np_=1)
            if out is None:
                raise SystemExit("bed settling failed")
            ck = sorted(glob.glob(os.path.join(out, "checkpoint_*.h5")))[-1]
            shutil.copy(ck, pack)
        case["insertion"] = {"method": "checkpoint", "file": pack}
        for s in case["species"]:
            s.pop("count", None)
        fl = [p for p in case["phases"] if "inlet_velocity" in p][0]
        fl = dict(fl, duration=a.bed_fluidize)
        case["phases"] = [fl]
        case["output"].update({"snapshot_every": 0, "checkpoint_every": 0})
        return case
    if problem == "fullbed":
        case = yaml.safe_load(open(FULLBED_CASE))
        case["insertion"] = {"method": "file", "file": FULLBED_PACKING}
        fl = [p for p in case["phases"] if "inlet_velocity" in p][0]
        case["phases"] = [dict(fl, duration=a.fullbed_fluidize)]
        case["output"].update({"snapshot_every": 0, "checkpoint_every": 0})
        return case
    if problem in ("restitution", "poiseuille"):
        name = "restitution_pairs" if problem == "restitution" else "poiseuille_channel"
        case = yaml.safe_load(open(os.path.join(VER, name + ".yaml")))
        if problem == "restitution":  # the run folder is elsewhere: the packing by its path
            case["insertion"]["file"] = os.path.join(VER, case["insertion"]["file"])
        return case
    if problem == "terminal":
        case = yaml.safe_load(open(os.path.join(VER, "terminal_velocity.yaml")))
        d, width, height, law = 0.001, 0.008, 0.08, "di-felice"
        dz = height / 10
        eps0 = 1.0 - math.pi * d ** 3 / 6.0 / (width * width * dz)
        wt0 = e2e.terminal_slip(law, "original", d, 2500.0, eps0, 9.81)
        zc, h = 4.5 * dz, 0.5 * d + 1e-5
        case["insertion"]["region"] = {"lo": [0.5 * width - h, 0.5 * width - h, zc - h],
                                       "hi": [0.5 * width + h, 0.5 * width + h, zc + h]}
        case["phases"][0]["inlet_velocity"] = float(eps0 * wt0)
        return case
    return yaml.safe_load(open(os.path.join(VER, problem + "_bed.yaml")))


def apply(case, mods):
    c = copy.deepcopy(case)
    for k, v in mods.items():
        set_path(c, k, v)
    return c


def bed_reference(a, runner, case, force=False, rerun=False):
    """The reference values (reference_bed.json); force: recompute them from the run folders
    in --work, which are reused when complete unless rerun."""
    path = os.path.join(a.results, "reference_bed.json")
    if os.path.exists(path) and not force:
        ref = json.load(open(path))
        if abs(ref.get("fluidize_s", -1) - a.bed_fluidize) < 1e-12 and (not a.spread or "chaotic_spread" in ref):
            return ref
    dt = float(case["time"]["dt"])
    mods = {"time.dt": dt / 2, "gas.solver.rtol": 1e-10}
    ref = {"mods": mods, "command_sets": sets_text(mods), "fluidize_s": a.bed_fluidize}
    for np_ in ((1, 2) if a.spread else (1,)):
        t0 = time.time()
        tag = "bed_reference_np%d_f%g" % (np_, a.bed_fluidize)
        out = os.path.join(a.work, tag, "run")
        done = os.path.exists(os.path.join(out, "run.json")) and \
            json.load(open(os.path.join(out, "run.json"))).get("status") == "completed" and not rerun
        if not done:
            out = runner.run(apply(case, mods), tag, np_=np_)
        if out is None:
            raise SystemExit("bed reference run failed")
        m, _ = run_metrics("bed", out)
        ref["np%d" % np_] = {"values": m, "wall_s": json.load(open(os.path.join(out, "run.json")))["wall_seconds"]}
        print("bed reference np%d (%.0f s): %s" % (np_, time.time() - t0, m), flush=True)
    v1 = ref["np1"]["values"]
    ref["values"] = v1
    if a.spread:
        v2 = ref["np2"]["values"]
        ref["chaotic_spread"] = {k: abs(v2[k] / v1[k] - 1) for k in v1}
    with open(path, "w") as fh:
        json.dump(ref, fh, indent=1)
    return ref


def fullbed_reference(a, runner, case):
    """The paper's bed's reference (reference_fullbed.json): a run at the case's OWN settings
    from the shared packing, taken from --fullbed-reference (a run folder whose fluidization
    reaches --fullbed-fluidize, e.g. the matrix's feng2004-B-1.3-di-felice-original) or run
    here. A finer run (dt/2) costs 800 000 steps of 25 000 particles, and at 1 s this bed has
    forgotten its round-off (the reduced bed's np1/np2 spread is 1.4-2.4 %): the `base` point,
    the same settings run again by the binary under study, then measures the realisation
    spread directly, and an error at or below the base point's is not a property of the
    setting."""
    path = os.path.join(a.results, "reference_fullbed.json")
    if a.fullbed_reference:
        out = os.path.abspath(a.fullbed_reference)
        source = "given run folder"
    else:
        tag = "fullbed_reference_f%g" % a.fullbed_fluidize
        out = os.path.join(a.work, tag, "run")
        rj = os.path.join(out, "run.json")
        if not (os.path.exists(rj) and json.load(open(rj)).get("status") == "completed"):
            out = runner.run(case, tag)
            if out is None:
                raise SystemExit("fullbed reference run failed")
        source = "run by workprec.py"
    run = e2e.Run(out)
    m = bed_metrics(run, FULLBED_CASE, t_end=a.fullbed_fluidize)
    keep = ("version", "git_revision", "ranks", "steps", "wall_seconds", "status")
    ref = {"case": os.path.relpath(FULLBED_CASE, ROOT), "packing": os.path.relpath(FULLBED_PACKING, ROOT),
           "settings": "own (the case's)", "fluidize_s": a.fullbed_fluidize, "run_folder": out, "source": source,
           "run_json": {k: run.info[k] for k in keep if k in run.info}, "values": m}
    with open(path, "w") as fh:
        json.dump(ref, fh, indent=1)
    print("fullbed reference (%s): %s" % (out, m), flush=True)
    return ref


# ------------------------------------------------------------------------------------------
# CSV

CSV = "points.csv"
FIXED = ["problem", "setting", "label", "physics_change", "sets", "ranks", "jobs", "repeats", "wall_s_median", "wall_s_all",
         "steps", "status", "error"]


def read_points(results):
    p = os.path.join(results, CSV)
    if not os.path.exists(p):
        return []
    return list(csv.DictReader(open(p)))


def write_points(results, rows):
    cols = list(FIXED)
    for r in rows:
        for k in r:
            if k not in cols:
                cols.append(k)
    with open(os.path.join(results, CSV), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols)
        w.writeheader()
        for r in rows:
            w.writerow(r)


def cmd_run(a):
    runner = Runner(a)
    os.makedirs(a.results, exist_ok=True)
    settings = set(a.settings.split(",")) | {"base"} if a.settings else None
    lock = threading.Lock()
    for problem in a.problems.split(","):
        case = base_case(problem, a, runner)
        pts = [p for p in points_for(problem, case, a.quick) if settings is None or p[0] in settings]
        walls = {p[1]: [] for p in pts}
        results = {}

        def one(point, rep):
            setting, label, mods, phys = point
            tag = "%s_%s" % (problem, label.replace(" ", "_").replace("=", ""))
            out = runner.run(apply(case, mods), tag)
            with lock:
                if out is None:
                    results[label] = None
                    return
                j = json.load(open(os.path.join(out, "run.json")))
                walls[label].append(float(j["wall_seconds"]))
            if rep == 0:
                vals, target = run_metrics(problem, out)
                with lock:
                    results[label] = (vals, target, int(j["steps"]))
            print("%s %-28s rep %d: wall %.1f s" % (problem, label, rep, walls[label][-1]), flush=True)
            if problem == "fullbed":  # small, and dear to make again: keep the curves
                for f in ("timeseries.csv", "run.json"):
                    shutil.copy(os.path.join(out, f), os.path.join(a.work, "%s_rep%d_%s" % (tag, rep, f)))
            shutil.rmtree(os.path.dirname(out), ignore_errors=True)

        # --jobs runs side by side: the bed's reference alongside the first round of points.
        # Each round (repeat) cycles through all points, so the load of the machine hits every
        # point alike; a point that failed is not repeated.
        with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, a.jobs)) as pool:
            ref_job = pool.submit(bed_reference, a, runner, case) if problem == "bed" else \
                pool.submit(fullbed_reference, a, runner, case) if problem == "fullbed" else None
            for rep in range(a.repeats):
                jobs = [pool.submit(one, p, rep) for p in pts if rep == 0 or results.get(p[1]) is not None]
                for j in jobs:
                    j.result()
            ref = ref_job.result() if ref_job else None
        # points.csv read again now: another invocation (another problem) may have written
        # it since this one started; only this problem's points are replaced
        rows = read_points(a.results)
        for setting, label, mods, phys in pts:
            rows = [r for r in rows if not (r["problem"] == problem and r["label"] == label)]
            r = {"problem": problem, "setting": setting, "label": label, "physics_change": int(phys),
                 "sets": sets_text(mods), "ranks": a.np, "jobs": a.jobs, "repeats": len(walls[label])}
            res = results.get(label)
            if res is None:
                r.update({"status": "failed", "wall_s_median": "", "error": ""})
            else:
                vals, target, steps = res
                if target is None:
                    target = ref["values"]
                errs = {k: abs(vals[k] / target[k] - 1) for k in vals}
                print("%s %-28s wall %.1f s (median of %d)  %s" % (
                    problem, label, statistics.median(walls[label]), len(walls[label]),
                    " ".join("%s %.3g%%" % (k, 100 * e) for k, e in errs.items())), flush=True)
                r.update({"status": "ok", "wall_s_median": "%.4g" % statistics.median(walls[label]),
                          "wall_s_all": " ".join("%.3f" % w for w in walls[label]), "steps": steps,
                          "error": "%.4g" % max(errs.values())})
                for k in vals:
                    r["val_" + k] = "%.6g" % vals[k]
                    r["ref_" + k] = "%.6g" % target[k]
                    r["err_" + k] = "%.4g" % errs[k]
            rows.append(r)
        write_points(a.results, rows)
    return 0


# ------------------------------------------------------------------------------------------
# Pareto front and plot

def pareto(rows, key="error"):
    """Rows not dominated in (wall time, error): sorted by time, each with a smaller error
    than every cheaper one."""
    ok = sorted((r for r in rows if r["status"] == "ok" and r.get(key, "") != ""),
                key=lambda r: float(r["wall_s_median"]))
    front, best = [], math.inf
    for r in ok:
        e = float(r[key])
        if e < best:
            front.append(r)
            best = e
    return front


def cmd_front(a):
    rows = read_points(a.results)
    out = []
    for problem in sorted({r["problem"] for r in rows}):
        for r in pareto([r for r in rows if r["problem"] == problem]):
            out.append(r)
    cols = list(FIXED) + sorted({k for r in out for k in r if k not in FIXED})
    with open(os.path.join(a.results, "pareto.csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols)
        w.writeheader()
        for r in out:
            w.writerow(r)
    print("pareto.csv: %d points" % len(out))
    return 0


def cmd_plot(a):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rows = read_points(a.results)
    ref = None
    rp = os.path.join(a.results, "reference_bed.json")
    if os.path.exists(rp):
        ref = json.load(open(rp))
    for problem in sorted({r["problem"] for r in rows}):
        pr = [r for r in rows if r["problem"] == problem and r["status"] == "ok"]
        keys = ["error"] + (["err_" + m for m in METRICS[problem]] if len(METRICS[problem]) > 1 else [])
        fig, axes = plt.subplots(1, len(keys), figsize=(5.2 * len(keys), 4.4), squeeze=False)
        base = [r for r in pr if r["setting"] == "base"]
        for ax, key in zip(axes[0], keys):
            for i, s in enumerate(sorted({r["setting"] for r in pr if r["setting"] != "base"})):
                rs = sorted([r for r in pr if r["setting"] == s] + base, key=lambda r: float(r["wall_s_median"]))
                ax.plot([float(r["wall_s_median"]) for r in rs], [max(float(r[key]), 1e-6) for r in rs], "o-",
                        color="C%d" % i, label=s + (" (physics change)" if s in ("youngs", "combo") else ""),
                        alpha=0.8, ms=4)
            for r in base:
                ax.plot(float(r["wall_s_median"]), max(float(r[key]), 1e-6), "k*", ms=14, label="own settings")
            fr = pareto(pr, key)
            ax.step([float(r["wall_s_median"]) for r in fr], [max(float(r[key]), 1e-6) for r in fr], "k--",
                    where="post", lw=1.2, label="Pareto front")
            if ref and "chaotic_spread" in ref and problem == "bed" and key.startswith("err_"):
                sp = ref["chaotic_spread"][key[4:]]
                ax.axhline(max(sp, 1e-6), color="grey", lw=0.8, ls=":", label="chaotic spread (np1 vs np2)")
            if problem == "fullbed" and base:  # its reference is the own settings: base = the spread
                ax.axhline(max(float(base[0][key]), 1e-6), color="grey", lw=0.8, ls=":",
                           label="realisation spread (own settings run again)")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("wall time [s] (median, %s rank)" % (pr[0]["ranks"] if pr else "?"))
            ax.set_ylabel("relative error" + ("" if key == "error" else " of " + key[4:]) +
                          (" (max over quantities)" if key == "error" and len(keys) > 1 else ""))
            ax.grid(True, which="both", alpha=0.3)
            ax.set_title("%s: %s" % (problem, "max error" if key == "error" else key[4:]))
        axes[0][0].legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(os.path.join(a.results, "workprec_%s.png" % problem), dpi=80)
        plt.close(fig)
        print("workprec_%s.png" % problem)
    return 0


def cmd_list(a):
    for problem in a.problems.split(","):
        files = {"bed": BED_CASE, "fullbed": FULLBED_CASE, "terminal": os.path.join(VER, "terminal_velocity.yaml"),
                 "restitution": os.path.join(VER, "restitution_pairs.yaml"),
                 "poiseuille": os.path.join(VER, "poiseuille_channel.yaml")}
        case = yaml.safe_load(open(files.get(problem, os.path.join(VER, problem + "_bed.yaml"))))
        for s, label, mods, phys in points_for(problem, case, a.quick):
            print("%-10s %-10s %-28s %s%s" % (problem, s, label, sets_text(mods), "  [physics change]" if phys else ""))
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("cmd", choices=("run", "reference", "front", "plot", "all", "list"))
    ap.add_argument("--problems", default="bed,packed,fluidized,terminal,restitution,poiseuille")
    ap.add_argument("--settings", default="", help="comma list of: dt,coupling,cells,voidage,rtol,skin,youngs,combo")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--np", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=1,
                    help="runs side by side (wall times then include the sharing of the machine; "
                         "the CSV records it)")
    ap.add_argument("--quick", action="store_true", help="a shorter list of points (QUICK)")
    ap.add_argument("--spread", action="store_true",
                    help="bed reference: also run it on 2 ranks to measure the chaotic spread")
    ap.add_argument("--bed-fluidize", type=float, default=0.35)
    ap.add_argument("--fullbed-fluidize", type=float, default=1.0,
                    help="fullbed: seconds of gas from the shared packing (the Lacey index at this time)")
    ap.add_argument("--fullbed-reference", default="",
                    help="fullbed: a run folder of the case's own settings from the shared packing whose "
                         "fluidization reaches --fullbed-fluidize (else that run is made here)")
    ap.add_argument("--rerun", action="store_true",
                    help="reference: run it again even if its run folder in --work is complete")
    ap.add_argument("--ccdm", default=os.path.join(ROOT, "build", "bin", "ccdm"))
    ap.add_argument("--mpiexec", default="mpirun")
    ap.add_argument("--work", default="/tmp/ccdm_workprec")
    ap.add_argument("--results", default=RESULTS)
    a = ap.parse_args()
    a.ccdm = os.path.abspath(a.ccdm)
    a.work = os.path.abspath(a.work)
    if a.cmd == "list":
        return cmd_list(a)
    if a.cmd == "reference":
        runner = Runner(a)
        os.makedirs(a.results, exist_ok=True)
        bed_reference(a, runner, base_case("bed", a, runner), force=True, rerun=a.rerun)
        return 0
    if a.cmd in ("run", "all"):
        cmd_run(a)
    if a.cmd in ("front", "all"):
        cmd_front(a)
    if a.cmd in ("plot", "all"):
        cmd_plot(a)
    return 0


if __name__ == "__main__":
    sys.exit(main())
