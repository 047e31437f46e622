#!/usr/bin/python3
"""Disk full. CCDM_TEST_FILE_SIZE_LIMIT=BYTES (a test-only hook of src/app/main.cpp: RLIMIT_FSIZE
set after MPI_Init, SIGXFSZ ignored) makes every write past BYTES into a file fail with EFBIG, as
on a full disk. On 1 and --ranks ranks:

(a) limit 100000 B, between a snapshot (~40 kB) and a checkpoint (~112 kB) of dem_small.yaml:
    exit 1, no crash, the message names the checkpoint file and says the partial file is
    removed; run.json records the failure (status `failed: ...` naming the file); no .tmp or
    partial checkpoint is left; every snapshot written before opens and holds 300 finite
    positions.
(b) limit 150000 B with a timeseries row every step: the checkpoints (every 400 steps) are
    written, then timeseries.csv outgrows the limit: exit 1 naming timeseries.csv, and so
    does run.json's status; every
    checkpoint left is readable; a --restart from the newest one without the limit completes.
"""
import os

import numpy as np

import stability_common as sc


def extra(p):
    p.add_argument("--ranks", type=int, default=1)


args = sc.parse_args(extra)
case = sc.case("dem_small.yaml")
dt = 2.5e-6
for ranks in sorted({1, args.ranks}):
    # (a)
    out = os.path.join(args.workdir, f"a_np{ranks}")
    sets = ["output.snapshot_every=0.001", "output.checkpoint_every=0.003", "phases.0.duration=0.01"]
    rc, text, _ = sc.run(args, case, out, ranks, sets, env={"CCDM_TEST_FILE_SIZE_LIMIT": "100000"}, timeout=120)
    lines = [l for l in text.splitlines() if l.startswith("ccdm: error")]
    print("   ", lines[0][:400] if lines else text[-800:])
    sc.check(rc == 1, f"(a) {ranks} rank(s): exit 1 (got {rc})")
    sc.check(sc.no_crash_text(text) and "Segmentation" not in text, f"(a) {ranks} rank(s): no crash")
    sc.check(any("checkpoint_001200.h5" in l and "partial file is removed" in l for l in lines),
             f"(a) {ranks} rank(s): the message names the checkpoint file and the removal")
    j = sc.run_json(out)
    sc.check(j["status"].startswith("failed: ") and "checkpoint_001200.h5" in j["status"],
             f"(a) {ranks} rank(s): run.json records the failure ({j['status'][:100]})")
    files = sorted(os.listdir(out))
    sc.check(not any(f.endswith(".tmp") or f.startswith("checkpoint_") for f in files),
             f"(a) {ranks} rank(s): no partial checkpoint left ({files})")
    snaps = sc.step_files(out, "particles")
    sc.check(sorted(snaps) == [0, 400, 800, 1200], f"(a) {ranks} rank(s): snapshots 0..1200 ({sorted(snaps)})")
    for s, f in sorted(snaps.items()):
        try:
            x = sc.read_particles(f)["position"]
            ok = x.shape == (300, 3) and np.isfinite(x).all()
        except Exception as e:  # noqa: BLE001 - an unreadable snapshot is the finding
            ok = False
            print("   ", f, e)
        sc.check(ok, f"(a) {ranks} rank(s): {os.path.basename(f)} readable, 300 finite positions")

    # (b)
    out = os.path.join(args.workdir, f"b_np{ranks}")
    sets = [f"output.timeseries_every={dt!r}", f"output.checkpoint_every={400 * dt!r}", "output.snapshot_every=0",
            "phases.0.duration=0.01"]
    rc, text, _ = sc.run(args, case, out, ranks, sets, env={"CCDM_TEST_FILE_SIZE_LIMIT": "150000"}, timeout=120)
    lines = [l for l in text.splitlines() if l.startswith("ccdm: error")]
    print("   ", lines[0][:400] if lines else text[-800:])
    sc.check(rc == 1, f"(b) {ranks} rank(s): exit 1 (got {rc})")
    sc.check(sc.no_crash_text(text) and "Segmentation" not in text, f"(b) {ranks} rank(s): no crash")
    sc.check(any("timeseries.csv" in l for l in lines), f"(b) {ranks} rank(s): the message names timeseries.csv")
    j = sc.run_json(out)
    sc.check(j["status"].startswith("failed: ") and "timeseries.csv" in j["status"],
             f"(b) {ranks} rank(s): run.json records the failure ({j['status'][:100]})")
    cks = sc.step_files(out, "checkpoint")
    sc.require(len(cks) >= 1, f"(b) {ranks} rank(s): checkpoints written before the failure ({sorted(cks)})")
    for s, f in sorted(cks.items()):
        ok, info = sc.checkpoint_readable(f)
        sc.check(ok and info == (s, 300), f"(b) {ranks} rank(s): {os.path.basename(f)} readable ({info})")
    newest = cks[max(cks)]
    step = max(cks)
    rest = [f"output.timeseries_every={100 * dt!r}", "output.checkpoint_every=0", "output.snapshot_every=0",
            f"phases.0.duration={(step + 200) * dt!r}"]
    rc, text, _ = sc.run(args, case, out, ranks, rest, restart=newest, timeout=120)
    sc.check(rc == 0, f"(b) {ranks} rank(s): restart from {os.path.basename(newest)} without the limit exits 0 "
             f"(got {rc})")
    j = sc.run_json(out)
    sc.check(j["status"] == "completed" and j["steps"] == step + 200, f"(b) {ranks} rank(s): completed at step "
             f"{step + 200} ({j['status'][:60]}, {j['steps']})")
sc.finish(args)
