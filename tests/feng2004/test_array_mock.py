#!/usr/bin/python3
"""jobs/feng2004_array.slurm (or .pbs, --scheduler pbs) end to end with stand-ins for the
scheduler's commands (there is no Slurm or PBS here): the stand-in sbatch / qsub runs the job
script at once (each array index in turn, with the variables a job sees), and skips a job
whose afterok dependency exited non-zero; srun runs its command; scontrol and qalter record
what they were asked.

1. submitted with --time-limit 0 (every piece stops at once, as at a time limit): the settle
   job exits 3 and requeues itself (Slurm: scontrol requeue; PBS: it submits itself again,
   once here); the array waits (afterok) and is not run;
2. submitted again: the settle job makes the packing, each array task completes its case
   (--smoke, two cases), nothing requeued;
3. submitted a third time: every task finds its run completed and exits 0.

    test_array_mock.py --ccdm BUILD/bin/ccdm --work DIR [--scheduler slurm|pbs]
"""
import argparse
import json
import os
import shutil
import stat
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CASES = ["feng2004-A-1.3", "feng2004-B-1.3"]
failures = []

SBATCH = r'''#!/usr/bin/python3
# stand-in sbatch: runs the job now; --array runs every index; afterok:<id> skips the job
# when job <id> exited non-zero (as Slurm never starts it)
import os, subprocess, sys
state = os.environ["MOCK_STATE"]
args = sys.argv[1:]
opts, env, array, dep = [], dict(os.environ), None, None
while args and args[0].startswith("--"):
    a = args.pop(0)
    if a.startswith("--array="):
        lo, hi = a.split("=", 1)[1].split("-")
        array = range(int(lo), int(hi) + 1)
    elif a.startswith("--dependency=afterok:"):
        dep = a.split(":", 1)[1]
    elif a.startswith("--export=ALL,"):
        for kv in a.split(",")[1:]:
            k, v = kv.split("=", 1)
            env[k] = v
    opts.append(a)
script, rest = args[0], args[1:]
os.makedirs(state, exist_ok=True)
n = len([f for f in os.listdir(state) if f.isdigit()]) + 100
job = str(n)
with open(os.path.join(state, job), "w") as f:
    f.write("pending\n")
ok = True
if dep is not None:
    with open(os.path.join(state, dep)) as f:
        ok = f.read().split()[0] == "0"
codes = []
if ok:
    for i in (array if array is not None else [None]):
        e = dict(env, SLURM_JOB_ID=f"{job}_{i}" if i is not None else job, SLURM_NTASKS="1",
                 SLURM_SUBMIT_DIR=os.getcwd())
        if i is not None:
            e["SLURM_ARRAY_TASK_ID"] = str(i)
        with open(os.path.join(state, f"out-{e['SLURM_JOB_ID']}"), "w") as out:  # --output
            r = subprocess.run(["bash", script] + rest, env=e, stdout=out, stderr=subprocess.STDOUT)
        codes.append(r.returncode)
        with open(os.path.join(state, "log"), "a") as f:
            f.write(f"job {e['SLURM_JOB_ID']} {' '.join(opts)} exit {r.returncode}\n")
else:
    with open(os.path.join(state, "log"), "a") as f:
        f.write(f"job {job} {' '.join(opts)} not run (dependency {dep} failed)\n")
    codes = [1]
with open(os.path.join(state, job), "w") as f:
    f.write(f"{max(codes) if codes else 0}\n")
print(job)
'''
SRUN = '#!/bin/bash\nexec "$@"\n'
SCONTROL = '#!/bin/bash\necho "scontrol $*" >>"$MOCK_STATE/log"\n'
QSUB = r'''#!/usr/bin/python3
# stand-in qsub (PBS Pro): runs the job now; -J runs every index; -W depend=afterok:<id> skips
# the job when job <id> exited non-zero; -v K=V,... and -V pass the environment
import os, subprocess, sys
state = os.environ["MOCK_STATE"]
args = sys.argv[1:]
env, array, dep, opts = dict(os.environ), None, None, []
while len(args) > 1:
    a = args.pop(0)
    opts.append(a)
    if a in ("-l", "-N", "-q", "-A"):
        opts.append(args.pop(0))
    elif a == "-J":
        lo, hi = args.pop(0).split("-")
        array = range(int(lo), int(hi) + 1)
        opts.append(f"{lo}-{hi}")
    elif a == "-W":
        w = args.pop(0)
        opts.append(w)
        if w.startswith("depend=afterok:"):
            dep = w.split(":", 1)[1]
    elif a == "-v":
        v = args.pop(0)
        for kv in v.split(","):
            k, val = kv.split("=", 1)
            env[k] = val
script = args[0]
os.makedirs(state, exist_ok=True)
job = str(len([f for f in os.listdir(state) if f.isdigit()]) + 100)
with open(os.path.join(state, job), "w") as f:
    f.write("pending\n")
ok = True
if dep is not None:
    with open(os.path.join(state, dep)) as f:
        ok = f.read().split()[0] == "0"
nodefile = os.path.join(state, "nodefile")
with open(nodefile, "w") as f:
    f.write("localhost\n")
codes = []
if ok:
    for i in (array if array is not None else [None]):
        e = dict(env, PBS_JOBID=f"{job}[{i}]" if i is not None else job, PBS_O_WORKDIR=os.getcwd(),
                 PBS_NODEFILE=nodefile)
        if i is not None:
            e["PBS_ARRAY_INDEX"] = str(i)
        with open(os.path.join(state, f"out-{e['PBS_JOBID']}"), "w") as out:  # -j oe
            r = subprocess.run(["bash", script], env=e, stdout=out, stderr=subprocess.STDOUT)
        codes.append(r.returncode)
        with open(os.path.join(state, "log"), "a") as f:
            f.write(f"job {e['PBS_JOBID']} {' '.join(opts)} exit {r.returncode}\n")
else:
    with open(os.path.join(state, "log"), "a") as f:
        f.write(f"job {job} {' '.join(opts)} not run (dependency {dep} failed)\n")
    codes = [1]
with open(os.path.join(state, job), "w") as f:
    f.write(f"{max(codes) if codes else 0}\n")
print(job)
'''
QALTER = '#!/bin/bash\necho "qalter $*" >>"$MOCK_STATE/log"\n'


