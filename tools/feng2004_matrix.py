#!/usr/bin/python3
"""feng2004_matrix.py: run the Feng & Yu (2004) case matrix from one shared settled packing.

    tools/feng2004_matrix.py [--out ROOT] [--only PATTERN]... [--jobs N] [--ranks K]
                             [--time-limit SECONDS] [--smoke] [--set KEY=VALUE]...
    tools/feng2004_matrix.py --list   [--only PATTERN]...
    tools/feng2004_matrix.py --status [--out ROOT] [--only PATTERN]...
    tools/feng2004_matrix.py --freeze-now [--freeze-duration S] [--only PATTERN]...   (frozen bed of where a run is)
    tools/feng2004_matrix.py --settle-only | --task I      (one piece; what jobs/feng2004_array.slurm runs)

The matrix is every cases/feng2004/feng2004-*.yaml except feng2004-settle.yaml (--cases DIR
for another folder). Each matrix case file holds the paper's whole protocol (random packing,
settle, fluidize, freeze); here it runs instead from the packing that feng2004-settle.yaml
leaves in ROOT/settle: the driver drops the case's settle phase and passes

    --set 'insertion={method: checkpoint, file: ROOT/settle/checkpoint_NNNNNN.h5}'
    --set 'phases=[<the case's phases without settle>]'

so the time of every run starts at 0 when the gas comes on (cases/feng2004/README.md).

What it does, in order:
  1. the settle run, into ROOT/settle, unless it completed already (then its newest
     checkpoint is the shared packing);
  2. every selected case into ROOT/<case name>, --jobs N at a time on --ranks K ranks each:
     a completed run is skipped; a run folder with a checkpoint that did not complete (stopped
     by a signal, --time-limit, a crash, a killed machine) continues from its newest checkpoint
     with `ccdm run --restart`; a run that failed numerically (exit 3) is left alone unless
     --retry-failed; anything else starts anew;
  3. a status table: status from run.json, simulated time reached of the total, wall time.

--time-limit S sends SIGTERM to the running ccdm processes after S wall seconds (they write
a checkpoint and stop) and starts nothing new: run again to continue. SIGINT/SIGTERM to the
driver do the same. The log of each run is ROOT/<name>/ccdm.log (appended per sitting), and
ROOT/<name>/sittings.csv has one row per ccdm process (start, wall seconds, ranks, exit code,
simulated time from and to): the run's wall time is their sum.

--smoke shrinks every case to a tiny bed (450 particles in 6.5 x 8.1 x 39 mm, 2 x 1 x 12
cells, soft spheres with a 4x longer step, settle 0.08 s, fluidize 0.06 s, freeze 0.02 s):
the whole chain in seconds, for the CTest (tests/feng2004) and for trying a set-up.

--freeze-now runs, for every selected case with a checkpoint, the case's freeze phase (gas
off; --freeze-duration S to shorten it) from the run's newest checkpoint into
ROOT/<case name>/freeze_at_<T>s (T: seconds after the gas came on), without touching the run:
the frozen-bed profile (profile_freeze.csv) of a run that has not reached the end of its
fluidization, and of a later state after it continues. The figures command reads the newest
such profile when the run has none of its own.

Exit code: 0 every selected run completed; 3 stopped by --time-limit or a signal (run again
to continue); 1 a run failed; 2 bad arguments or case files.
Needs /usr/bin/python3 with PyYAML (Debian: python3-yaml)."""
import argparse
import fnmatch
import glob
import json
import os
import re
import shlex
import signal
import subprocess
import sys
import time

import yaml

YAML_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SETTLE = "feng2004-settle"

