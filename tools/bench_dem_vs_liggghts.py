#!/usr/bin/python3
"""ccdm against Debian's LIGGGHTS 3.8 on the paper's 25 000-particle binary settling bed.

Same bed for both codes (cases/feng2004: 22 223 x 1 mm + 2 777 x 2 mm glass in a
65 x 8.1 x 260 mm box with six walls, E = 1e8 Pa, nu = 0.3, mu = 0.3, rho = 2500), same
contact law (ccdm `hertz-restitution` = LIGGGHTS `gran model hertz tangential history`,
coefficient of restitution 0.9, no rolling friction), same dt (2.5e-6 s), same skin
(0.2 mm = 0.2 d_min, ccdm's fixed choice; LIGGGHTS `neighbor 0.0002 bin`, check every step,
rebuild when a particle moved half the skin: both codes' rule) and the same initial state:

  1. packing: ccdm inserts the mixture at random without overlap into the lower part of the
     box (z < 0.12 m, solids fraction 0.37, near the random-sequential-addition limit, so
     that every particle has neighbours within the skin from the start) and lets it settle
     for --presettle seconds (default 0.015 s: the bed has fallen by about one small
     diameter, the particles are in collisional and enduring contacts with their neighbours
     from the floor up; the contact-dense state whose cost matters). Positions and
     velocities (translational and angular) of that state go to one CSV (ccdm
     `insertion: {method: file}`) and one LIGGGHTS data file (Atoms + Velocities).
     Contact history is not carried over (it rebuilds within the first steps in both codes).
  2. the benchmark window: each code runs --steps steps (default 1500 = 3.75 ms simulated)
     from that state, at 1 and 2 MPI ranks, alternating ccdm and LIGGGHTS in one invocation,
     --repeats times (median reported). The window is short because the machine has 2
     cores shared with other jobs; the cost per step is stationary over it (the bed hardly
     changes in a few ms, and both codes' neighbour lists are rebuilt many times in it).

Timing: CPU seconds (user + sys of the whole mpirun job, both codes' set-up included, from
getrusage of the children): on a loaded machine wall time measures the other jobs, CPU time
the work; the ratio is reported in both. Wall: ccdm's `loop_wall_seconds` of run.json (the step loop, without set-up and final
checkpoint) and its timers (contact, neighbor, integrate, comm; max over ranks); LIGGGHTS'
"Loop time" and its Pair / Neigh / Comm / Modify (walls + integration) / Output / Other
breakdown. LIGGGHTS' processor grid is 2 x 1 x 1 at 2 ranks (split across the width, which
balances a settling bed; its default would cut along z and leave one rank nearly idle).

The bed check: final kinetic energy (translational + rotational) and per-species mean
heights of both codes, to show they simulate the same thing.

Output: tools/bench_dem_vs_liggghts_results.txt and .json (or --out PREFIX).
Usage: tools/bench_dem_vs_liggghts.py [--ccdm build/src/app/ccdm] [--steps 4000]
       [--repeats 3] [--ranks 1 2] [--work /tmp/bench_dem] [--presettle 0.04]
"""
import argparse
import csv
import glob
import json
import os
import re
import resource
import shutil
import statistics
import subprocess
import sys
import time

import h5py
import numpy as np
import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

BOX = (0.065, 0.0081, 0.26)
SPECIES = [("flotsam", 0.001, 22223), ("jetsam", 0.002, 2777)]
RHO, E, NU, MU, COR, DT = 2500.0, 1.0e8, 0.3, 0.3, 0.9, 2.5e-6
SKIN = 0.2 * 0.001
INSERT_TOP = 0.12


