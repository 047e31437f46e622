#!/usr/bin/python3
"""SIGKILL during checkpoints and snapshots: a run writing a checkpoint and a snapshot every 50
steps is killed with SIGKILL (the whole process group: mpirun and its ranks) at random moments,
--tries times. After each kill every checkpoint_NNNNNN.h5 left (never a .tmp) opens with h5py
and holds all particles; after the last kill a --restart from the newest one completes with
status "completed"."""
import os
import random
import signal
import subprocess
import time

import stability_common as sc


def extra(p):
    p.add_argument("--ranks", type=int, default=2)
    p.add_argument("--tries", type=int, default=4)
    p.add_argument("--seed", type=int, default=12345)


args = sc.parse_args(extra)
rng = random.Random(args.seed)
case = sc.case("dem_small.yaml")
dt = 2.5e-6
sets = ["phases.0.duration=0.2", f"output.checkpoint_every={50 * dt!r}", f"output.snapshot_every={50 * dt!r}",
        f"output.timeseries_every={50 * dt!r}"]
kills = 0
last_out = None
for t in range(args.tries):
    out = os.path.join(args.workdir, f"try{t}")
    proc = subprocess.Popen(sc.command(args, case, out, args.ranks, sets), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, start_new_session=True)
    t0 = time.time()
    while time.time() - t0 < 120 and proc.poll() is None and not sc.step_files(out, "checkpoint"):
        time.sleep(0.02)
    time.sleep(rng.uniform(0.0, 1.5))
    if proc.poll() is not None:
        print(f"  try {t}: run ended before the kill (rc {proc.returncode})")
        continue
    os.killpg(proc.pid, signal.SIGKILL)
    proc.communicate()
    kills += 1
    files = sorted(os.listdir(out))
    tmps = [f for f in files if f.endswith(".tmp")]
    cks = sc.step_files(out, "checkpoint")
    print(f"  try {t}: killed after {time.time() - t0:.2f} s; checkpoints {sorted(cks)}, .tmp files {tmps}")
    sc.check(len(cks) >= 1, f"try {t}: at least one complete checkpoint left")
    for s, f in sorted(cks.items()):
        ok, info = sc.checkpoint_readable(f)
        sc.check(ok and info == (s, 300), f"try {t}: {os.path.basename(f)} readable, step {s}, 300 particles ({info})")
    if cks:
        last_out = out
sc.require(kills >= 1, f"at least one run was killed ({kills} of {args.tries})")
sc.require(last_out is not None, "a killed run left a checkpoint")
newest = sc.last_file(last_out, "checkpoint")
ok, (step, _) = sc.checkpoint_readable(newest)
rest = [f"phases.0.duration={(step + 400) * dt!r}", "output.checkpoint_every=0", "output.snapshot_every=0"]
rc, text, wall = sc.run(args, case, last_out, args.ranks, rest, restart=newest)
sc.require(rc == 0, f"restart from {os.path.basename(newest)} exits 0", text)
j = sc.run_json(last_out)
sc.check(j["status"] == "completed" and j["steps"] == step + 400, f"run.json: completed at step {step + 400}")
sc.finish(args)
