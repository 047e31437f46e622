#!/usr/bin/python3
"""Restart exactness (SPEC.md: "A restart on the same rank count continues exactly as the
uninterrupted run would"; "--restart FILE: continue from a checkpoint, on any number of ranks").

Run A: the whole case with a checkpoint at step K (output.checkpoint_every = K dt).
Run B: a fresh folder holding only what run A had written up to step K (files of later steps
removed), continued with --restart B/checkpoint_K.h5 on --restart-ranks ranks.
Same rank count: the final particles_*.h5 (sorted by id) and fields_*.h5 of B must be
bit-identical to A's, and so must the timeseries rows after step K.
Another rank count: positions and velocities by id agree within --tol (relative to the
particle diameter and to the largest speed) after the short continuation.
"""
import os
import shutil

import numpy as np

import stability_common as sc


def extra(p):
    p.add_argument("--case", default="dem_small.yaml")
    p.add_argument("--ranks", type=int, default=1)
    p.add_argument("--restart-ranks", type=int, default=None)
    p.add_argument("--ckpt-time", type=float, required=True, help="output.checkpoint_every, s")
    p.add_argument("--set", action="append", default=[], dest="sets")
    p.add_argument("--tol", type=float, default=1e-9,
                   help="other rank count: max |dx|/d and max |dv|/max|v|")


args = sc.parse_args(extra)
rr = args.restart_ranks or args.ranks
case = sc.case(args.case)
sets = args.sets + [f"output.checkpoint_every={args.ckpt_time}"]
a = os.path.join(args.workdir, "A")
b = os.path.join(args.workdir, "B")

rc, text, wall_a = sc.run(args, case, a, args.ranks, sets)
sc.require(rc == 0, "uninterrupted run A exits 0", text)
ck = sc.step_files(a, "checkpoint")
steps = sorted(ck)
sc.require(len(steps) >= 2, f"run A wrote an intermediate and a final checkpoint (steps {steps})")
k, n = steps[-2], steps[-1]
print(f"  checkpoint at step {k}, run ends at step {n}")

# Fresh folder: everything run A wrote up to step K, nothing after.
os.makedirs(b)
for f in os.listdir(a):
    m = f.split("_")[-1].split(".")[0]
    if f.endswith(".h5") and m.isdigit() and int(m) > k:
        continue
    shutil.copy2(os.path.join(a, f), os.path.join(b, f))
rc, text, wall_b = sc.run(args, case, b, rr, sets, restart=os.path.join(b, f"checkpoint_{k:06d}.h5"))
sc.require(rc == 0, f"restart B on {rr} rank(s) exits 0", text)
sc.check(sc.run_json(b)["status"] == "completed", "run.json of B: status completed")
sc.check(sc.run_json(b)["steps"] == n, f"run.json of B: steps = {n}")

pa, pb = sc.last_file(a, "particles"), sc.last_file(b, "particles")
sc.require(pa and pb and os.path.basename(pa) == os.path.basename(pb) == f"particles_{n:06d}.h5",
           f"both runs wrote particles_{n:06d}.h5")
A, B = sc.read_particles(pa), sc.read_particles(pb)
sc.check(np.array_equal(A["id"], B["id"]), "same particle ids")
if rr == args.ranks:
    ok, rep = sc.compare_exact(A, B, f"particles at step {n}")
    sc.check(ok, rep)
    fa, fb = sc.last_file(a, "fields"), sc.last_file(b, "fields")
    if fa or fb:
        sc.require(fa and fb and os.path.basename(fa) == os.path.basename(fb),
                   f"both runs wrote fields at step {n}")
        ok, rep = sc.compare_exact(sc.read_fields(fa), sc.read_fields(fb), f"gas fields at step {n}")
        sc.check(ok, rep)
    ha, ra = sc.timeseries(a)
    hb, rb = sc.timeseries(b)
    sc.check(ra == rb, f"timeseries.csv identical ({len(ra)} rows, {len(rb)} rows)")
else:
    d = A["diameter"]
    dx = np.max(np.linalg.norm(A["position"] - B["position"], axis=1) / d)
    vmax = np.max(np.linalg.norm(A["velocity"], axis=1))
    dv = np.max(np.linalg.norm(A["velocity"] - B["velocity"], axis=1)) / vmax
    print(f"  {n - k} steps after a checkpoint of {args.ranks} ranks restarted on {rr}: "
          f"max |dx|/d = {dx:.3e}, max |dv|/max|v| = {dv:.3e} (max |v| = {vmax:.3e} m/s)")
    sc.check(dx <= args.tol, f"positions by id within {args.tol:g} d")
    sc.check(dv <= args.tol, f"velocities by id within {args.tol:g} max|v|")
    sc.check(np.array_equal(A["species"], B["species"]), "species by id identical")
print(f"  wall: run A {wall_a:.1f} s, restart {wall_b:.1f} s")
sc.finish(args)
