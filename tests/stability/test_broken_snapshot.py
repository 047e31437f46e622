#!/usr/bin/python3
"""A crash while a snapshot is written, made deterministic: run the DEM case with a checkpoint
at step 6000 and snapshots at 0, 4000, 8000, 12000; in a copy of the folder cut
particles_008000.h5 (written after the checkpoint) to 100 bytes, as a SIGKILL during that write
leaves it, and remove the later files. `--restart checkpoint_006000.h5` must complete (SPEC.md:
"a crash never leaves a broken checkpoint"; the outputs after the checkpoint are rewritten),
rewrite particles_008000.h5 readable, and end with the same particles as the uninterrupted run."""
import os
import shutil

import numpy as np

import stability_common as sc

args = sc.parse_args()
case = sc.case("dem_small.yaml")
sets = ["output.checkpoint_every=0.015"]
a, b = os.path.join(args.workdir, "A"), os.path.join(args.workdir, "B")
rc, text, _ = sc.run(args, case, a, 1, sets)
sc.require(rc == 0, "uninterrupted run exits 0", text)
shutil.copytree(a, b)
os.remove(os.path.join(b, "checkpoint_012000.h5"))
os.remove(os.path.join(b, "particles_012000.h5"))
with open(os.path.join(b, "particles_008000.h5"), "r+b") as f:
    f.truncate(100)
rc, text, _ = sc.run(args, case, b, 1, sets, restart=os.path.join(b, "checkpoint_006000.h5"))
print(text.strip()[-800:])
sc.require(rc == 0, "restart with a snapshot cut short after the checkpoint exits 0", text)
sc.check(sc.run_json(b)["status"] == "completed", "run.json status completed")
P8 = sc.read_particles(os.path.join(b, "particles_008000.h5"))
sc.check(len(P8["id"]) == 300, "particles_008000.h5 rewritten and readable")
ok, rep = sc.compare_exact(sc.read_particles(os.path.join(a, "particles_012000.h5")),
                           sc.read_particles(os.path.join(b, "particles_012000.h5")), "final particles")
sc.check(ok, rep)
sc.finish(args)