def ccdm_case(name, insertion, duration, snapshot_every):
    return {
        "name": name,
        "domain": {"lo": [0.0, 0.0, 0.0], "hi": list(BOX), "gravity": [0.0, 0.0, -9.81],
                   "boundaries": {"x": "wall", "y": "wall", "z": "wall"}},
        "materials": {"glass": {"density": RHO, "youngs_modulus": E, "poisson_ratio": NU,
                                "sliding_friction": MU, "rolling_friction": 0.0, "damping": 0.2}},
        "wall_material": "glass",
        "species": [{"name": n, "diameter": d, "count": c, "material": "glass"} for n, d, c in SPECIES],
        "contact": {"model": "hertz-restitution", "restitution": COR},
        "insertion": insertion,
        "time": {"dt": DT},
        "phases": [{"name": "bench", "duration": duration, "gas": False}],
        "output": {"timeseries_every": duration, "snapshot_every": snapshot_every, "checkpoint_every": 0},
    }


def run(cmd, log, env=None, cwd=None):
    e = dict(os.environ)
    e.update({"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
              "OMPI_MCA_btl_vader_single_copy_mechanism": "none",
              # a waiting rank yields its core (the same for both codes): on a machine shared with
              # other jobs a busy-polling rank otherwise burns the CPU its partner needs
              "OMPI_MCA_mpi_yield_when_idle": "1"})
    if env:
        e.update(env)
    with open(log, "w") as f:
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.time()
        p = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT, env=e, cwd=cwd)
        wall = time.time() - t0
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode != 0:
        sys.exit(f"failed ({p.returncode}): {' '.join(cmd)}; see {log}")
    return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)


def mpi(n):
    return ["mpirun", "--oversubscribe", "--bind-to", "none", "-np", str(n)] if n > 1 else []


def last_snapshot(folder):
    files = sorted(glob.glob(os.path.join(folder, "particles_*.h5")))
    if not files:
        sys.exit(f"no particle snapshot in {folder}")
    with h5py.File(files[-1], "r") as h:
        d = {k: np.array(h[k]) for k in ("id", "species", "position", "velocity", "angular_velocity")}
    order = np.argsort(d["id"])
    return {k: v[order] for k, v in d.items()}


def make_packing(args):
    """Random insertion + pre-settling with ccdm; writes packing.csv and liggghts.data."""
    csv_path = os.path.join(args.work, "packing.csv")
    data_path = os.path.join(args.work, "liggghts.data")
    if os.path.exists(csv_path) and os.path.exists(data_path) and not args.new_packing:
        return csv_path, data_path
    folder = os.path.join(args.work, "presettle")
    case = ccdm_case("bench-presettle",
                     {"method": "random", "region": {"lo": [0, 0, 0], "hi": [BOX[0], BOX[1], INSERT_TOP]}, "seed": 1},
                     args.presettle, args.presettle)
    cpath = os.path.join(args.work, "presettle.yaml")
    with open(cpath, "w") as f:
        yaml.safe_dump(case, f)
    print(f"pre-settling {args.presettle} s with ccdm ({args.presettle_ranks} ranks) ...", flush=True)
    run(mpi(args.presettle_ranks) + [args.ccdm, "run", cpath, "--out", folder, "--quiet"],
        os.path.join(args.work, "presettle.log"))
    s = last_snapshot(folder)
    names = [n for n, _, _ in SPECIES]
    with open(csv_path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["species", "x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz"])
        for i in range(len(s["id"])):
            w.writerow([names[int(s["species"][i])]] + [repr(float(a)) for a in s["position"][i]] +
                       [repr(float(a)) for a in s["velocity"][i]] + [repr(float(a)) for a in s["angular_velocity"][i]])
    with open(data_path, "w") as f:
        n = len(s["id"])
        f.write("LIGGGHTS data file: ccdm pre-settled packing\n\n")
        f.write(f"{n} atoms\n2 atom types\n\n")
        f.write(f"0 {BOX[0]} xlo xhi\n0 {BOX[1]} ylo yhi\n0 {BOX[2]} zlo zhi\n\nAtoms\n\n")
        for i in range(n):
            sp = int(s["species"][i])
            x = s["position"][i]
            f.write(f"{i + 1} {sp + 1} {SPECIES[sp][1]!r} {RHO!r} {x[0]!r} {x[1]!r} {x[2]!r}\n")
        f.write("\nVelocities\n\n")
        for i in range(n):
            v, o = s["velocity"][i], s["angular_velocity"][i]
            f.write(f"{i + 1} {v[0]!r} {v[1]!r} {v[2]!r} {o[0]!r} {o[1]!r} {o[2]!r}\n")
    return csv_path, data_path