# --smoke: a tiny version of every case (applied to the settle case and to every matrix case,
# so the packing fits): 400 x 1 mm + 50 x 2 mm in a 6.5 x 8.1 x 39 mm bed (settled height about
# 13 mm), 2 x 1 x 12 cells of 3.25 mm; E = 5e6 Pa so that dt = 1e-5 s resolves the collisions,
# gas every 4 DEM steps (as the CI regression test, tests/verification FENG_SETS).
SMOKE_HI = "[0.0065, 0.0081, 0.039]"
SMOKE_SETS = [f"domain.hi={SMOKE_HI}", "species.0.count=400", "species.1.count=50", "gas.cells=[2, 1, 12]",
              "materials.glass.youngs_modulus=5.0e6", "time.dt=1.0e-5", "gas.coupling_interval=4",
              "output.snapshot_every=0.02", "output.checkpoint_every=0.02", "output.lacey.cells=[2, 1, 6]",
              "output.profile.layers=6"]
SMOKE_SETTLE_SETS = ["insertion.region={lo: [0.0, 0.0, 0.0], hi: %s}" % SMOKE_HI]
SMOKE_DURATIONS = {"settle": 0.08, "fluidize": 0.06, "freeze": 0.02}

RECENT = 120.0  # s: a run folder written to this recently, with status running, is taken as running

# Blocks that must be the same in the settle case and in every matrix case: the packing is
# shared, so the bed it was made in must be the bed the case describes.
SHARED_BLOCKS = ["domain", "materials", "wall_material", "species", "contact", "insertion"]


def say(*a):
    print("feng2004_matrix:", *a, flush=True)


class CaseError(Exception):
    pass


# ---------------------------------------------------------------------------------------
# Cases


class Case:
    def __init__(self, path):
        self.path = os.path.abspath(path)
        with open(path) as f:
            self.doc = yaml.load(f, Loader=YAML_LOADER)
        if not isinstance(self.doc, dict) or "name" not in self.doc or "phases" not in self.doc:
            raise CaseError(f"{path}: not a ccdm case (no name or phases)")
        self.name = str(self.doc["name"])
        gas = self.doc.get("gas") or {}
        self.formulation = gas.get("formulation", "B")
        self.drag = gas.get("drag", "di-felice")
        self.form = gas.get("di_felice_form", "original") if self.drag == "di-felice" else "-"
        self.scheme = gas.get("coupling_scheme", 3)
        self.velocity = next((p.get("inlet_velocity") for p in self.doc["phases"] if "inlet_velocity" in p), None)

    def phases(self, smoke, drop_settle):
        out = []
        for p in self.doc["phases"]:
            if drop_settle and p.get("name") == "settle":
                continue
            p = dict(p)
            if smoke and p.get("name") in SMOKE_DURATIONS:
                p["duration"] = SMOKE_DURATIONS[p["name"]]
            out.append(p)
        return out


def priority(c):
    """Order of the matrix (the array index, and what --jobs starts first): the paper's own
    reading first, 1.3 m/s first; then Ergun + Wen & Yu, Di Felice original, schemes 1 and 2."""
    if c.scheme != 3:
        fam = 3
    else:
        fam = {"feng2004": 0, "-": 1, "original": 2}.get(c.form, 4)
    u = {1.3: 0, 1.2: 1, 1.6: 2, 1.4: 3}.get(c.velocity, 4)
    m = {"A": 0, "A-surface": 1, "B": 2}.get(c.formulation, 3)
    return (fam, u, c.scheme, m, c.name)


def load_matrix(cases_dir):
    paths = sorted(glob.glob(os.path.join(cases_dir, "feng2004-*.yaml")))
    settle_path = os.path.join(cases_dir, SETTLE + ".yaml")
    if not os.path.exists(settle_path):
        raise CaseError(f"no settle case {settle_path}")
    settle = Case(settle_path)
    if [p.get("name") for p in settle.doc["phases"]] != ["settle"]:
        raise CaseError(f"{settle_path}: expected exactly one phase, named settle")
    cases = sorted((Case(p) for p in paths if os.path.abspath(p) != settle.path), key=priority)
    names = [c.name for c in cases]
    for c in cases:
        if names.count(c.name) > 1:
            raise CaseError(f"two case files have the name {c.name}")
        if c.name == "settle":
            raise CaseError(f"{c.path}: the name 'settle' is the settle run's folder")
        diff = [k for k in SHARED_BLOCKS if c.doc.get(k) != settle.doc.get(k)]
        sp = [p for p in c.doc["phases"] if p.get("name") == "settle"]
        if sp and sp[0] != settle.doc["phases"][0]:
            diff.append("phases (the settle phase)")
        if diff:
            raise CaseError(f"{c.path}: {', '.join(diff)} differ from {settle_path}; the shared packing "
                            "is made in the settle case's bed, so these must be the same")
        if not c.phases(False, True):
            raise CaseError(f"{c.path}: no phase besides settle")
    return settle, cases


