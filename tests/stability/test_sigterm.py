#!/usr/bin/python3
"""SIGTERM: a run that gets SIGTERM (sent to mpirun, to the process itself on 1 rank, or with
--target one-rank to a single rank process only) after
its first timeseries rows exits 1 with a message naming a checkpoint; that checkpoint is
readable, and `--restart` from it completes with status "completed" in run.json."""
import os
import re
import signal
import subprocess
import time

import stability_common as sc


def extra(p):
    p.add_argument("--ranks", type=int, default=1)
    p.add_argument("--target", choices=["launcher", "one-rank"], default="launcher",
                   help="signal mpirun (or the process on 1 rank), or only one rank process of mpirun")


def children(pid):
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
    return sorted(kids)


args = sc.parse_args(extra)
case = sc.case("dem_small.yaml")
out = os.path.join(args.workdir, "run")
# Long enough not to finish before the signal (0.2 s simulated = 80000 steps).
sets = ["phases.0.duration=0.2"]
cmd = sc.command(args, case, out, args.ranks, sets)
t0 = time.time()
proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, start_new_session=True)
ts = os.path.join(out, "timeseries.csv")
rows = 0
while time.time() - t0 < 120 and proc.poll() is None:
    try:
        with open(ts) as f:
            rows = sum(1 for _ in f) - 1
    except OSError:
        rows = 0
    if rows >= 3:
        break
    time.sleep(0.05)
sc.require(proc.poll() is None, f"run still going after writing {rows} timeseries rows")
if args.target == "one-rank" and args.ranks > 1:
    ranks = [k for k in children(proc.pid) if "ccdm" in open(f"/proc/{k}/cmdline").read()]
    sc.require(len(ranks) == args.ranks, f"found the {args.ranks} rank processes of mpirun ({ranks})")
    os.kill(ranks[-1], signal.SIGTERM)  # one rank only: the driver must stop all ranks together
else:
    proc.send_signal(signal.SIGTERM)
t_sig = time.time()
try:
    text = proc.communicate(timeout=120)[0].decode(errors="replace")
except subprocess.TimeoutExpired:
    os.killpg(proc.pid, signal.SIGKILL)
    text = proc.communicate()[0].decode(errors="replace")
    sc.require(False, "run stops within 120 s of SIGTERM", text)
print(f"  stopped {time.time() - t_sig:.2f} s after SIGTERM (sent after {rows} rows); output:\n{text.strip()}")
sc.check(proc.returncode == 1, f"exit code 1 (got {proc.returncode})")
sc.check(sc.no_crash_text(text), "no crash in the output")
stops = [l for l in text.splitlines() if "stopped by signal" in l]
sc.check(stops and all("stopped by signal 15 " in l for l in stops),
         f"every rank's message names signal 15 ({len(stops)} message(s))")
m = re.search(r"checkpoint written: (\S+?\.h5)", text)
sc.require(m is not None, "message names the checkpoint written", text)
ck = m.group(1)
sc.check(not ck.endswith(".tmp"), "named checkpoint is not a .tmp")
ok, info = sc.checkpoint_readable(ck)
sc.require(ok, f"checkpoint {ck} readable with h5py ({info})")
step, n = info
sc.check(n == 300, f"checkpoint holds all 300 particles ({n})")
st = sc.run_json(out)["status"]
sc.check(st.startswith("failed"), f"run.json status after the signal starts with 'failed' ({st[:60]}...)")
# Continue with a short remainder (the checkpoint step plus 2000 steps).
dt = 2.5e-6
sets2 = [f"phases.0.duration={(step + 2000) * dt!r}"]
rc, text, wall = sc.run(args, case, out, args.ranks, sets2, restart=ck)
sc.require(rc == 0, "restart from the signal checkpoint exits 0", text)
j = sc.run_json(out)
sc.check(j["status"] == "completed", f"run.json status completed ({j['status']})")
sc.check(j["steps"] == step + 2000, f"run.json steps = {step + 2000} ({j['steps']})")
t = sc.column(out, "step")
sc.check(all(t[1:] > t[:-1]), "timeseries steps strictly increasing after the restart")
sc.finish(args)