LIGGGHTS_IN = """# LIGGGHTS 3.8 input written by tools/bench_dem_vs_liggghts.py
atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
processors {pgrid}
read_data {data}
neighbor {skin} bin
neigh_modify delay 0 every 1 check yes
fix m1 all property/global youngsModulus peratomtype {E} {E}
fix m2 all property/global poissonsRatio peratomtype {nu} {nu}
fix m3 all property/global coefficientRestitution peratomtypepair 2 {cor} {cor} {cor} {cor}
fix m4 all property/global coefficientFriction peratomtypepair 2 {mu} {mu} {mu} {mu}
pair_style gran model hertz tangential history
pair_coeff * *
timestep {dt}
fix gravi all gravity 9.81 vector 0.0 0.0 -1.0
fix wx0 all wall/gran model hertz tangential history primitive type 1 xplane 0.0
fix wx1 all wall/gran model hertz tangential history primitive type 1 xplane {lx}
fix wy0 all wall/gran model hertz tangential history primitive type 1 yplane 0.0
fix wy1 all wall/gran model hertz tangential history primitive type 1 yplane {ly}
fix wz0 all wall/gran model hertz tangential history primitive type 1 zplane 0.0
fix wz1 all wall/gran model hertz tangential history primitive type 1 zplane {lz}
fix integr all nve/sphere
group flotsam type 1
group jetsam type 2
compute rke all erotate/sphere
compute zf flotsam reduce ave z
compute zj jetsam reduce ave z
thermo_style custom step atoms ke c_rke c_zf c_zj
thermo_modify lost error norm no
thermo {thermo}
run {steps}
"""