def select(cases, patterns):
    """Cases (in matrix order) whose name matches any of the shell-style patterns (a plain name matches itself;
    'feng2004-*-1.3' every 1.3 m/s Di Felice case of scheme 3, '*1.3*' everything at 1.3 m/s)."""
    if not patterns:
        return list(cases)
    return [c for c in cases if any(fnmatch.fnmatchcase(c.name, p) for p in patterns)]


# ---------------------------------------------------------------------------------------
# Run folders


def checkpoint_steps(run):
    """(step, file) of the checkpoints of a run folder, oldest first by step (not by name: the
    step is padded to six digits only)."""
    out = []
    for f in glob.glob(os.path.join(run, "checkpoint_*.h5")):
        m = re.fullmatch(r"checkpoint_(\d+)\.h5", os.path.basename(f))
        if m:
            out.append((int(m.group(1)), f))
    return sorted(out)


def checkpoints(run):
    """Checkpoint files of a run folder, oldest first by step."""
    return [f for _, f in checkpoint_steps(run)]


def read_run_json(run):
    try:
        with open(os.path.join(run, "run.json")) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def last_time(run):
    """Simulated time of the last timeseries row (more recent than run.json while running)."""
    try:
        with open(os.path.join(run, "timeseries.csv"), "rb") as f:
            f.seek(0, os.SEEK_END)
            size = f.tell()
            f.seek(max(0, size - 4096))
            lines = f.read().decode(errors="replace").splitlines()
        for line in reversed(lines):
            try:
                return float(line.split(",")[0])
            except ValueError:
                continue
    except OSError:
        pass
    return None


def running_pid(run):
    """The pid of a ccdm launcher still running on this run folder (ccdm.pid, written by a
    driver), or None: a second driver never starts a run that another one is running."""
    try:
        with open(os.path.join(run, "ccdm.pid")) as f:
            pid = int(f.read().split()[0])
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            cmd = f.read().replace(b"\0", b" ").decode(errors="replace")
    except (OSError, ValueError, IndexError):
        return None
    return pid if f" {os.path.abspath(run)} " in f" {cmd} " else None


def state_of(run):
    """(state, detail): new | running | completed | resumable | failed | started."""
    pid = running_pid(run)
    if pid is not None:
        return "running", f"pid {pid}"
    rj = read_run_json(run)
    ck = checkpoints(run)
    if rj is None:
        if ck:
            return "resumable", "checkpoint without run.json"
        return ("started", "no checkpoint") if os.path.isdir(run) and os.listdir(run) else ("new", "")
    status = str(rj.get("status", ""))
    if status == "completed":
        return "completed", ""
    if status == "running":
        # not started by a driver of this machine (no live ccdm.pid), but still writing: a ccdm
        # started by hand, or by a driver on another node; after a crash this clears in 2 minutes
        try:
            age = time.time() - os.path.getmtime(os.path.join(run, "timeseries.csv"))
        except OSError:
            age = 1e9
        if age < RECENT:
            return "running", f"timeseries.csv written {age:.0f} s ago"
    stopped = status == "running" or "signal" in status
    if stopped and ck:
        return "resumable", status
    if status.startswith("failed") and not stopped:
        return "failed", status
    return ("resumable", status) if ck else ("started", status)


