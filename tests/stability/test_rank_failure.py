#!/usr/bin/python3
"""One MPI rank failing. CCDM_INJECT_FAIL_RANK=R with CCDM_INJECT_FAIL_STEP=K (a test-only hook
of the driver's health check) makes rank R alone throw at step K while the other ranks go on
into the next collective, as a local I/O or library failure would. Expected on --ranks ranks,
for R = 0, 1 and the last rank: the whole job ends within --timeout seconds (no hang: the
failing rank calls MPI_Abort), with a nonzero exit code, the message of the failing rank naming
it and the step, no crash, run.json's status "failed" with the message (rank 0 rewrites its
last run.json; another rank reads it back from the run folder and names itself); a --restart
from the last checkpoint written before completes."""
import os
import subprocess

import stability_common as sc


def extra(p):
    p.add_argument("--ranks", type=int, default=2)
    p.add_argument("--timeout", type=float, default=60)


args = sc.parse_args(extra)
case = sc.case("dem_small.yaml")
dt = 2.5e-6
step = 300
for r in sorted({0, 1, args.ranks - 1}):
    out = os.path.join(args.workdir, f"rank{r}")
    env = {"CCDM_INJECT_FAIL_RANK": str(r), "CCDM_INJECT_FAIL_STEP": str(step)}
    sets = [f"output.checkpoint_every={200 * dt!r}"]
    try:
        rc, text, wall = sc.run(args, case, out, args.ranks, sets, env=env, timeout=args.timeout)
    except subprocess.TimeoutExpired:
        sc.check(False, f"rank {r} failing: the job ended within {args.timeout} s (it hung)")
        continue
    line = next((l for l in text.splitlines() if "injected failure" in l), "")
    print("   ", line)
    sc.check(rc != 0, f"rank {r} failing: nonzero exit code (got {rc})")
    sc.check(f"ccdm: error (rank {r}): injected failure of rank {r} at step {step}" in text,
             f"rank {r} failing: the message names the rank and the step")
    sc.check(sc.no_crash_text(text), f"rank {r} failing: no crash")
    status = sc.run_json(out).get("status", "")
    want = "failed: " if r == 0 else f"failed (rank {r}): "
    sc.check(status.startswith(want + f"injected failure of rank {r} at step {step}"),
             f"rank {r} failing: run.json status records it ({status[:60]!r})")
    ck = os.path.join(out, "checkpoint_000200.h5")
    ok, info = sc.checkpoint_readable(ck)
    sc.check(ok and info[0] == 200, f"rank {r} failing: the checkpoint of step 200 is intact ({info})")
    if r == 1:
        rest = ["phases.0.duration=0.001", "output.checkpoint_every=0"]
        rc, text, _ = sc.run(args, case, out, args.ranks, rest, restart=ck, timeout=120)
        sc.check(rc == 0 and sc.run_json(out)["status"] == "completed", f"restart from step 200 completes (rc {rc})")
sc.finish(args)