def parse_liggghts(log):
    txt = open(log).read()
    m = re.search(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", txt)
    if not m:
        sys.exit(f"no loop time in {log}")
    out = {"loop_seconds": float(m.group(1)), "steps": int(m.group(3)), "atoms": int(m.group(4)), "parts": {}}
    for name in ("Pair", "Neigh", "Comm", "Outpt", "Output", "Modify", "Other"):
        a = re.search(rf"^{name}\s+time \(%\) = ([0-9.eE+-]+)", txt, re.M)  # old LAMMPS form
        b = re.search(rf"^{name}\s*\|\s*([0-9.eE+-]+)\s*\|\s*([0-9.eE+-]+)", txt, re.M)  # table form (avg)
        if a:
            out["parts"][name.lower()] = float(a.group(1))
        elif b:
            out["parts"][name.lower()] = float(b.group(2))
    # last thermo row: step atoms ke rke zf zj
    rows = re.findall(r"^\s*(\d+)\s+(\d+)\s+([0-9.eE+-]+)\s+([0-9.eE+-]+)\s+([0-9.eE+-]+)\s+([0-9.eE+-]+)\s*$", txt, re.M)
    if rows:
        r = rows[-1]
        out["final"] = {"n_particles": int(r[1]), "kinetic_energy": float(r[2]) + float(r[3]),
                        "mean_z_flotsam": float(r[4]), "mean_z_jetsam": float(r[5])}
    return out


def parse_ccdm(folder):
    j = json.load(open(os.path.join(folder, "run.json")))
    with open(os.path.join(folder, "timeseries.csv")) as f:
        rows = list(csv.DictReader(f))
    last = rows[-1]
    loop = j.get("loop_wall_seconds", j["wall_seconds"])
    return {"loop_seconds": loop, "wall_seconds": j["wall_seconds"], "steps": j["steps"], "atoms": j["n_particles"],
            "parts": {k: j["timers"][k] for k in ("contact", "neighbor", "integrate", "comm", "output")},
            "final": {"n_particles": int(last["n_particles"]), "kinetic_energy": float(last["kinetic_energy"]),
                      "mean_z_flotsam": float(last["mean_z_flotsam"]), "mean_z_jetsam": float(last["mean_z_jetsam"])}}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ccdm", default=os.path.join(ROOT, "build", "bin", "ccdm"))
    ap.add_argument("--liggghts", default=shutil.which("liggghts") or "liggghts")
    ap.add_argument("--steps", type=int, default=1500)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--presettle", type=float, default=0.015)
    ap.add_argument("--presettle-ranks", type=int, default=2)
    ap.add_argument("--new-packing", action="store_true")
    ap.add_argument("--work", default="/tmp/bench_dem_vs_liggghts")
    ap.add_argument("--out", default=os.path.join(HERE, "bench_dem_vs_liggghts_results"))
    args = ap.parse_args()
    args.ccdm = os.path.abspath(args.ccdm)
    os.makedirs(args.work, exist_ok=True)
    csv_path, data_path = make_packing(args)
    n_part = sum(c for _, _, c in SPECIES)

    results = {"ccdm": {}, "liggghts": {}}
    for rep in range(args.repeats):
        for n in args.ranks:
            # ccdm
            folder = os.path.join(args.work, f"ccdm_np{n}_r{rep}")
            shutil.rmtree(folder, ignore_errors=True)
            cpath = os.path.join(args.work, "bench.yaml")
            with open(cpath, "w") as f:
                yaml.safe_dump(ccdm_case("bench-ccdm", {"method": "file", "file": csv_path}, args.steps * DT, 0), f)
            wall, cpu = run(mpi(n) + [args.ccdm, "run", cpath, "--out", folder, "--quiet"], folder + ".log")
            r = parse_ccdm(folder)
            r["job_wall_seconds"], r["job_cpu_seconds"] = wall, cpu
            cpu_c = cpu
            results["ccdm"].setdefault(n, []).append(r)
            # LIGGGHTS
            ldir = os.path.join(args.work, f"liggghts_np{n}_r{rep}")
            os.makedirs(ldir, exist_ok=True)
            inp = os.path.join(ldir, "in.bench")
            with open(inp, "w") as f:
                f.write(LIGGGHTS_IN.format(pgrid="2 1 1" if n == 2 else "* * *", data=data_path, skin=SKIN, E=E,
                                           nu=NU, cor=COR, mu=MU, dt=DT, lx=BOX[0], ly=BOX[1], lz=BOX[2],
                                           thermo=args.steps, steps=args.steps))
            wall, cpu = run(mpi(n) + [args.liggghts, "-in", inp, "-log", os.path.join(ldir, "log.liggghts")],
                            os.path.join(ldir, "stdout.log"), cwd=ldir)
            lr = parse_liggghts(os.path.join(ldir, "log.liggghts"))
            lr["job_wall_seconds"], lr["job_cpu_seconds"] = wall, cpu
            results["liggghts"].setdefault(n, []).append(lr)
            print(f"repeat {rep} np {n}: loop wall ccdm {r['loop_seconds']:.2f} s, LIGGGHTS {lr['loop_seconds']:.2f} s; "
                  f"job CPU ccdm {cpu_c:.2f} s, LIGGGHTS {cpu:.2f} s", flush=True)
        with open(args.out + ".partial.json", "w") as f:
            json.dump(results, f, indent=1, default=str)

    load = os.getloadavg()
    summary = {"bed": {"particles": n_part, "species": SPECIES, "box_m": BOX, "E": E, "nu": NU, "mu": MU,
                       "restitution": COR, "dt": DT, "skin_m": SKIN, "presettle_s": args.presettle,
                       "insertion_top_m": INSERT_TOP},
               "steps": args.steps, "repeats": args.repeats, "loadavg_at_end": load,
               "liggghts_binary": args.liggghts, "ccdm_binary": args.ccdm, "by_ranks": {}, "raw": results}
    lines = [f"ccdm vs LIGGGHTS 3.8 (Debian), 25 000-particle binary settling bed, hertz-restitution e={COR}, "
             f"dt={DT}, {args.steps} steps from a bed pre-settled {args.presettle} s; median of {args.repeats}",
             f"command: {' '.join(sys.argv)}", f"load average at the end: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}",
             ""]
    for n in args.ranks:
        c, l = results["ccdm"][n], results["liggghts"][n]
        ct = statistics.median(x["loop_seconds"] for x in c)
        lt = statistics.median(x["loop_seconds"] for x in l)
        cps, lps = n_part * args.steps / ct, n_part * args.steps / lt
        cc = statistics.median(x["job_cpu_seconds"] for x in c)
        lc = statistics.median(x["job_cpu_seconds"] for x in l)
        cparts = {k: statistics.median(x["parts"][k] for x in c) for k in c[0]["parts"]}
        lparts = {k: statistics.median(x["parts"].get(k, 0.0) for x in l) for k in l[0]["parts"]}
        summary["by_ranks"][n] = {"ccdm_loop_s": ct, "liggghts_loop_s": lt, "ccdm_particle_steps_per_s": cps,
                                  "liggghts_particle_steps_per_s": lps, "per_core_speed_ratio_wall": cps / lps,
                                  "ccdm_job_cpu_s": cc, "liggghts_job_cpu_s": lc,
                                  "ccdm_particle_steps_per_cpu_s": n_part * args.steps / cc,
                                  "liggghts_particle_steps_per_cpu_s": n_part * args.steps / lc,
                                  "per_core_speed_ratio_cpu": lc / cc,
                                  "ccdm_parts_s": cparts, "liggghts_parts_s": lparts,
                                  "ccdm_final": c[-1]["final"], "liggghts_final": l[-1].get("final")}
        lines.append(f"{n} rank(s):")
        lines.append(f"  ccdm     loop {ct:8.2f} s  {cps:.3e} particle-steps/s  ({cps / n:.3e} per core)  "
                     + "  ".join(f"{k} {v:.2f}" for k, v in cparts.items()))
        lines.append(f"  LIGGGHTS loop {lt:8.2f} s  {lps:.3e} particle-steps/s  ({lps / n:.3e} per core)  "
                     + "  ".join(f"{k} {v:.2f}" for k, v in lparts.items()))
        lines.append(f"  job CPU s (user+sys, set-up included): ccdm {cc:.2f}  LIGGGHTS {lc:.2f}  -> "
                     f"{n_part * args.steps / cc:.3e} vs {n_part * args.steps / lc:.3e} particle-steps per CPU s")
        lines.append(f"  per-core speed ratio ccdm / LIGGGHTS: {lc / cc:.2f} (CPU time), {cps / lps:.2f} (loop wall time)")
        cf, lf = c[-1]["final"], l[-1].get("final", {})
        lines.append(f"  bed at the end  ccdm: N {cf['n_particles']} KE {cf['kinetic_energy']:.4e} J "
                     f"mean z flotsam {cf['mean_z_flotsam']:.5f} jetsam {cf['mean_z_jetsam']:.5f} m")
        if lf:
            lines.append(f"                  LIGGGHTS: N {lf['n_particles']} KE {lf['kinetic_energy']:.4e} J "
                         f"mean z flotsam {lf['mean_z_flotsam']:.5f} jetsam {lf['mean_z_jetsam']:.5f} m")
        lines.append("  repeats (loop wall s / job CPU s): ccdm " + " ".join(
            f"{x['loop_seconds']:.2f}/{x['job_cpu_seconds']:.2f}" for x in c) + "; LIGGGHTS " + " ".join(
            f"{x['loop_seconds']:.2f}/{x['job_cpu_seconds']:.2f}" for x in l))
    txt = "\n".join(lines) + "\n"
    print(txt)
    with open(args.out + ".txt", "w") as f:
        f.write(txt)
    with open(args.out + ".json", "w") as f:
        json.dump(summary, f, indent=1, default=str)
    # the partial file only guards against a crash mid-run; the final JSON holds the same "raw"
    if os.path.exists(args.out + ".partial.json"):
        os.remove(args.out + ".partial.json")


if __name__ == "__main__":
    main()
