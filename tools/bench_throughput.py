#!/usr/bin/python3
"""bench_throughput.py: particle-steps per second, time per part, cost growth with the
particle count and memory per particle of ccdm.

    tools/bench_throughput.py [--ccdm EXE] [--mpiexec mpirun] [--parts throughput,growth,io]
                              [--steps 300] [--repeats 3] [--sizes 6000,25000,100000,400000]
                              [--growth-ranks 1] [--growth-steps N] [--io-steps 400] [--io-every 50]
                              [--work DIR] [--out tools/results/throughput.json]

throughput: the paper's bed (cases/feng2004/feng2004-B-1.3.yaml, 25 000 particles) as
  (a) the pure DEM settling bed (one phase with gas off) and (b) the coupled fluidized bed
  (one phase at 1.3 m/s, gas every DEM step as in the paper), each --steps DEM steps right
  after the random insertion (particles start at rest spread over the whole box and fall:
  contacts build up during the run), on 1 and 2 ranks, --repeats times (runs of one
  configuration alternate with the others, the median is reported).
growth: the same bed widened in x at the same height and thickness (x extent, counts, gas
  and Lacey cells along x scaled alike: 6 k = 1/4 of the paper's width, 100 k = 4x,
  400 k = 16x), DEM-only and coupled, --steps steps on --growth-ranks ranks.

Time per step = the step-loop time, the sum of the run.json timers contact, neighbor,
integrate, gas, coupling and comm (each the maximum over ranks), divided by the steps: it
leaves out start-up (insertion, partition) and output. Time per part = each timer / steps.
Memory: the maximum resident set size of the run's processes (GNU /usr/bin/time -f %M
around mpirun: the largest single process of the tree, i.e. one rank), and memory per
particle as the slope of max RSS over the particle count between the smallest and the
largest size (the fixed part, libraries, MPI and PETSc, drops out; the gas grid grows with
the width too and is counted in the slope).
Writes the JSON (--out) and a Markdown table next to it (same name, .md).
io: issue 6's snapshot cost on the paper's bed at --io-ranks ranks (see io_cost below),
  written to io_cost.txt next to --out (or --io-out); io-run: the overhead of
  snapshot_every 0.05 s measured directly on a run (see io_run below), appended to it.
"""
import argparse
import glob
import json
import os
import shutil
import statistics
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scaling  # noqa: E402  (widen, short_run, write_case, mpi_env)

ROOT = scaling.ROOT
PARTS = ("contact", "neighbor", "integrate", "gas", "coupling", "comm", "output")