def check(ok, what):
    print(("  ok    " if ok else "  FAIL  ") + what, flush=True)
    if not ok:
        failures.append(what)
    return ok


def finish():
    print(f"{'FAILED' if failures else 'passed'}: {len(failures)} failure(s)")
    sys.exit(1 if failures else 0)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ccdm", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--scheduler", choices=["slurm", "pbs"], default="slurm")
    a = ap.parse_args()
    script = os.path.join(ROOT, "jobs", "feng2004_array." + a.scheduler)
    slurm = a.scheduler == "slurm"
    shutil.rmtree(a.work, ignore_errors=True)
    bin_dir = os.path.join(a.work, "bin")
    os.makedirs(bin_dir)
    mocks = (("sbatch", SBATCH), ("srun", SRUN), ("scontrol", SCONTROL)) if slurm else (("qsub", QSUB),
                                                                                        ("qalter", QALTER))
    for name, text in mocks:
        p = os.path.join(bin_dir, name)
        with open(p, "w") as f:
            f.write(text)
        os.chmod(p, os.stat(p).st_mode | stat.S_IXUSR)
    out = os.path.join(a.work, "runs")
    only = [x for c in CASES for x in ("--only", c)]

    def submit(extra, what, n):
        state = os.path.join(a.work, f"state{n}")
        env = dict(os.environ, PATH=bin_dir + os.pathsep + os.environ["PATH"], MOCK_STATE=state, CCDM=a.ccdm,
                   PYTHON="/usr/bin/python3", FENG2004_MAX_RESUBMIT="1")
        for k in [k for k in env if k.startswith(("SLURM_", "PBS_"))]:
            del env[k]
        cmd = ["bash", script, "--out", out, "--smoke"] + only + extra
        t0 = time.time()
        r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=a.work, env=env)
        print(f"--- {what} ({time.time() - t0:.1f} s wall, exit {r.returncode}): {' '.join(cmd)}\n{r.stdout.rstrip()}")
        try:
            with open(os.path.join(state, "log")) as f:
                log = f.read()
        except OSError:
            log = ""
        print(log.rstrip(), flush=True)
        return r, log

    r, log = submit(["--time-limit", "0"], "submitted with --time-limit 0", 1)
    check(r.returncode == 0, "submission exits 0")
    check("array job" in r.stdout and "with 2 task" in r.stdout, "submission: settle job and an array of 2 tasks")
    first = log.split("job 100 ")[1].splitlines()[0] if "job 100 " in log else ""
    check(first.endswith("exit 3"), "settle job stopped at the time limit exits 3")
    if slurm:
        check("scontrol requeue 100" in log, "settle job requeues itself")
        array = "101"
    else:
        check("job 101 " in log and "job 102 " not in log.split("job 101 ")[0],
              "settle job submits itself again (once: FENG2004_MAX_RESUBMIT=1)")
        array = "102"
    check(f"job {array} " in log and "not run (dependency 100 failed)" in log,
          "array not run after a failed settle job (afterok)")

    r, log = submit([], "submitted again", 2)
    check(r.returncode == 0, "second submission exits 0")
    check("scontrol" not in log and log.count("job ") == 3, "nothing requeued or resubmitted when every piece completes")
    check(log.count(" exit 0") == 3, "settle job and both array tasks exit 0")
    for c in CASES:
        try:
            with open(os.path.join(out, c, "run.json")) as f:
                j = json.load(f)
        except (OSError, ValueError):
            j = {}
        check(j.get("status") == "completed", f"{c}: completed by its array task ({j.get('status')})")
        check("method: checkpoint" in str(j.get("case", "")), f"{c}: started from the shared packing")

    r, log = submit([], "submitted a third time", 3)
    check(r.returncode == 0 and log.count(" exit 0") == 3 and log.count("job ") == 3,
          "third submission: every job exits 0 at once, no requeue")
    with open(os.path.join(out, CASES[0], "ccdm.log")) as f:
        check(f.read().count("# ") == 1, f"{CASES[0]}: ccdm ran once in all (the third submission skipped it)")
    finish()


if __name__ == "__main__":
    main()
