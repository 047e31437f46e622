#!/usr/bin/python3
"""bench_gas_share.py: the gas step's and the coupling's cost against the DEM step in the
paper's fluidized bed, state by state (issues 4 and 5).

    tools/bench_gas_share.py [--ccdm EXE] [--case cases/feng2004/feng2004-B-1.6-di-felice-original.yaml]
                             [--packing cases/feng2004/feng2004-settled.csv] [--fluidize 0.5]
                             [--every 0.05] [--steps 1500] [--repeats 3] [--ranks 1] [--work /tmp/bench_gas_share]
                             [--out tools/results/gas_share]

1. Fluidizes the stored settled packing (25 000 spheres, 20 x 1 x 80 cells, the gas every DEM
   step as in the paper) for --fluidize seconds on one rank, with a checkpoint every --every
   seconds (the bed at rest, its first lift, its collapse, then bubbling).
2. From each checkpoint runs --steps steps again (`--restart`, one rank), --repeats times,
   (--ranks N: on N ranks) and reads run.json's timers (on several ranks the largest over the
   ranks): gas / DEM and coupling / DEM, DEM = contact + neighbor +
   integrate (the gas timer is the whole GasSolver::step: input exchange and checks, face
   voidage, predictor, matrix, KSP, correction, the cell fields handed to the coupling).
   Ratios within one run are what count: the machine's speed drifts between runs, the
   ratio much less.
Writes a table (OUT.txt) and the numbers (OUT.json): per state the median of the repeats,
and the largest and the median over the states.
The default 0.5 s is the bed's start-up (at rest, first lift as a plug, collapse); the
developed bubbling bed's DEM step also varies 2x from state to state, so for a bed-wide view
use e.g. --fluidize 3.0 --every 0.1 (30 states; about 25 minutes to make them on one core,
kept in --work for later runs; tools/results/gas_share_3s.txt).
"""
import argparse
import glob
import json
import os
import shutil
import statistics
import subprocess
import sys