def run_once(a, case, tag, ranks, env=None):
    d = os.path.join(a.work, tag)
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(d)
    cf = os.path.join(d, "case.yaml")
    scaling.write_case(case, cf)
    out = os.path.join(d, "run")
    cmd = ["/usr/bin/time", "-f", "MAXRSS_KB %M", a.mpiexec, "--oversubscribe", "--bind-to", "none", "-np",
           str(ranks), a.ccdm, "run", cf, "--out", out, "--quiet"]
    t0 = time.time()
    e = scaling.mpi_env()
    e.update(env or {})
    p = subprocess.run(cmd, env=e, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    wall = time.time() - t0
    if p.returncode != 0:
        print(p.stdout)
        raise SystemExit("run failed: " + " ".join(cmd))
    rss = [int(l.split()[1]) for l in p.stdout.splitlines() if l.startswith("MAXRSS_KB")]
    j = json.load(open(os.path.join(out, "run.json")))
    loop = sum(float(j["timers"][t]) for t in PARTS if t != "output")
    r = {"particles": int(j["n_particles"]), "steps": int(j["steps"]), "ranks": int(j["ranks"]),
         "loop_s": loop, "wall_s": float(j["wall_seconds"]), "process_wall_s": wall,
         "timers": {t: float(j["timers"][t]) for t in PARTS},
         "run_json_particle_steps_per_second": float(j["particle_steps_per_second"]),
         "max_rss_mb": rss[-1] / 1024.0 if rss else None,
         "snapshots": len(glob.glob(os.path.join(out, "particles_*.h5")))}
    print("  %-28s np%d: %d particles, %d steps, loop %.2f s (%.3f ms/step), wall %.1f s, RSS %.0f MB" %
          (tag, ranks, r["particles"], r["steps"], loop, 1e3 * loop / r["steps"], wall, r["max_rss_mb"] or -1),
          flush=True)
    shutil.rmtree(d, ignore_errors=True)
    return r


def summarize(runs, label):
    loop = statistics.median(r["loop_s"] for r in runs)
    steps = runs[0]["steps"]
    n = runs[0]["particles"]
    return {"config": label, "particles": n, "ranks": runs[0]["ranks"], "steps": steps, "repeats": len(runs),
            "loop_s_median": loop, "loop_s_all": [round(r["loop_s"], 4) for r in runs],
            "ms_per_step": 1e3 * loop / steps,
            "us_per_particle_step": 1e6 * loop / steps / n,
            "particle_steps_per_second": n * steps / loop,
            "ms_per_step_by_part": {t: 1e3 * statistics.median(r["timers"][t] for r in runs) / steps for t in PARTS},
            "run_json_particle_steps_per_second_median":
                statistics.median(r["run_json_particle_steps_per_second"] for r in runs),
            "max_rss_mb": max(r["max_rss_mb"] or 0 for r in runs)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ccdm", default=os.path.join(ROOT, "build", "bin", "ccdm"))
    ap.add_argument("--mpiexec", default="mpirun")
    ap.add_argument("--parts", default="throughput,growth")
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--growth-repeats", type=int, default=1)
    ap.add_argument("--sizes", default="6000,25000,100000,400000")
    ap.add_argument("--growth-ranks", type=int, default=1)
    ap.add_argument("--growth-steps", type=int, default=0, help="steps of the growth runs (default --steps)")
    ap.add_argument("--io-steps", type=int, default=400)
    ap.add_argument("--io-every", type=int, default=50)
    ap.add_argument("--io-ranks", type=int, default=2)
    ap.add_argument("--io-run-case", default=os.path.join(ROOT, "cases", "feng2004", "reduced.yaml"))
    ap.add_argument("--io-run-duration", type=float, default=0.1)
    ap.add_argument("--io-out", default="", help="io: the text file (default io_cost.txt next to --out)")
    ap.add_argument("--base", default=scaling.DEFAULT_BASE)
    ap.add_argument("--work", default="/tmp/ccdm_bench_throughput")
    ap.add_argument("--out", default=os.path.join(ROOT, "tools", "results", "throughput.json"))
    a = ap.parse_args()
    a.ccdm = os.path.abspath(a.ccdm)
    os.makedirs(a.work, exist_ok=True)
    base = scaling.load_case(a.base)
    n0 = scaling.n_particles(base)
    res = json.load(open(a.out)) if os.path.exists(a.out) else {}
    ver = subprocess.run([a.ccdm, "version"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                         env=scaling.mpi_env()).stdout.strip().splitlines()
    res["ccdm_version"] = ver[0] if ver else ""
    res["machine"] = {"cpus": os.cpu_count(), "loadavg_at_start": os.getloadavg()}
    res["method"] = ("time per step = sum of the run.json step timers (contact, neighbor, integrate, gas, coupling, "
                     "comm; each the max over ranks) / steps, i.e. without start-up and output; --steps %d DEM "
                     "steps right after random insertion (particles falling from rest); median of --repeats "
                     "alternated runs; max RSS from /usr/bin/time -f %%M around mpirun (largest single process)"
                     % a.steps)
    parts = a.parts.split(",")
    if "throughput" in parts:
        configs = []
        for mode in ("dem", "coupled"):
            for ranks in (1, 2):
                configs.append((mode, ranks))
        runs = {c: [] for c in configs}
        for rep in range(a.repeats):
            for mode, ranks in configs:
                case = scaling.short_run(scaling.widen(base, 1.0, "tp-%s" % mode), a.steps, mode)
                runs[(mode, ranks)].append(run_once(a, case, "tp_%s_r%d" % (mode, rep), ranks))
        res["throughput"] = [summarize(runs[(m, r)], "paper bed, %s, %d rank%s" %
                                       ("DEM settling" if m == "dem" else "coupled fluidized", r, "s" if r > 1 else ""))
                             for m, r in configs]
    if "growth" in parts:
        sizes = [int(s) for s in a.sizes.split(",")]
        g = []
        for n in sizes:
            for mode in ("dem", "coupled"):
                f = n / n0
                case = scaling.short_run(scaling.widen(base, f, "growth-%d-%s" % (n, mode)), a.growth_steps or a.steps,
                                         mode)
                rs = [run_once(a, case, "growth_%d_%s_r%d" % (n, mode, k), a.growth_ranks)
                      for k in range(a.growth_repeats)]
                s = summarize(rs, "%s, width x%.3g" % ("DEM settling" if mode == "dem" else "coupled fluidized", f))
                s["mode"] = mode
                s["width_factor"] = f
                s["gas_cells"] = case["gas"]["cells"]
                g.append(s)
        for mode in ("dem", "coupled"):
            gm = [s for s in g if s["mode"] == mode]
            ref = next((s for s in gm if s["particles"] == n0), gm[0])
            for s in gm:
                s["cost_per_particle_step_vs_paper_bed"] = s["us_per_particle_step"] / ref["us_per_particle_step"]
        res["growth"] = g
        mem = {}
        for mode in ("dem", "coupled"):
            gm = sorted((s for s in g if s["mode"] == mode), key=lambda s: s["particles"])
            if len(gm) >= 2:
                mem[mode] = {"bytes_per_particle": 1024 * 1024 * (gm[-1]["max_rss_mb"] - gm[0]["max_rss_mb"]) /
                             (gm[-1]["particles"] - gm[0]["particles"]),
                             "between": [gm[0]["particles"], gm[-1]["particles"]]}
        res["memory_per_particle"] = mem
    if "io" in parts:
        io_cost(a, base)
    if "io-run" in parts:
        io_run(a)
    if all(p in ("io", "io-run") for p in parts):
        return
    os.makedirs(os.path.dirname(a.out), exist_ok=True)
    with open(a.out, "w") as fh:
        json.dump(res, fh, indent=1)
    write_md(res, os.path.splitext(a.out)[0] + ".md")
    print("wrote", a.out)


def io_cost(a, base):
    """Issue 6's targets: a snapshot (particles + fields) of the paper's 25 000-particle bed on
    2 ranks in units of DEM steps of the same run, and the overhead of snapshot_every 0.05 s.
    Runs of --io-steps coupled steps after insertion with snapshot_every 0 and with a snapshot
    every --io-every steps, alternated --repeats times (default MPI-IO and ROMIO); per-snapshot
    cost = (output timer with - without) / number of snapshot pairs written (run.json's
    `output` timer also holds the timeseries rows, the final checkpoint and run.json, the same
    in both runs)."""
    import math
    dt = float(base["time"]["dt"])
    n = a.io_steps
    runs = {}
    variants = [("none", 0, {}), ("snap", a.io_every, {}), ("snap_romio", a.io_every, {"OMPI_MCA_io": "romio321"})]
    for rep in range(a.repeats):
        for name, every, env in variants:
            c = scaling.short_run(scaling.widen(base, 1.0, "io-" + name), n, "coupled")
            c["output"]["snapshot_every"] = every * dt
            runs.setdefault(name, []).append(run_once(a, c, "io_%s_r%d" % (name, rep), a.io_ranks, env))
    L = ["# Issue 6 performance: snapshot cost of the paper's bed (tools/bench_throughput.py --parts io)", "",
         "bed: cases/feng2004/feng2004-B-1.3.yaml (25 000 particles, 20x1x80 cells), %d rank(s), one coupled phase of %d "
         "DEM steps (dt = %g s, gas every step) right after random insertion; snapshot_every = 0 vs every %d steps "
         "(particles_*.h5 + fields_*.h5 + XDMF; %d snapshots incl. t = 0 and the end); %d repeats alternated, medians."
         % (a.io_ranks, n, dt, a.io_every, runs["snap"][0]["snapshots"], a.repeats),
         "load average at the start: %s (2 cores shared with other jobs: absolute times are noisy)" %
         (os.getloadavg(),), ""]
    med = lambda xs: statistics.median(xs)
    out0 = [r["timers"]["output"] for r in runs["none"]]
    step = med(r["loop_s"] / r["steps"] for r in runs["none"] + runs["snap"])
    res = {}
    for name in ("snap", "snap_romio"):
        rs = runs[name]
        ns = rs[0]["snapshots"]
        per = [(rs[i]["timers"]["output"] - out0[i]) / ns for i in range(len(rs))]
        own = [rs[i]["loop_s"] / rs[i]["steps"] for i in range(len(rs))]
        ratio = [per[i] / own[i] for i in range(len(rs))]
        res[name] = (med(per), med(ratio))
        L.append("%s: one snapshot costs %.4f s (median; all: %s) = %.1f DEM steps of the same run "
                 "(step %.4f s; all: %s); target < 20 steps" % (
                     "default MPI-IO (OMPIO)" if name == "snap" else "ROMIO (OMPI_MCA_io=romio321)", med(per),
                     " ".join("%.4f" % x for x in per), med(ratio), med(own), " ".join("%.1f" % x for x in ratio)))
    dem = med((r["timers"]["contact"] + r["timers"]["neighbor"] + r["timers"]["integrate"] + r["timers"]["comm"]) /
              r["steps"] for r in runs["none"] + runs["snap"])
    L.append("in units of the DEM part of a step alone (contact + neighbor + integrate + comm, median %.4f s): "
             "%.1f steps (OMPIO), %.1f steps (ROMIO)" % (dem, res["snap"][0] / dem, res["snap_romio"][0] / dem))
    txt = a.io_out or os.path.join(os.path.dirname(a.out), "io_cost.txt")
    with open(os.path.splitext(txt)[0] + ".json", "w") as fh:
        json.dump(runs, fh, indent=1)
    per, ratio = res["snap"]
    interval = int(round(0.05 / dt))
    L += ["", "snapshot_every 0.05 s = %d steps: overhead = snapshot cost / (%d x step cost) = %.3f %% (target < 2 %%)"
          % (interval, interval, 100 * per / (interval * step)),
          "(step cost %.4f s is the median step-loop time per step over all runs, without output)" % step]
    with open(txt, "w") as fh:
        fh.write("\n".join(L) + "\n")
    print("\n".join(L))


def io_run(a):
    """The overhead of snapshot_every 0.05 s measured directly: the same run (--io-run-case,
    its fluidization phase only, --io-run-duration s, from random insertion) with
    snapshot_every 0 and 0.05, alternated --repeats times; overhead from the output timers
    ((output with - output without) / step-loop time) and from the wall times (ratio of the
    medians)."""
    case = scaling.load_case(a.io_run_case)
    fl = [p for p in case["phases"] if "inlet_velocity" in p][0]
    case["phases"] = [dict(fl, duration=a.io_run_duration)]
    case["output"].update({"checkpoint_every": 0})
    runs = {"none": [], "snap": []}
    for rep in range(a.repeats):
        for name, every in (("none", 0), ("snap", 0.05)):
            c = dict(case)
            c["output"] = dict(case["output"], snapshot_every=every)
            runs[name].append(run_once(a, c, "iorun_%s_r%d" % (name, rep), a.io_ranks))
    med = statistics.median
    d_out = [runs["snap"][i]["timers"]["output"] - runs["none"][i]["timers"]["output"] for i in range(a.repeats)]
    loop = [runs["snap"][i]["loop_s"] for i in range(a.repeats)]
    wall_ratio = med(r["wall_s"] for r in runs["snap"]) / med(r["wall_s"] for r in runs["none"]) - 1
    L = ["", "## direct: snapshot_every 0.05 s against 0 on one run (tools/bench_throughput.py --parts io-run)", "",
         "case %s, fluidization phase only for %g s from random insertion (%d particles, %d steps), %d rank(s), "
         "%d repeats alternated; %d snapshots written per run (t = 0, every 0.05 s, end)" % (
             os.path.relpath(a.io_run_case, ROOT), a.io_run_duration, runs["none"][0]["particles"],
             runs["none"][0]["steps"], a.io_ranks, a.repeats, runs["snap"][0]["snapshots"]),
         "output timer with - without: %s s; step loop %s s: overhead %.3f %% (median; target < 2 %%)" % (
             " ".join("%.3f" % x for x in d_out), " ".join("%.1f" % x for x in loop),
             100 * med(d_out[i] / loop[i] for i in range(a.repeats))),
         "wall time with / without - 1 (medians): %.2f %% (wall without: %s s, with: %s s; load noise)" % (
             100 * wall_ratio, " ".join("%.1f" % r["wall_s"] for r in runs["none"]),
             " ".join("%.1f" % r["wall_s"] for r in runs["snap"]))]
    txt = a.io_out or os.path.join(os.path.dirname(a.out), "io_cost.txt")
    with open(txt, "a") as fh:
        fh.write("\n".join(L) + "\n")
    print("\n".join(L))


def write_md(res, path):
    L = ["# ccdm throughput (tools/bench_throughput.py)", "", res.get("method", ""), ""]
    if "throughput" in res:
        L += ["| configuration | particles | steps | ms/step | particle-steps/s | contact | neighbor | integrate | "
              "gas | coupling | comm | max RSS MB |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for s in res["throughput"]:
            p = s["ms_per_step_by_part"]
            L.append("| %s | %d | %d | %.3f | %.3g | %s | %.0f |" % (
                s["config"], s["particles"], s["steps"], s["ms_per_step"], s["particle_steps_per_second"],
                " | ".join("%.3f" % p[t] for t in PARTS if t != "output"), s["max_rss_mb"]))
        L += ["", "(parts in ms per step; median of %d runs)" % res["throughput"][0]["repeats"], ""]
    if "growth" in res:
        L += ["| mode | particles | width | gas cells | ms/step | us per particle-step | relative to the paper's bed | "
              "max RSS MB |", "|---|---|---|---|---|---|---|---|"]
        for s in res["growth"]:
            L.append("| %s | %d | x%.3g | %s | %.3f | %.3f | %.2f | %.0f |" % (
                s["mode"], s["particles"], s["width_factor"], "x".join(map(str, s["gas_cells"])), s["ms_per_step"],
                s["us_per_particle_step"], s["cost_per_particle_step_vs_paper_bed"], s["max_rss_mb"]))
        for m, v in res.get("memory_per_particle", {}).items():
            L.append("")
            L.append("memory per particle (%s, slope of max RSS between %d and %d particles): %.0f bytes" %
                     (m, v["between"][0], v["between"][1], v["bytes_per_particle"]))
    with open(path, "w") as fh:
        fh.write("\n".join(L) + "\n")


if __name__ == "__main__":
    main()
