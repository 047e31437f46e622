#!/usr/bin/python3
"""fluidization_curve.py: the pressure drop of a bed against the gas velocity, as the inlet
velocity is raised slowly from 0 (and, with --down, lowered again), and the minimum
fluidization velocity read off it, for each Di Felice reading (or any --set variants).

    tools/fluidization_curve.py [--case cases/feng2004/reduced.yaml] [--variants original feng2004]
                                [--u-start 0] [--u-max 1.6] [--ramp 1.6] [--settle 0.15] [--down]
                                [--fit 0.1 0.6] [--smooth 0.05] [--csv-every 5]
                                [--ranks 1] [--ccdm EXE] [--work DIR] [--out DIR]
                                [--set KEY=VALUE]... [--plot-only]

Each variant is one ccdm run of the case: its own settle phase (gas off, --settle s, the
case's random packing), then one phase whose inlet velocity rises linearly from 0 to --u-max
over --ramp s (the phase key inlet_ramp), and with --down a second one back to 0.05 m/s over
--ramp s. --u-start U0 first brings the inlet to U0 (0.05 s) and rises from there; --settle 0
drops the settle phase (for a case started from a packing: --set 'insertion={method: file, ...}').
A variant is a Di Felice form (`original`, `feng2004`: gas.di_felice_form) or
NAME:KEY=VALUE[,KEY=VALUE] (for example `ergun:gas.drag=ergun-wen-yu`; commas inside brackets
belong to the value).

From timeseries.csv (pressure_drop: bottom cell layer minus top cell layer) and the inlet
velocity of each row (from the ramp), smoothed over --smooth m/s of velocity, it reports:
  - W/A, the bed's buoyant weight over the cross-section (feng2004_figures.Run.weight_per_area:
    the counts, diameters and densities of the resolved case in run.json);
  - the plateau: the median of the smoothed pressure drop over the last quarter of the rise
    (in velocity);
  - U_mf by intersection, the usual reading of a fluidization curve: the packed-bed branch
    fitted as a U + b U^2 (the Ergun form) over --fit LO HI m/s (default 0.1-0.6, where every
    bed here is packed), and intersected with the plateau; on the rise and, with --down, on the way down
    (the defluidization curve: the bed as the gas left it, the usual measurement);
  - U_mf by crossing: the first velocity at which the smoothed pressure drop on the rise
    reaches 97 % of the plateau;
  - the pressure drop over W/A at 1.2, 1.3, 1.4 and 1.6 m/s on the rise;
and writes DIR/fluidization_curve.csv (U, pressure drop, smoothed, per variant and branch; every
--csv-every-th timeseries row),
DIR/fluidization_curve.json (the numbers above) and DIR/fluidization_curve.png (pressure drop
over W/A against U, with the Cheung estimates of the Feng & Yu mixture's U_mf under the two Di
Felice readings, PHYSICS.md 5.3, for reference). Prints the table.
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import feng2004_figures  # noqa: E402  (Run: a run folder's case, timeseries and W/A)

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
TARGETS = os.path.join(ROOT, "tests", "data", "reference", "targets.json")
LOW_U = 0.05  # the end of the way down (an inlet velocity > 0)


def split_top(text):
    """Split at the commas outside brackets and braces."""
    parts, depth, cur = [], 0, ""
    for ch in text:
        depth += ch in "[{"
        depth -= ch in "]}"
        if ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
        else:
            cur += ch
    return [p for p in parts + [cur] if p]


def parse_variant(v):
    if ":" in v:
        name, sets = v.split(":", 1)
        return name, split_top(sets)
    return v, ["gas.di_felice_form=" + v]


START_S = 0.05  # with --u-start: the phase that brings the inlet to it (ramped over 0.02 s)


def phases(a):
    ph = [{"name": "settle", "duration": a.settle, "gas": "off"}] if a.settle > 0 else []
    if a.u_start > 0:
        ph.append({"name": "start", "duration": START_S, "inlet_velocity": a.u_start, "inlet_ramp": 0.02})
    ph.append({"name": "rise", "duration": a.ramp, "inlet_velocity": a.u_max, "inlet_ramp": a.ramp})
    if a.down:
        ph.append({"name": "fall", "duration": a.ramp, "inlet_velocity": LOW_U, "inlet_ramp": a.ramp})
    return "phases=" + json.dumps(ph).replace('"', "")


def run_variant(a, name, sets):
    out = os.path.join(a.work, name)
    cmd = []
    if a.ranks > 1:
        cmd += ["mpirun", "--oversubscribe", "-np", str(a.ranks)]
    cmd += [a.ccdm, "run", a.case, "--out", out, "--quiet", "--set", phases(a),
            "--set", "output.snapshot_every=0", "--set", "output.checkpoint_every=0"]
    for s in sets + a.set:
        cmd += ["--set", s]
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
    t0 = time.time()
    print("fluidization_curve: %s: %s" % (name, " ".join(cmd)), flush=True)
    r = subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if r.returncode != 0:
        sys.exit("fluidization_curve: %s failed (exit %d):\n%s" % (name, r.returncode, r.stdout[-3000:]))
    print("fluidization_curve: %s done in %.0f s" % (name, time.time() - t0), flush=True)
    return out


def smooth(u, p, width):
    """Mean of p over a window of +-width/2 in u (u monotone)."""
    out = np.empty_like(p)
    j0 = j1 = 0
    n = len(u)
    s = 0.0
    for i in range(n):
        while j1 < n and abs(u[j1] - u[i]) <= width / 2:
            s += p[j1]
            j1 += 1
        while abs(u[j0] - u[i]) > width / 2:
            s -= p[j0]
            j0 += 1
        out[i] = s / (j1 - j0)
    return out


def intersect(u, p, plateau, fit):
    """Least-squares a U + b U^2 over fit[0] <= U <= fit[1]; the U > 0 where it equals the plateau."""
    m = (u >= fit[0]) & (u <= fit[1])
    if m.sum() < 10:
        return None, None
    A = np.stack([u[m], u[m] ** 2], axis=1)
    (ca, cb), *_ = np.linalg.lstsq(A, p[m], rcond=None)
    if abs(cb) < 1e-12:
        x = plateau / ca
    else:
        disc = ca * ca + 4 * cb * plateau
        if disc < 0:
            return None, [float(ca), float(cb)]
        x = (-ca + math.sqrt(disc)) / (2 * cb)
    return float(x), [float(ca), float(cb)]


def analyse(a, name, out):
    run = feng2004_figures.Run(out)  # the resolved case, the timeseries, W/A
    if run.ts is None:
        sys.exit("fluidization_curve: %s: no timeseries.csv in %s" % (name, out))
    wa = run.weight_per_area()
    phase = np.array(run.ts["phase"])
    keep = np.isin(phase, ("rise", "fall")) & np.isfinite(run.ts["pressure_drop"])
    t, dp, ph = run.ts["time"][keep], run.ts["pressure_drop"][keep], phase[keep]
    res = {"variant": name, "weight_over_area_Pa": wa, "run_wall_seconds": run.info.get("wall_seconds")}
    branches = {}
    t_rise0 = a.settle + (START_S if a.u_start > 0 else 0.0)
    for br in ("rise", "fall"):
        m = ph == br
        if not m.any():
            continue
        tb = t[m]
        if br == "rise":
            u = a.u_start + (a.u_max - a.u_start) * np.minimum(1.0, (tb - t_rise0) / a.ramp)
        else:
            u = a.u_max + (LOW_U - a.u_max) * np.minimum(1.0, (tb - t_rise0 - a.ramp) / a.ramp)
        order = np.argsort(u)
        branches[br] = (u, dp[m], smooth(u[order], dp[m][order], a.smooth)[np.argsort(order)])
    u, p, ps = branches["rise"]
    last = u >= a.u_start + 0.75 * (a.u_max - a.u_start)
    plateau = float(np.median(ps[last]))
    res["plateau_Pa"] = plateau
    res["plateau_over_weight"] = plateau / wa
    above = np.nonzero(ps >= 0.97 * plateau)[0]
    res["umf_rise_crossing"] = float(u[above[0]]) if len(above) else None
    res["umf_rise"], res["packed_fit_rise"] = intersect(u, ps, plateau, a.fit)
    res["dp_over_weight_at"] = {}
    for uq in (1.2, 1.3, 1.4, 1.6):
        if a.u_start <= uq <= a.u_max:
            k = int(np.argmin(np.abs(u - uq)))
            res["dp_over_weight_at"]["%.1f" % uq] = float(ps[k] / wa)
    if "fall" in branches:
        uf, pf, pfs = branches["fall"]
        res["umf_fall"], res["packed_fit_fall"] = intersect(uf, pfs, plateau, a.fit)
    return res, branches


def plot(a, results, curves):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4.5))
    colors = ["C0", "C3", "C2", "C1", "C4"]
    for k, (res, br) in enumerate(zip(results, curves)):
        c = colors[k % len(colors)]
        wa = res["weight_over_area_Pa"]
        for name, (u, p, ps) in br.items():
            o = np.argsort(u)
            ax.plot(u[o], ps[o] / wa, color=c, ls="-" if name == "rise" else "--",
                    label="%s, %s" % (res["variant"], "rising U" if name == "rise" else "falling U"))
        ax.axhline(res["plateau_over_weight"], color=c, lw=0.6, ls=":")
        for key, ls in (("rise", ":"), ("fall", "-.")):
            fit, umf = res.get("packed_fit_" + key), res.get("umf_" + key)
            if fit and umf:
                uu = np.linspace(0, umf, 50)
                ax.plot(uu, (fit[0] * uu + fit[1] * uu * uu) / wa, color=c, lw=0.6, ls=ls)
                ax.plot([umf], [res["plateau_over_weight"]], "o", color=c, ms=4)
    ax.axhline(1.0, color="k", lw=0.8)
    try:
        mix = json.load(open(TARGETS))["umf"]
        for key, lab in (("mixture_cheung_DiFelice_C2", "Cheung U_mf, original (C2)"),
                         ("mixture_cheung_DiFelice_C1", "Cheung U_mf, feng2004 (C1)")):
            if a.u_start <= mix[key] <= a.u_max:
                ax.axvline(mix[key], color="0.5", lw=0.8, ls="-.")
                ax.text(mix[key], 0.05, " " + lab, rotation=90, fontsize=7, color="0.4", va="bottom")
    except (OSError, KeyError):
        pass
    ax.set_xlabel("superficial gas velocity U (m/s)")
    ax.set_ylabel("pressure drop / (W/A)")
    ax.set_ylim(0, 1.6)
    ax.set_xlim(a.u_start, a.u_max)
    ax.set_title("fluidization curve: %s" % os.path.basename(a.case), fontsize=10)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    path = os.path.join(a.out, "fluidization_curve.png")
    fig.savefig(path, dpi=110)
    return path


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--case", default=os.path.join(ROOT, "cases", "feng2004", "reduced.yaml"))
    ap.add_argument("--variants", nargs="+", default=["original", "feng2004"])
    ap.add_argument("--u-max", type=float, default=1.6)
    ap.add_argument("--ramp", type=float, default=1.6, help="seconds of each ramp")
    ap.add_argument("--settle", type=float, default=0.15, help="settle seconds (0: none)")
    ap.add_argument("--u-start", type=float, default=0.0, help="velocity the rise starts from")
    ap.add_argument("--fit", type=float, nargs=2, default=[0.1, 0.6], metavar=("LO", "HI"),
                    help="velocity range of the packed-bed fit (m/s)")
    ap.add_argument("--down", action="store_true", help="also lower the velocity again")
    ap.add_argument("--smooth", type=float, default=0.05, help="smoothing window in m/s")
    ap.add_argument("--csv-every", type=int, default=5, help="write every Nth timeseries row to the CSV")
    ap.add_argument("--ranks", type=int, default=1)
    ap.add_argument("--ccdm", default=os.environ.get("CCDM", os.path.join(ROOT, "build", "bin", "ccdm")))
    ap.add_argument("--work", default=os.path.join(ROOT, "runs", "fluidization_curve"))
    ap.add_argument("--out", default=None, help="results folder (WORK)")
    ap.add_argument("--set", action="append", default=[], help="extra ccdm --set for every run")
    ap.add_argument("--plot-only", action="store_true", help="analyse existing runs in WORK")
    a = ap.parse_args()
    a.out = a.out or a.work
    os.makedirs(a.out, exist_ok=True)
    results, curves = [], []
    for v in a.variants:
        name, sets = parse_variant(v)
        out = os.path.join(a.work, name) if a.plot_only else run_variant(a, name, sets)
        res, br = analyse(a, name, out)
        results.append(res)
        curves.append(br)
    with open(os.path.join(a.out, "fluidization_curve.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["variant", "branch", "u", "pressure_drop", "pressure_drop_smoothed", "over_weight"])
        for res, br in zip(results, curves):
            for name, (u, p, ps) in br.items():
                for i in range(0, len(u), a.csv_every):
                    w.writerow([res["variant"], name, "%.5f" % u[i], "%.3f" % p[i], "%.3f" % ps[i],
                                "%.5f" % (ps[i] / res["weight_over_area_Pa"])])
    summary = {"case": os.path.relpath(a.case, ROOT), "u_start": a.u_start, "u_max": a.u_max, "ramp_s": a.ramp,
               "settle_s": a.settle, "fit_m_per_s": a.fit,
               "smooth_m_per_s": a.smooth, "results": results,
               "command": " ".join([os.path.relpath(sys.argv[0], ROOT)] + sys.argv[1:])}
    with open(os.path.join(a.out, "fluidization_curve.json"), "w") as f:
        json.dump(summary, f, indent=1)
    png = plot(a, results, curves)
    print("%-12s %9s %9s %9s %9s %9s  %s" % ("variant", "W/A Pa", "plateau", "U_mf up", "(crossing)", "U_mf down",
                                            "dp/(W/A) at U, rising"))
    fmt = lambda x: "%.3f" % x if x else "-"  # noqa: E731
    for r in results:
        print("%-12s %9.1f %9.3f %9s %9s %9s  %s" % (
            r["variant"], r["weight_over_area_Pa"], r["plateau_over_weight"],
            fmt(r.get("umf_rise")), fmt(r.get("umf_rise_crossing")), fmt(r.get("umf_fall")),
            " ".join("%s: %.3f" % kv for kv in r["dp_over_weight_at"].items())))
    print("fluidization_curve: wrote %s, fluidization_curve.csv, fluidization_curve.json" % png)


if __name__ == "__main__":
    main()