def record_sitting(plan, t0, wall, rc, result, sim0):
    """One row of RUN/sittings.csv per ccdm process the driver ran: the whole run's wall time is
    their sum (run.json's wall_seconds is that of the last process only)."""
    path = os.path.join(plan.run, "sittings.csv")
    new = not os.path.exists(path)
    sim1 = last_time(plan.run)
    with open(path, "a") as f:
        if new:
            f.write("started_utc,wall_seconds,ranks,exit_code,result,sim_time_from,sim_time_to\n")
        f.write(f"{time.strftime('%Y-%m-%dT%H:%M:%SZ', time.gmtime(t0))},{wall:.1f},{plan.ranks},{rc},{result},"
                f"{'' if sim0 is None else f'{sim0:.6g}'},{'' if sim1 is None else f'{sim1:.6g}'}\n")


def clean_fresh(run):
    """A run that has to start anew: remove the outputs of the earlier attempt (no checkpoint
    to continue from), so that no stale snapshot is left in the series."""
    pats = ["particles_*.h5", "fields_*.h5", "*.xdmf", "profile_*.csv", "timeseries.csv", "run.json",
            "checkpoint_*.h5.tmp", "sittings.csv"]
    for p in pats:
        for f in glob.glob(os.path.join(run, p)):
            os.remove(f)


# ---------------------------------------------------------------------------------------
# Commands


class Plan:
    """How one run is launched (the same arguments on every sitting: a restart must see the
    same case as the run it continues)."""

    def __init__(self, a, case, run, sets, total):
        self.a, self.case, self.run, self.sets, self.total = a, case, run, sets, total
        self.label = case.name

    def command(self, restart):
        a = self.a
        cmd = [a.ccdm, "run", self.case.path, "--out", self.run, "--quiet"]
        for s in self.sets:
            cmd += ["--set", s]
        if restart:
            cmd += ["--restart", restart]
        return launcher(a, self.ranks) + cmd

    @property
    def ranks(self):
        return self.a.settle_ranks if self.case.name == SETTLE else self.a.ranks


def launcher(a, ranks):
    if a.launcher == "":
        return []
    return shlex.split(a.launcher.format(ranks=ranks))


def flow(obj):
    """A YAML flow text of a case fragment for --set, keys in file order. PyYAML reads the case's
    `gas: off` as a boolean; it is written back as off."""
    if isinstance(obj, dict):
        return "{" + ", ".join(f"{k}: {'off' if obj[k] is False else ('on' if obj[k] is True else flow(obj[k]))}"
                               for k in obj) + "}"
    if isinstance(obj, (list, tuple)):
        return "[" + ", ".join(flow(v) for v in obj) + "]"
    if isinstance(obj, str):
        return obj if re.fullmatch(r"[A-Za-z0-9_./+-]+", obj) else json.dumps(obj)
    return repr(obj)


def settle_plan(a, settle):
    phases = settle.phases(a.smoke, False)
    # the user's --set reach the settle run too (the bed must stay the same), except the phases,
    # whose indices count the matrix cases' phases without settle
    user = [x for x in a.set if not x.startswith("phases")]
    sets = (SMOKE_SETS + SMOKE_SETTLE_SETS + [f"phases={flow(phases)}"] if a.smoke else []) + user
    return Plan(a, settle, os.path.join(a.out, "settle"), sets, sum(p["duration"] for p in phases))


def case_plan(a, case, packing):
    phases = case.phases(a.smoke, True)
    # a checkpoint (.h5) carries the contact history too; a packing CSV (--packing) does not
    method = "file" if packing.endswith(".csv") else "checkpoint"
    sets = (SMOKE_SETS if a.smoke else []) + [f"insertion={flow({'method': method, 'file': packing})}",
                                               f"phases={flow(phases)}"] + a.set
    return Plan(a, case, os.path.join(a.out, case.name), sets, sum(p["duration"] for p in phases))


def run_dt(run, case):
    """The time step the run used: from its run.json's resolved case (it holds the --set
    overrides, e.g. --smoke's), else the case file's."""
    rj = read_run_json(run) or {}
    doc = rj.get("case")
    if isinstance(doc, str):
        try:
            doc = yaml.load(doc, Loader=YAML_LOADER)
        except yaml.YAMLError:
            doc = None
    for d in (doc, case.doc):
        if isinstance(d, dict) and (d.get("time") or {}).get("dt"):
            return float(d["time"]["dt"])
    return 0.0


