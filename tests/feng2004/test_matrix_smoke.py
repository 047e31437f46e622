#!/usr/bin/python3
"""The Feng & Yu matrix chain end to end on tiny beds (tools/feng2004_matrix.py --smoke):

0. a matrix case whose bed differs from the settle case is refused (exit 2);
1. the shared settle run, then --time-limit 0 (starts nothing, exit 3), then two matrix cases
   side by side (--jobs 2, 1 rank each) with SIGTERM to the driver once both have written 15
   timeseries rows: the driver stops both (exit 3), each with a checkpoint;
2. tools/feng2004_figures.py on those partial runs: a summary row per run, with the time
   reached below the total;
3. the driver again: both runs continue from their newest checkpoint (--restart) and complete;
   the timeseries has no gap or repeated row across the restart; each run started from the
   settle run's final packing (its first snapshot holds the settle run's last positions), with
   the gas on at t = 0 (no settle phase);
2b. --freeze-now on one partial run: the freeze phase from its newest checkpoint in
   RUN/freeze_at_<T>s, the run folder otherwise untouched; the figures read that profile;
4. the driver a third time: nothing to do (completed runs are skipped), exit 0;
5. the figures and the summary from the completed runs.

    test_matrix_smoke.py --ccdm BUILD/bin/ccdm --launcher 'mpiexec --oversubscribe -np {ranks}' --work DIR
"""
import argparse
import csv
import glob
import json
import os
import shutil
import signal
import subprocess
import sys
import time

import h5py
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DRIVER = os.path.join(ROOT, "tools", "feng2004_matrix.py")
FIGURES = os.path.join(ROOT, "tools", "feng2004_figures.py")
CASES = ["feng2004-A-1.3", "feng2004-B-1.3"]
TOTAL = 0.08  # --smoke: fluidize 0.06 s + freeze 0.02 s
failures = []


def check(ok, what):
    print(("  ok    " if ok else "  FAIL  ") + what, flush=True)
    if not ok:
        failures.append(what)
    return ok


def require(ok, what, text=""):
    if not check(ok, what):
        if text:
            print(text)
        finish()


def finish():
    print(f"{'FAILED' if failures else 'passed'}: {len(failures)} failure(s)")
    sys.exit(1 if failures else 0)


def run(cmd, what):
    t0 = time.time()
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    print(f"--- {what} ({time.time() - t0:.1f} s wall, exit {r.returncode}): {' '.join(cmd)}\n{r.stdout.rstrip()}",
          flush=True)
    return r


def run_json(path):
    with open(os.path.join(path, "run.json")) as f:
        return json.load(f)


