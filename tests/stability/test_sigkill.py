#!/usr/bin/python3
"""SIGKILL during checkpoints and snapshots: a run writing a checkpoint and a snapshot every 50
steps is killed with SIGKILL (mpirun and every rank: Open MPI puts each rank in its own process
group, so killing mpirun's group alone leaves the ranks running and writing) at random moments,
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
    p.add_argument("--no-snapshots", action="store_true", help="checkpoints only (no particles_*.h5)")


def children(pid):
    """Direct children of pid (from /proc)."""
    kids = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as f:
                    st = f.read()
                if int(st[st.rindex(")") + 2:].split()[1]) == pid:
                    kids.append(int(d))
            except (OSError, ValueError):
                pass
    return kids


def run_pids(pid):
    """pid and all its descendants."""
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        out.append(p)
        todo += children(p)
    return out


def alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            st = f.read()
        return st[st.rindex(")") + 2] != "Z"
    except OSError:
        return False


args = sc.parse_args(extra)
rng = random.Random(args.seed)
case = sc.case("dem_small.yaml")
dt = 2.5e-6
snap = 0 if args.no_snapshots else 50 * dt
sets = ["phases.0.duration=0.2", f"output.checkpoint_every={50 * dt!r}", f"output.snapshot_every={snap!r}",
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
    victims = run_pids(proc.pid)
    for pid in victims:  # the ranks (Open MPI gives each its own process group) and mpirun
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    proc.communicate()
    t1 = time.time()
    while time.time() - t1 < 10 and any(alive(p) for p in victims):
        time.sleep(0.05)
    sc.require(not any(alive(p) for p in victims), f"try {t}: every process of the run is gone")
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
rest = [f"phases.0.duration={(step + 400) * dt!r}", "output.checkpoint_every=0", f"output.snapshot_every={snap!r}"]
rc, text, wall = sc.run(args, case, last_out, args.ranks, rest, restart=newest)
sc.require(rc == 0, f"restart from {os.path.basename(newest)} exits 0", text)
j = sc.run_json(last_out)
sc.check(j["status"] == "completed" and j["steps"] == step + 400, f"run.json: completed at step {step + 400}")
sc.finish(args)