import h5py

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def run(cmd, log):
    env = dict(os.environ)
    env.update({"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"})
    with open(log, "w") as f:
        p = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT, env=env)
    if p.returncode != 0:
        sys.exit(f"failed ({p.returncode}): {' '.join(cmd)}; see {log}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ccdm", default=os.path.join(ROOT, "build", "bin", "ccdm"))
    ap.add_argument("--case", default=os.path.join(ROOT, "cases", "feng2004", "feng2004-B-1.6-di-felice-original.yaml"))
    ap.add_argument("--packing", default=os.path.join(ROOT, "cases", "feng2004", "feng2004-settled.csv"))
    ap.add_argument("--velocity", type=float, default=1.6)
    ap.add_argument("--fluidize", type=float, default=0.5)
    ap.add_argument("--every", type=float, default=0.05)
    ap.add_argument("--steps", type=int, default=1500)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--ranks", type=int, default=1,
                    help="ranks of the timed runs (mpirun -np N --bind-to core; the states are made on one rank)")
    ap.add_argument("--work", default="/tmp/bench_gas_share")
    ap.add_argument("--out", default=os.path.join(HERE, "results", "gas_share"))
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    dt = 2.5e-6

    # ccdm keeps the last two checkpoints of a run folder: the bed is advanced in segments of
    # --every seconds (each a restart of the previous segment's checkpoint), and each state's
    # checkpoint is copied aside.
    sdir = os.path.join(a.work, "states")
    os.makedirs(sdir, exist_ok=True)
    n_states = int(round(a.fluidize / a.every))
    prev = None
    for k in range(1, n_states + 1):
        have = glob.glob(os.path.join(sdir, f"state_{k:03d}", "checkpoint_*.h5"))
        if have:
            prev = have[0]
            continue
        seg = os.path.join(a.work, f"segment_{k:03d}")
        shutil.rmtree(seg, ignore_errors=True)
        print(f"fluidizing the stored packing: {(k - 1) * a.every:.3f} -> {k * a.every:.3f} s (one rank) ...", flush=True)
        cmd = [a.ccdm, "run", a.case, "--out", seg, "--quiet",
               "--set", f"phases=[{{name: fluidize, duration: {k * a.every + 10 * dt}, inlet_velocity: {a.velocity}}}]",
               "--set", f"output.checkpoint_every={a.every}", "--set", "output.snapshot_every=100"]
        cmd += ["--restart", prev] if prev else ["--set", f"insertion={{method: file, file: {a.packing}}}"]
        run(cmd, seg + ".log")
        mid = None
        for ck in sorted(glob.glob(os.path.join(seg, "checkpoint_*.h5"))):
            with h5py.File(ck, "r") as h:
                if int(h["state"].attrs["phase_index"]) == 0:
                    mid = ck
        if mid is None:
            sys.exit(f"segment {k}: no checkpoint inside the phase in {seg}")
        os.makedirs(os.path.join(sdir, f"state_{k:03d}"), exist_ok=True)
        prev = shutil.copy(mid, os.path.join(sdir, f"state_{k:03d}", os.path.basename(mid)))
        shutil.rmtree(seg, ignore_errors=True)
    ckpts = sorted(glob.glob(os.path.join(sdir, "state_*", "checkpoint_*.h5")))[:n_states]
    states = []
    for ck in ckpts:
        with h5py.File(ck, "r") as h:
            t0 = float(h["state"].attrs["time_in_phase"])
            phase = int(h["state"].attrs["phase_index"])
        if phase != 0:
            continue
        rows = []
        for r in range(a.repeats):
            out = os.path.join(a.work, f"t{t0:.3f}_r{r}")
            shutil.rmtree(out, ignore_errors=True)
            launch = []
            if a.ranks > 1:
                launch = ["mpirun", "-np", str(a.ranks), "--bind-to", "core"]
                if a.ranks > (os.cpu_count() or 1):
                    launch = ["mpirun", "-np", str(a.ranks), "--oversubscribe", "--bind-to", "none"]
            run(launch + [a.ccdm, "run", a.case, "--out", out, "--quiet", "--restart", ck,
                          "--set", f"phases=[{{name: fluidize, duration: {t0 + a.steps * dt}, inlet_velocity: {a.velocity}}}]",
                          "--set", "output.checkpoint_every=0", "--set", "output.snapshot_every=100"], out + ".log")
            with open(os.path.join(out, "run.json")) as f:
                j = json.load(f)
            t = j["timers"]
            dem = t["contact"] + t["neighbor"] + t["integrate"]
            rows.append({"gas_over_dem": t["gas"] / dem, "coupling_over_dem": t["coupling"] / dem,
                         "dem_ms_per_step": 1e3 * dem / a.steps, "gas_ms_per_step": 1e3 * t["gas"] / a.steps,
                         "ksp_iterations_per_step": j["gas"]["ksp_iterations_per_step"]})
        st = {"time": t0, "repeats": rows}
        for k in rows[0]:
            st[k] = statistics.median(x[k] for x in rows)
        states.append(st)
        print(f"t = {t0:.3f} s: gas / DEM {st['gas_over_dem']:.4f}, coupling / DEM {st['coupling_over_dem']:.3f}, "
              f"DEM {st['dem_ms_per_step']:.3f} ms, gas {st['gas_ms_per_step']:.3f} ms per step, "
              f"KSP its {st['ksp_iterations_per_step']:.2f}", flush=True)
    if not states:
        sys.exit("no checkpoint inside the phase")
    g = [s["gas_over_dem"] for s in states]
    c = [s["coupling_over_dem"] for s in states]
    summary = {"gas_over_dem_max": max(g), "gas_over_dem_median": statistics.median(g),
               "coupling_over_dem_max": max(c), "coupling_over_dem_median": statistics.median(c)}
    cpu = ""
    try:
        with open("/proc/cpuinfo") as f:
            info = f.read().split("\n\n")[0]
        fields = {k.strip(): v for k, v in (l.split(":", 1) for l in info.splitlines() if ":" in l)}
        cpu = f"{fields.get('model name', '?').strip()}, family {fields.get('cpu family', '?').strip()}"
    except OSError:
        pass
    head = (f"bench_gas_share: {os.path.basename(a.case)} from the stored packing, {a.steps} steps from each "
            f"checkpoint, median of {a.repeats}; {'one rank' if a.ranks == 1 else f'{a.ranks} ranks (timers: the largest over the ranks)'}; CPU {cpu}\n"
            f"command: {' '.join(sys.argv)}\n")
    lines = [head, f"{'t [s]':>7} {'gas/DEM':>8} {'coup/DEM':>9} {'DEM ms':>7} {'gas ms':>7} {'KSP its':>8}"]
    for s in states:
        lines.append(f"{s['time']:7.3f} {s['gas_over_dem']:8.4f} {s['coupling_over_dem']:9.3f} {s['dem_ms_per_step']:7.3f} "
                     f"{s['gas_ms_per_step']:7.3f} {s['ksp_iterations_per_step']:8.2f}")
    lines.append(f"gas / DEM: largest {summary['gas_over_dem_max']:.4f}, median {summary['gas_over_dem_median']:.4f}; "
                 f"coupling / DEM: largest {summary['coupling_over_dem_max']:.3f}, median {summary['coupling_over_dem_median']:.3f}")
    text = "\n".join(lines) + "\n"
    print(text)
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    with open(a.out + ".txt", "w") as f:
        f.write(text)
    with open(a.out + ".json", "w") as f:
        json.dump({"command": sys.argv, "cpu": cpu, "steps": a.steps, "repeats": a.repeats, "states": states,
                   "summary": summary}, f, indent=1)


if __name__ == "__main__":
    main()