def freeze_plan(a, case):
    """The frozen bed now (--freeze-now): the case's freeze phase from the newest checkpoint of
    its run, into RUN/freeze_at_<T>s; None (with the reason) when there is nothing to freeze.
    A freeze folder already started for that checkpoint is reused (and continued if stopped)."""
    run = os.path.join(a.out, case.name)
    ck = checkpoint_steps(run)
    if not ck:
        return None, "no checkpoint"
    step, newest = ck[-1]
    phase = next((dict(p) for p in case.doc["phases"] if p.get("name") == "freeze"), None)
    if phase is None:
        return None, "the case has no freeze phase"
    if a.freeze_duration is not None:
        phase["duration"] = a.freeze_duration
    elif a.smoke:
        phase["duration"] = SMOKE_DURATIONS["freeze"]
    t_gas = step * run_dt(run, case)
    sub = os.path.join(run, f"freeze_at_{t_gas:.6g}s")
    sets = (SMOKE_SETS if a.smoke else []) + [f"insertion={flow({'method': 'checkpoint', 'file': newest})}",
                                               f"phases={flow([phase])}"] + [x for x in a.set if not x.startswith("phases")]
    plan = Plan(a, case, sub, sets, float(phase["duration"]))
    plan.label = f"{case.name}/{os.path.basename(sub)}"
    return plan, ""


def packing_of(a):
    """The shared packing: --packing, else the newest checkpoint of the completed settle run, or None."""
    if a.packing:
        return os.path.abspath(a.packing)
    run = os.path.join(a.out, "settle")
    if state_of(run)[0] != "completed":
        return None
    ck = checkpoints(run)
    return ck[-1] if ck else None


# ---------------------------------------------------------------------------------------
# Running


def session_members(sid):
    """The processes of session `sid` other than its leader (Linux /proc; [] elsewhere)."""
    pids = []
    try:
        entries = os.listdir("/proc")
    except OSError:
        return pids
    for d in entries:
        if not d.isdigit() or int(d) == sid:
            continue
        try:
            with open(f"/proc/{d}/stat") as f:
                st = f.read()
            if int(st[st.rindex(")") + 2:].split()[3]) == sid:  # state ppid pgrp session ...
                pids.append(int(d))
        except (OSError, ValueError, IndexError):
            pass
    return pids


