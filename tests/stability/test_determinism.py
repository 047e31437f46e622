#!/usr/bin/python3
"""Determinism: the same case on the same rank count twice gives bit-identical particles (every
particles_*.h5 snapshot, sorted by id), gas fields and timeseries.csv."""
import os

import stability_common as sc


def extra(p):
    p.add_argument("--case", default="dem_small.yaml")
    p.add_argument("--ranks", type=int, default=1)
    p.add_argument("--set", action="append", default=[], dest="sets")


args = sc.parse_args(extra)
case = sc.case(args.case)
outs = [os.path.join(args.workdir, x) for x in ("A", "B")]
for o in outs:
    rc, text, _ = sc.run(args, case, o, args.ranks, args.sets)
    sc.require(rc == 0, f"run {o} exits 0", text)
sa, sb = sc.step_files(outs[0], "particles"), sc.step_files(outs[1], "particles")
sc.require(sorted(sa) == sorted(sb) and len(sa) >= 2, f"same snapshot steps {sorted(sa)}")
for s in sorted(sa):
    ok, rep = sc.compare_exact(sc.read_particles(sa[s]), sc.read_particles(sb[s]), f"particles step {s}")
    sc.check(ok, rep)
fa, fb = sc.step_files(outs[0], "fields"), sc.step_files(outs[1], "fields")
sc.check(sorted(fa) == sorted(fb), "same field snapshot steps")
for s in sorted(set(fa) & set(fb)):
    ok, rep = sc.compare_exact(sc.read_fields(fa[s]), sc.read_fields(fb[s]), f"fields step {s}")
    sc.check(ok, rep)
sc.check(sc.timeseries(outs[0]) == sc.timeseries(outs[1]), "timeseries.csv identical")
sc.finish(args)