def timeseries(path):
    with open(os.path.join(path, "timeseries.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    return np.array([float(r["time"]) for r in rows]), [r["phase"] for r in rows]


def snapshots(path):
    out = []
    for f in glob.glob(os.path.join(path, "particles_*.h5")):
        with h5py.File(f, "r") as h:
            out.append((float(np.ravel(h.attrs["time"])[0]), f))
    return sorted(out)


def positions(f):
    with h5py.File(f, "r") as h:
        ids = np.asarray(h["id"])
        x = np.asarray(h["position"])
    return x[np.argsort(ids)]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ccdm", required=True)
    ap.add_argument("--launcher", required=True)
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    out = os.path.join(a.work, "runs")
    base = ["/usr/bin/python3", DRIVER, "--smoke", "--ccdm", a.ccdm, "--launcher", a.launcher, "--out", out]
    only = [x for c in CASES for x in ("--only", c)]

    # 0. a matrix case whose bed differs from the settle case's is refused (the packing would not fit)
    bad = os.path.join(a.work, "bad_cases")
    os.makedirs(bad)
    src = os.path.join(ROOT, "cases", "feng2004")
    shutil.copy(os.path.join(src, "feng2004-settle.yaml"), bad)
    with open(os.path.join(src, "feng2004-B-1.3.yaml")) as f:
        text = f.read()
    with open(os.path.join(bad, "feng2004-B-1.3.yaml"), "w") as f:
        f.write(text.replace("count: 2777", "count: 2700"))
    r = run(["/usr/bin/python3", DRIVER, "--cases", bad, "--list"], "a case with another bed")
    check(r.returncode == 2 and "feng2004-B-1.3.yaml: species differ" in r.stdout,
          "a matrix case with other species counts than the settle case: exit 2, named")
    r = run(["/usr/bin/python3", DRIVER, "--out", out, "--task", "99", "--only", CASES[0]], "--task out of range")
    check(r.returncode == 2, "--task beyond the selected cases: exit 2")

    # 1. settle, then the two cases, stopped by a SIGTERM to the driver
    r = run(base + ["--settle-only", "--settle-ranks", "1"], "settle")
    require(r.returncode == 0, "settle run: driver exit 0", )
    settle = os.path.join(out, "settle")
    require(run_json(settle)["status"] == "completed", "settle run completed")
    ck = sorted(glob.glob(os.path.join(settle, "checkpoint_*.h5")))
    require(len(ck) >= 1, f"settle run left a checkpoint ({len(ck)})")
    r = run(base + only + ["--time-limit", "0"], "matrix, --time-limit 0")
    check(r.returncode == 3 and "starts" not in r.stdout, f"--time-limit 0: nothing started, exit 3 (got {r.returncode})")
    cmd = base + only + ["--jobs", "2", "--ranks", "1"]
    print("--- matrix, SIGTERM to the driver after 15 rows of each run:", " ".join(cmd), flush=True)
    t0 = time.time()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    rows = [0] * len(CASES)
    while time.time() - t0 < 60 and proc.poll() is None and min(rows) < 15:
        for k, c in enumerate(CASES):
            try:
                with open(os.path.join(out, c, "timeseries.csv")) as f:
                    rows[k] = sum(1 for _ in f) - 1
            except OSError:
                rows[k] = 0
        time.sleep(0.05)
    require(proc.poll() is None, f"driver still running when both runs have 15 rows ({rows})")
    proc.send_signal(signal.SIGTERM)
    text = proc.communicate(timeout=60)[0]
    print(f"({time.time() - t0:.1f} s wall, exit {proc.returncode})\n{text.rstrip()}", flush=True)
    check(proc.returncode == 3, f"driver stopped by SIGTERM exits 3 (got {proc.returncode})")
    check("settle run first" not in text, "the completed settle run is not run again")
    for c in CASES:
        p = os.path.join(out, c)
        st = run_json(p)["status"]
        require("stopped by signal 15" in st, f"{c}: stopped by SIGTERM with a checkpoint (status '{st}')")
        require(glob.glob(os.path.join(p, "checkpoint_*.h5")), f"{c}: has a checkpoint")
    r = run(["/usr/bin/python3", DRIVER, "--smoke", "--out", out, "--status"] + only, "status")
    check(r.returncode == 0 and r.stdout.count("resumable") == 2, "status table: both runs resumable")

    # 2. the figures tool on the partial runs
    figs = os.path.join(a.work, "figures_partial")
    r = run(["/usr/bin/python3", FIGURES, out, "--out", figs, "--no-figure9", "--times", "0", "0.01", "0.5"],
            "figures of the partial runs")
    check(r.returncode == 0, "figures of partial runs: exit 0")
    with open(os.path.join(figs, "summary.csv"), newline="") as f:
        rows = {r["case"]: r for r in csv.DictReader(f)}
    check(sorted(rows) == sorted(CASES), f"partial summary: one row per run ({sorted(rows)})")
    for c in CASES:
        if c in rows:
            t = float(rows[c]["t_reached"])
            check(0 < t < TOTAL - 1e-3, f"{c}: partial summary time reached {t} s < {TOTAL} s")

    # 2b. the frozen bed of a partial run, from its newest checkpoint (--freeze-now), the run untouched
    c0 = os.path.join(out, CASES[0])
    ck0 = sorted(glob.glob(os.path.join(c0, "checkpoint_*.h5")))
    before = sorted(os.listdir(c0))
    r = run(base + ["--only", CASES[0], "--freeze-now"], "--freeze-now on a partial run")
    check(r.returncode == 0, f"--freeze-now: exit 0 (got {r.returncode})")
    fz = glob.glob(os.path.join(c0, "freeze_at_*s"))
    require(len(fz) == 1, f"--freeze-now: one freeze folder in the run folder ({fz})")
    fz = fz[0]
    step = int(os.path.basename(ck0[-1])[len("checkpoint_"):-3])
    check(os.path.basename(fz) == f"freeze_at_{step * 1e-5:.6g}s",
          f"freeze folder named by the newest checkpoint's time after gas on ({os.path.basename(fz)}, step {step})")
    j = run_json(fz)
    check(j["status"] == "completed" and os.path.basename(ck0[-1]) in j["case"] and "name: freeze" in j["case"]
          and "fluidize" not in j["case"], "freeze run: completed, from the run's newest checkpoint, freeze phase only")
    t, ph = timeseries(fz)
    check(set(ph) == {"freeze"} and abs(t[-1] - 0.02) < 1e-6, f"freeze run: 0.02 s of the freeze phase ({t[-1]} s)")
    check(os.path.exists(os.path.join(fz, "profile_freeze.csv")), "freeze run: profile_freeze.csv written")
    x_ck = positions(snapshots(fz)[0][1])
    with h5py.File(ck0[-1], "r") as h:
        ids = np.asarray(h["particles/id"])
        x_run = np.asarray(h["particles/position"])[np.argsort(ids)]
    check(x_ck.shape == x_run.shape and np.allclose(x_ck, x_run, atol=1e-12),
          "freeze run: its first snapshot holds the checkpoint's positions")
    check(sorted(os.listdir(c0)) == sorted(before + [os.path.basename(fz)]),
          "--freeze-now leaves the run folder's own files as they were")
    r = run(base + ["--only", CASES[0], "--freeze-now"], "--freeze-now again")
    check(r.returncode == 0 and "starts" not in r.stdout, "--freeze-now again on the same checkpoint: nothing started")
    figs = os.path.join(a.work, "figures_frozen")
    r = run(["/usr/bin/python3", FIGURES, out, "--out", figs, "--no-figure9", "--times", "0"], "figures with a freeze")
    with open(os.path.join(figs, "summary.csv"), newline="") as f:
        rows = {r["case"]: r for r in csv.DictReader(f)}
    fa = float(rows.get(CASES[0], {}).get("frozen_at_s") or "nan")
    fb = float(rows.get(CASES[0], {}).get("frozen_flotsam_bottom") or "nan")
    check(r.returncode == 0 and abs(fa - step * 1e-5) < 1e-6 * fa and 0 <= fb <= 1,
          f"summary of a partial run: the frozen profile of its freeze folder (frozen_at_s {fa}, bottom {fb})")
    check(not (rows.get(CASES[1], {}).get("frozen_at_s") or ""), f"{CASES[1]}: no frozen profile yet")

    # 3. continue both from their checkpoints
    r = run(base + only + ["--jobs", "2", "--ranks", "1"], "matrix, continued")
    check(r.returncode == 0, f"continued matrix: driver exit 0 (got {r.returncode})")
    packing = ck[-1]
    settle_last = positions(snapshots(settle)[-1][1])
    for c in CASES:
        p = os.path.join(out, c)
        check(f"{c}: continues from checkpoint_" in r.stdout, f"{c}: continued from its checkpoint")
        j = run_json(p)
        check(j["status"] == "completed", f"{c}: completed after the restart ({j['status']})")
        check(bool(j.get("restarted_from")), f"{c}: run.json names the checkpoint it restarted from")
        check(abs(j["simulated_time"] - TOTAL) < 1e-6, f"{c}: simulated time {j['simulated_time']} = {TOTAL} s")
        t, ph = timeseries(p)
        dt = np.diff(t)
        check(len(t) > 70 and np.all(dt > 0) and np.max(dt) < 1.5e-3 + 1e-9,
              f"{c}: timeseries strictly increasing without gaps across the restart ({len(t)} rows, "
              f"largest step {np.max(dt):.4g} s)")
        check(ph[0] == "fluidize" and "settle" not in ph and ph[-1] == "freeze",
              f"{c}: phases fluidize then freeze, gas on at t = 0 (first row {ph[0]} at {t[0]} s)")
        check(os.path.exists(os.path.join(p, "profile_freeze.csv")), f"{c}: profile_freeze.csv written")
        with open(os.path.join(p, "sittings.csv"), newline="") as f:
            sit = list(csv.DictReader(f))
        check([r["result"] for r in sit] == ["stopped", "completed"] and float(sit[1]["sim_time_from"]) > 0
              and abs(float(sit[1]["sim_time_to"]) - TOTAL) < 1e-6,
              f"{c}: sittings.csv: a stopped sitting, then one continuing from t > 0 to the end "
              f"({[(r['result'], r['sim_time_from'], r['sim_time_to']) for r in sit]})")
        case = j["case"]
        check("method: checkpoint" in case and os.path.basename(packing) in case,
              f"{c}: the resolved case inserts from the settle checkpoint {os.path.basename(packing)}")
        first = snapshots(p)[0]
        x0 = positions(first[1])
        check(first[0] == 0.0 and x0.shape == settle_last.shape and np.allclose(x0, settle_last, atol=1e-12),
              f"{c}: first snapshot (t = {first[0]}) holds the settled packing ({x0.shape[0]} particles)")

    # 4. nothing left to do
    r = run(base + only + ["--jobs", "2"], "matrix, all completed")
    check(r.returncode == 0 and "starts" not in r.stdout and "continues" not in r.stdout,
          "a third run of the driver starts nothing and exits 0")

    # 5. figures and summary of the completed runs
    figs = os.path.join(a.work, "figures")
    r = run(["/usr/bin/python3", FIGURES, out, "--out", figs, "--no-figure9", "--times", "0", "0.04", "0.06",
             "--window", "0.03", "--lacey-at", "0.03", "0.06"], "figures")
    check(r.returncode == 0, "figures: exit 0")
    for name in ["flow_A_di-felice-feng2004.png", "flow_B_di-felice-feng2004.png",
                 "pressure_drop_di-felice-feng2004.png", "lacey_di-felice-feng2004.png",
                 "force_over_weight_di-felice-feng2004.png", "profiles_di-felice-feng2004.png", "summary.md"]:
        f = os.path.join(figs, name)
        check(os.path.exists(f) and os.path.getsize(f) > 1000, f"figures: {name} written")
    with open(os.path.join(figs, "summary.csv"), newline="") as f:
        rows = {r["case"]: r for r in csv.DictReader(f)}
    for c in CASES:
        row = rows.get(c, {})
        t = float(row.get("t_reached") or "nan")
        check(abs(t - TOTAL) < 1e-6, f"{c}: summary time reached {t} s = {TOTAL} s")
        dp = float(row.get("dp_mean") or "nan")
        check(dp > 0, f"{c}: summary mean pressure drop {dp} Pa > 0")
        m = float(row.get("M_0.06s") or "nan")
        check(0 <= m <= 1.05, f"{c}: summary Lacey index at 0.06 s {m} in [0, 1]")
        w = float(row.get("wall_s") or "nan")
        check(w > 0, f"{c}: summary wall seconds over both sittings {w} > 0")
        fb, ft = float(row.get("frozen_flotsam_bottom") or "nan"), float(row.get("frozen_flotsam_top") or "nan")
        check(0 <= fb <= 1 and 0 <= ft <= 1, f"{c}: frozen-bed flotsam fractions bottom {fb}, top {ft} in [0, 1]")
        fa = float(row.get("frozen_at_s") or "nan")
        check(abs(fa - 0.06) < 1e-9, f"{c}: the completed run's own frozen profile, at the end of fluidization ({fa})")
    finish()


if __name__ == "__main__":
    main()
