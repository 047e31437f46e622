#!/usr/bin/python3
"""NaN injection (CCDM_INJECT_NAN_STEP=K: the driver puts a NaN into one particle's velocity at
the first health check at or after step K; health checks every 10 steps, last good state kept
every 100 steps). Expected (SPEC.md exit code 3): exit 3; the message names the step, the
particle id and the quantity; a checkpoint of the last good state exists, is readable and is
that state (its particles equal, by id, the snapshot the run wrote at that step); run.json
status starts with "failed"; the outputs written so far stay valid."""
import os
import re

import numpy as np

import stability_common as sc


def extra(p):
    p.add_argument("--ranks", type=int, default=1)
    p.add_argument("--inject", type=int, default=255)


args = sc.parse_args(extra)
case = sc.case("dem_small.yaml")
out = os.path.join(args.workdir, "run")
k = args.inject
fail_step = (k + 9) // 10 * 10       # first health check at or after K
good = fail_step // 100 * 100        # last state that passed a check at a multiple of 100
dt = 2.5e-6
# Snapshots every 100 steps so that the last good state has a snapshot to compare with.
sets = ["phases.0.duration=0.005", f"output.snapshot_every={100 * dt!r}"]
rc, text, wall = sc.run(args, case, out, args.ranks, sets, env={"CCDM_INJECT_NAN_STEP": str(k)})
print(text.strip()[-1500:])
sc.check(rc == 3, f"exit code 3 (got {rc})")
sc.check(sc.no_crash_text(text), "no crash in the output")
sc.check(re.search(rf"\bstep {fail_step}\b", text) is not None, f"message names step {fail_step}")
m = re.search(r"particle id (\d+)", text)
sc.check(m is not None and 0 <= int(m.group(1)) < 300, "message names a particle id in [0, 300)")
sc.check("velocity" in text and ("nan" in text.lower()), "message names the quantity (non-finite velocity)")
sc.check("time.dt" in text, "message suggests a remedy (time.dt)")
st = sc.run_json(out)["status"]
sc.check(st.startswith("failed"), f"run.json status starts with 'failed' ({st[:50]}...)")
ck = os.path.join(out, f"checkpoint_{good:06d}.h5")
sc.check(f"checkpoint_{good:06d}.h5" in text, f"message names the last-good checkpoint (step {good})")
sc.require(os.path.exists(ck), f"checkpoint of the last good state {ck} exists")
ok, info = sc.checkpoint_readable(ck)
sc.require(ok, f"checkpoint readable ({info})")
sc.check(info[0] == good, f"checkpoint step attribute {info[0]} == {good}")
snap = os.path.join(out, f"particles_{good:06d}.h5")
sc.require(os.path.exists(snap), f"snapshot {snap} written before the failure")
S, C = sc.read_particles(snap), sc.read_particles(ck)
sc.check(np.array_equal(S["id"], C["id"]), "checkpoint holds the same particle ids as the snapshot")
for q, cq in (("position", "x"), ("velocity", "v")):
    key = q if q in C else cq
    if key in C:
        sc.check(np.array_equal(S[q], C[key]), f"checkpoint {key} equals the snapshot's {q} at step {good}")
    else:
        sc.check(False, f"checkpoint has a {q} dataset (has {sorted(C)})")
sc.check(all(np.isfinite(C[k2]).all() for k2 in C if C[k2].dtype.kind == "f"), "checkpoint values all finite")
for s, f in sc.step_files(out, "particles").items():
    ok2 = True
    try:
        P = sc.read_particles(f)
        ok2 = np.isfinite(P["position"]).all()
    except Exception:  # noqa: BLE001
        ok2 = False
    if not ok2:
        sc.check(False, f"snapshot {f} readable and finite")
print(f"  wall {wall:.1f} s")
sc.finish(args)
