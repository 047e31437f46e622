#!/usr/bin/python3
"""bench_gas_share.py: the gas step's and the coupling's cost against the DEM step in the
paper's fluidized bed, state by state (issues 4 and 5).

    tools/bench_gas_share.py [--ccdm EXE] [--case cases/feng2004/feng2004-B-1.6-di-felice-original.yaml]
                             [--packing cases/feng2004/feng2004-settled.csv] [--fluidize 0.5]
                             [--every 0.05] [--steps 1500] [--repeats 3] [--ranks 1] [--steady 200]
                             [--work /tmp/bench_gas_share] [--out tools/results/gas_share]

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
3. --steady N0 (N0 < --steps): each repeat also runs N0 steps from the checkpoint, and the
   steady cost per step is (median timer of the --steps runs - median of the N0 runs) /
   (--steps - N0), for the gas and the DEM alike. It leaves out what every restarted run
   spends once, in its first steps: the gas solver's first matrix, its first factor and the
   page faults of fresh memory (~3.8 ms, ~2.5 us per step of a 1 500-step window, on the paper's
   grid), the DEM's first neighbour lists. The window's numbers (run start included) are
   reported next to it.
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
    ap.add_argument("--steady", type=int, default=0,
                    help="also run this many steps per repeat: steady per-step costs from the difference")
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
    if a.steady and not 0 < a.steady < a.steps:
        sys.exit("--steady N0 needs 0 < N0 < --steps")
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
        def timed(nsteps, r):
            out = os.path.join(a.work, f"t{t0:.3f}_r{r}_n{nsteps}")
            shutil.rmtree(out, ignore_errors=True)
            launch = []
            if a.ranks > 1:
                launch = ["mpirun", "-np", str(a.ranks), "--bind-to", "core"]
                if a.ranks > (os.cpu_count() or 1):
                    launch = ["mpirun", "-np", str(a.ranks), "--oversubscribe", "--bind-to", "none"]
            run(launch + [a.ccdm, "run", a.case, "--out", out, "--quiet", "--restart", ck,
                          "--set", f"phases=[{{name: fluidize, duration: {t0 + nsteps * dt}, inlet_velocity: {a.velocity}}}]",
                          "--set", "output.checkpoint_every=0", "--set", "output.snapshot_every=100"], out + ".log")
            with open(os.path.join(out, "run.json")) as f:
                j = json.load(f)
            shutil.rmtree(out, ignore_errors=True)
            return j

        rows, short = [], []
        for r in range(a.repeats):
            j = timed(a.steps, r)
            t = j["timers"]
            dem = t["contact"] + t["neighbor"] + t["integrate"]
            rows.append({"gas_over_dem": t["gas"] / dem, "coupling_over_dem": t["coupling"] / dem,
                         "dem_ms_per_step": 1e3 * dem / a.steps, "gas_ms_per_step": 1e3 * t["gas"] / a.steps,
                         "ksp_iterations_per_step": j["gas"]["ksp_iterations_per_step"],
                         "gas_s": t["gas"], "dem_s": dem})
            if a.steady:  # the short run right after its long one (the same minutes of the machine)
                t = timed(a.steady, r)["timers"]
                short.append({"gas_s": t["gas"], "dem_s": t["contact"] + t["neighbor"] + t["integrate"]})
        st = {"time": t0, "repeats": rows}
        for k in rows[0]:
            st[k] = statistics.median(x[k] for x in rows)
        if a.steady:
            st["short_repeats"] = short
            n = a.steps - a.steady
            gs = (st["gas_s"] - statistics.median(x["gas_s"] for x in short)) / n
            ds = (st["dem_s"] - statistics.median(x["dem_s"] for x in short)) / n
            st.update({"steady_gas_ms_per_step": 1e3 * gs, "steady_dem_ms_per_step": 1e3 * ds,
                       "steady_gas_over_dem": gs / ds})
        states.append(st)
        print(f"t = {t0:.3f} s: gas / DEM {st['gas_over_dem']:.4f}, coupling / DEM {st['coupling_over_dem']:.3f}, "
              f"DEM {st['dem_ms_per_step']:.3f} ms, gas {st['gas_ms_per_step']:.3f} ms per step, "
              f"KSP its {st['ksp_iterations_per_step']:.2f}" +
              (f"; steady: gas / DEM {st['steady_gas_over_dem']:.4f}, DEM {st['steady_dem_ms_per_step']:.3f} ms, "
               f"gas {st['steady_gas_ms_per_step']:.4f} ms" if a.steady else ""), flush=True)
    if not states:
        sys.exit("no checkpoint inside the phase")
    g = [s["gas_over_dem"] for s in states]
    c = [s["coupling_over_dem"] for s in states]
    summary = {"gas_over_dem_max": max(g), "gas_over_dem_median": statistics.median(g),
               "coupling_over_dem_max": max(c), "coupling_over_dem_median": statistics.median(c)}
    if a.steady:
        gs = [s["steady_gas_over_dem"] for s in states]
        summary.update({"steady_gas_over_dem_max": max(gs), "steady_gas_over_dem_median": statistics.median(gs),
                        "steady_below_0.10": sum(1 for x in gs if x < 0.10), "states": len(gs)})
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
    if a.steady:
        head += (f"steady: per step from the difference of the {a.steps}- and {a.steady}-step runs (medians of "
                 f"{a.repeats} each), the run's start left out\n")
    lines = [head, f"{'t [s]':>7} {'gas/DEM':>8} {'coup/DEM':>9} {'DEM ms':>7} {'gas ms':>7} {'KSP its':>8}" +
             (f" {'steady gas/DEM':>15} {'DEM ms':>7} {'gas ms':>7}" if a.steady else "")]
    for s in states:
        lines.append(f"{s['time']:7.3f} {s['gas_over_dem']:8.4f} {s['coupling_over_dem']:9.3f} {s['dem_ms_per_step']:7.3f} "
                     f"{s['gas_ms_per_step']:7.3f} {s['ksp_iterations_per_step']:8.2f}" +
                     (f" {s['steady_gas_over_dem']:15.4f} {s['steady_dem_ms_per_step']:7.3f} {s['steady_gas_ms_per_step']:7.4f}"
                      if a.steady else ""))
    lines.append(f"gas / DEM: largest {summary['gas_over_dem_max']:.4f}, median {summary['gas_over_dem_median']:.4f}; "
                 f"coupling / DEM: largest {summary['coupling_over_dem_max']:.3f}, median {summary['coupling_over_dem_median']:.3f}")
    if a.steady:
        lines.append(f"steady gas / DEM: largest {summary['steady_gas_over_dem_max']:.4f}, median "
                     f"{summary['steady_gas_over_dem_median']:.4f}, below 0.10 in {summary['steady_below_0.10']} of "
                     f"{summary['states']} states")
    text = "\n".join(lines) + "\n"
    print(text)
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    with open(a.out + ".txt", "w") as f:
        f.write(text)
    with open(a.out + ".json", "w") as f:
        json.dump({"command": sys.argv, "cpu": cpu, "steps": a.steps, "steady_short_steps": a.steady,
                   "repeats": a.repeats, "states": states,
                   "summary": summary}, f, indent=1)


if __name__ == "__main__":
    main()
