#!/usr/bin/python3
"""Unwritable run folder: --out a path with a regular file in the way (the file itself, or a
folder below it) or on a read-only file system (/proc, read-only even for root). Expected on 1
and --ranks ranks: exit code 1 (SPEC.md: I/O errors), a message naming the folder, no crash,
and the file in the way left untouched."""
import os

import stability_common as sc


def extra(p):
    p.add_argument("--ranks", type=int, default=1)


args = sc.parse_args(extra)
case = sc.case("dem_small.yaml")
blocker = os.path.join(args.workdir, "a_file")
with open(blocker, "w") as f:
    f.write("not a folder\n")
targets = [blocker, os.path.join(blocker, "run"), "/proc/ccdm_stability_test_run"]
if os.path.isdir("/sys") and not os.access("/sys", os.W_OK):
    targets.append("/sys/ccdm_stability_test_run")
for ranks in sorted({1, args.ranks}):
    for out in targets:
        rc, text, wall = sc.run(args, case, out, ranks, ["phases.0.duration=0.001"], timeout=120)
        first = text.strip().splitlines()[0] if text.strip() else ""
        print("   ", first)
        sc.check(rc == 1, f"--out {out} on {ranks} rank(s): exit code 1 (got {rc})")
        sc.check(out in text, "message names the folder")
        lines = [l for l in text.splitlines() if "cannot use the run folder" in l]
        sc.check(lines and all(not l.rstrip().endswith(":") for l in lines),
                 "every rank's message gives the reason (not an empty one)")
        sc.check(sc.no_crash_text(text), "no crash in the output")
with open(blocker) as f:
    sc.check(f.read() == "not a folder\n", "the file in the way is untouched")
sc.finish(args)