class Runner:
    """Up to --jobs runs side by side; SIGTERM to all of them at --time-limit or on a signal."""

    def __init__(self, a):
        self.a = a
        self.running = {}  # name -> (Popen, plan, t0, log)
        self.stopping = False
        self.t_start = time.time()
        self.results = {}  # name -> "completed" | "stopped" | "failed" | "skipped"
        signal.signal(signal.SIGINT, self.on_signal)
        signal.signal(signal.SIGTERM, self.on_signal)

    def on_signal(self, signum, frame):
        if not self.stopping:
            say(f"signal {signum}: stopping the running runs (each writes a checkpoint)")
        self.stop()

    def stop(self):
        self.stopping = True
        for name, (p, *_rest) in self.running.items():
            if p.poll() is None:
                # to every process of the run's session on this machine (the ranks the launcher
                # started here first, then the launcher): Open MPI's mpiexec puts each rank in a
                # process group of its own and forwards a SIGTERM to them only after about 2 s
                for pid in session_members(p.pid) + [p.pid]:
                    try:
                        os.kill(pid, signal.SIGTERM)
                    except OSError:
                        pass

    def launch(self, plan):
        """Start one run; returns False when there is nothing to start."""
        state, detail = state_of(plan.run)
        name = plan.label
        if state == "completed":
            self.results[name] = "completed"
            return False
        if state == "running":
            say(f"{name}: already running ({detail}, another driver); not started")
            self.results[name] = "running elsewhere"
            return False
        if state == "failed" and not self.a.retry_failed:
            say(f"{name}: failed earlier ({detail}); not retried (--retry-failed to retry)")
            self.results[name] = "failed"
            return False
        restart = None
        if state == "resumable" or (state == "failed" and checkpoints(plan.run)):
            restart = checkpoints(plan.run)[-1]
        cmd = plan.command(restart)
        if self.a.dry_run:  # touches nothing
            print(shlex.join(cmd))
            self.results[name] = "dry-run"
            return False
        if restart is None and os.path.isdir(plan.run):
            clean_fresh(plan.run)
        os.makedirs(plan.run, exist_ok=True)
        log = open(os.path.join(plan.run, "ccdm.log"), "a")
        log.write(f"\n# {time.strftime('%Y-%m-%d %H:%M:%S')} {shlex.join(cmd)}\n")
        log.flush()
        say(f"{name}: {'continues from ' + os.path.basename(restart) if restart else 'starts'}"
            f" on {plan.ranks} rank(s) -> {plan.run}")
        # its own session: a Ctrl-C in the terminal reaches the driver only, which sends one SIGTERM
        p = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                             start_new_session=True)
        with open(os.path.join(plan.run, "ccdm.pid"), "w") as f:
            f.write(f"{p.pid}\n")
        self.running[name] = (p, plan, time.time(), log, last_time(plan.run) if restart else 0.0)
        return True

    def reap(self):
        done = []
        for name, (p, plan, t0, log, sim0) in self.running.items():
            rc = p.poll()
            if rc is None:
                continue
            log.close()
            try:
                os.remove(os.path.join(plan.run, "ccdm.pid"))
            except OSError:
                pass
            state, detail = state_of(plan.run)
            if rc == 0 and state == "completed":
                res = "completed"
            elif state == "resumable" or (rc == 1 and "signal" in detail):
                res = "stopped"
            else:
                res = "failed"
            self.results[name] = res
            record_sitting(plan, t0, time.time() - t0, rc, res, sim0)
            tail = "" if res != "failed" else f": exit {rc}, {detail or 'see ' + os.path.join(plan.run, 'ccdm.log')}"
            say(f"{name}: {res} after {time.time() - t0:.0f} s wall{tail}")
            done.append(name)
        for name in done:
            del self.running[name]

    def over_time(self):
        return self.a.time_limit is not None and time.time() - self.t_start > self.a.time_limit

    def run_all(self, plans):
        queue = list(plans)
        while queue or self.running:
            self.reap()
            if self.over_time() and not self.stopping:
                say(f"--time-limit {self.a.time_limit:g} s reached: stopping the running runs")
                self.stop()
            while queue and not self.stopping and len(self.running) < self.a.jobs:
                self.launch(queue.pop(0))
            if self.running:
                time.sleep(0.2)
            elif self.stopping:
                break
        for p in queue:
            self.results.setdefault(p.label, "not started")


# ---------------------------------------------------------------------------------------
# Status


def status_rows(a, settle, cases):
    rows = []
    plans = [settle_plan(a, settle)]
    pk = packing_of(a) or "<settle checkpoint>"
    plans += [case_plan(a, c, pk) for c in cases]
    for plan in plans:
        rj = read_run_json(plan.run) or {}
        state, detail = state_of(plan.run)
        t = last_time(plan.run)
        if t is None:
            t = rj.get("simulated_time")
        ph = ""
        if t is not None:
            acc = 0.0
            for p in plan.case.phases(a.smoke, plan.case.name != SETTLE):
                acc += p["duration"]
                ph = p.get("name", "")
                if t < acc - 1e-9:
                    break
        status = rj.get("status", "") if rj else ("" if state == "new" else state)
        m = re.search(r"stopped by signal (\d+) at step (\d+)", status)
        if m:
            status = f"stopped by signal {m.group(1)} at step {m.group(2)}"
        rows.append({"case": plan.case.name if plan.case.name != SETTLE else "settle",
                     "state": state, "status": status[:70],
                     "t": "" if t is None else f"{t:.3f}", "of": f"{plan.total:g}",
                     "phase": ph if state != "completed" else "end",
                     "wall_s": f"{rj['wall_seconds']:.0f}" if "wall_seconds" in rj else "",
                     "checkpoints": str(len(checkpoints(plan.run)))})
    return rows


def print_table(rows):
    cols = ["case", "state", "t", "of", "phase", "wall_s", "checkpoints", "status"]
    heads = {"t": "t reached (s)", "of": "of (s)", "wall_s": "wall (s)", "checkpoints": "ckpts"}
    w = {c: max(len(heads.get(c, c)), *(len(r[c]) for r in rows)) for c in cols}
    print("  ".join(heads.get(c, c).ljust(w[c]) for c in cols).rstrip())
    for r in rows:
        print("  ".join(r[c].ljust(w[c]) for c in cols).rstrip())
    sys.stdout.flush()


# ---------------------------------------------------------------------------------------


def parse(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0], epilog=__doc__.split("\n", 2)[2],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", default=os.path.join(ROOT, "cases", "feng2004"), help="folder of the case files")
    ap.add_argument("--out", default=os.path.join("runs", "feng2004"), help="root of the run folders (runs/feng2004)")
    ap.add_argument("--only", action="append", default=[], metavar="PATTERN",
                    help="cases whose name matches this shell pattern ('feng2004-B-1.3', '*-1.3*'); repeatable")
    ap.add_argument("--list", action="store_true", help="list the matrix (index, name, model, U, drag) and exit")
    ap.add_argument("--status", action="store_true", help="print the status table and exit")
    ap.add_argument("--jobs", type=int, default=1, help="runs side by side (1)")
    ap.add_argument("--ranks", type=int, default=1, help="MPI ranks per run (1)")
    ap.add_argument("--settle-ranks", type=int, default=None, help="ranks of the settle run (jobs x ranks, at most the cores here)")
    ap.add_argument("--ccdm", default=os.environ.get("CCDM", os.path.join(ROOT, "build", "bin", "ccdm")),
                    help="the ccdm binary ($CCDM, else build/bin/ccdm)")
    ap.add_argument("--launcher", default=os.environ.get("CCDM_LAUNCHER",
                                                         "mpirun --oversubscribe --bind-to none -np {ranks}"),
                    help="MPI launcher, {ranks} replaced; '' runs ccdm directly; 'srun' in a Slurm job "
                         "($CCDM_LAUNCHER)")
    ap.add_argument("--time-limit", type=float, default=None, metavar="SECONDS",
                    help="stop the runs (checkpoint) after this many wall seconds; run again to continue")
    ap.add_argument("--smoke", action="store_true", help="tiny beds and short phases (seconds per case)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="extra ccdm --set for every run (phases.*: the cases only, indices without settle)")
    ap.add_argument("--retry-failed", action="store_true", help="also retry runs that failed numerically")
    ap.add_argument("--settle-only", action="store_true", help="only the settle run")
    ap.add_argument("--packing", default=None, metavar="FILE",
                    help="start the cases from this packing instead of the settle run: a checkpoint (.h5) or a "
                         "packing CSV (species,x,y,z,vx,vy,vz,wx,wy,wz; cases/feng2004/feng2004-settled.csv is the "
                         "stored settle result; it has no contact history)")
    ap.add_argument("--task", type=int, default=None, metavar="I",
                    help="only case I of the (selected) list, 0-based; the settle run must be complete")
    ap.add_argument("--freeze-now", action="store_true",
                    help="the frozen bed of each selected run from its newest checkpoint, into RUN/freeze_at_<T>s "
                         "(the run itself is left as it is)")
    ap.add_argument("--freeze-duration", type=float, default=None, metavar="S",
                    help="with --freeze-now: the freeze phase's duration instead of the case's")
    ap.add_argument("--dry-run", action="store_true", help="print the ccdm commands instead of running them")
    ap.add_argument("--print-out", action="store_true", help="print the absolute run root and exit (job scripts)")
    a = ap.parse_args(argv)
    if a.jobs < 1 or a.ranks < 1:
        ap.error("--jobs and --ranks must be at least 1")
    if a.settle_ranks is None:  # the cores the matrix runs use, but never more than the machine has
        a.settle_ranks = max(a.ranks, min(a.jobs * a.ranks, os.cpu_count() or 1))
    a.out = os.path.abspath(a.out)
    return a


def main(argv=None):
    a = parse(argv)
    if a.print_out:
        print(a.out)
        return 0
    try:
        settle, cases = load_matrix(a.cases)
    except (CaseError, OSError, yaml.YAMLError) as e:
        say(f"error: {e}")
        return 2
    chosen = select(cases, a.only)
    if not chosen and not a.settle_only:
        say(f"no case matches {a.only}")
        return 2
    if a.list:
        print(f"{'#':>3}  {'case':44} {'model':9} {'U (m/s)':7} {'drag':12} {'form':8} scheme")
        for i, c in enumerate(chosen):
            print(f"{i:3d}  {c.name:44} {c.formulation:9} {c.velocity!s:7} {c.drag:12} {c.form:8} {c.scheme}")
        return 0
    if a.task is not None:
        if not 0 <= a.task < len(chosen):
            say(f"--task {a.task}: expected 0..{len(chosen) - 1}")
            return 2
        chosen = [chosen[a.task]]
    if a.status:
        print_table(status_rows(a, settle, chosen))
        return 0
    if a.freeze_now:
        if not a.dry_run and not os.access(a.ccdm, os.X_OK):
            say(f"error: no ccdm binary at {a.ccdm} (--ccdm or $CCDM)")
            return 2
        plans = []
        for c in chosen:
            plan, why = freeze_plan(a, c)
            if plan is None:
                say(f"{c.name}: not frozen: {why}")
            else:
                plans.append(plan)
        if not plans:
            return 1
        runner = Runner(a)
        runner.run_all(plans)
        res = [runner.results.get(p.label, "") for p in plans]
        for p, r in zip(plans, res):
            prof = os.path.join(p.run, "profile_freeze.csv")
            say(f"{p.label}: {r}" + (f" -> {prof}" if os.path.exists(prof) else ""))
        if a.dry_run or all(r == "completed" for r in res):
            return 0
        return 1 if any(r == "failed" for r in res) else 3
    if a.packing and not os.path.isfile(a.packing):
        say(f"error: --packing {a.packing}: no such file")
        return 2
    if not a.dry_run and not os.access(a.ccdm, os.X_OK):
        say(f"error: no ccdm binary at {a.ccdm} (--ccdm or $CCDM)")
        return 2
    if not a.dry_run:
        os.makedirs(a.out, exist_ok=True)
    runner = Runner(a)
    if a.task is None or a.settle_only:
        packing = packing_of(a)
        if packing is None:
            say("the shared packing: settle run first")
            runner.run_all([settle_plan(a, settle)])
            packing = packing_of(a)
            if runner.results.get(SETTLE) == "running elsewhere":
                say("wait for the settle run of the other driver, then run this again")
                return 3
    else:
        packing = packing_of(a)
    if a.dry_run and packing is None:
        packing = os.path.join(a.out, "settle", "checkpoint_NNNNNN.h5")
    if a.settle_only:
        print_table(status_rows(a, settle, []))
        return 0 if packing else (3 if runner.stopping else 1)
    if packing is None:
        print_table(status_rows(a, settle, chosen))
        if runner.stopping:
            return 3
        say(f"no shared packing: the settle run in {os.path.join(a.out, 'settle')} did not complete")
        return 1
    say(f"shared packing: {packing}")
    runner.run_all([case_plan(a, c, packing) for c in chosen])
    print_table(status_rows(a, settle, chosen))
    res = [runner.results.get(c.name, "") for c in chosen]
    if a.dry_run or all(r == "completed" for r in res):
        return 0
    if any(r == "failed" for r in res):
        return 1
    return 3


if __name__ == "__main__":
    sys.exit(main())
