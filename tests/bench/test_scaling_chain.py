#!/usr/bin/python3
"""The local chain of tools/scaling.py on a tiny bed: generate (strong and weak series on 1
and 2 ranks, from cases/feng2004/reduced.yaml), submit --scheduler local, collect; checks
the generated cases and job scripts and that the table holds one row per run with the
definitions of speedup and efficiency (timings themselves are never asserted).

usage: test_scaling_chain.py --ccdm EXE --mpiexec MPIEXEC --work DIR
"""
import argparse
import csv
import json
import os
import re
import shutil
import subprocess
import sys

import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
TOOL = os.path.join(ROOT, "tools", "scaling.py")
FAIL = []


def check(ok, what):
    print(("PASS  " if ok else "FAIL  ") + what, flush=True)
    if not ok:
        FAIL.append(what)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ccdm", required=True)
    ap.add_argument("--mpiexec", required=True)
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    study = os.path.join(a.work, "study")
    shutil.rmtree(study, ignore_errors=True)
    base = os.path.join(ROOT, "cases", "feng2004", "reduced.yaml")
    py = sys.executable
    subprocess.run([py, TOOL, "generate", "--out", study, "--base", base, "--series", "strong,strong-wide,weak",
                    "--ranks", "1,2", "--steps", "10", "--wide-factor", "2", "--per-rank", "900",
                    "--ranks-per-node", "1", "--time", "00:10:00"], check=True)
    st = json.load(open(os.path.join(study, "study.json")))
    check(len(st["runs"]) == 6, "generate: 6 runs (3 series x 2 rank counts), got %d" % len(st["runs"]))
    n0 = sum(s["count"] for s in yaml.safe_load(open(base))["species"])
    for r in st["runs"]:
        d = os.path.join(study, r["dir"])
        c = yaml.safe_load(open(os.path.join(d, "case.yaml")))
        n = sum(s["count"] for s in c["species"])
        want = {"strong": n0, "strong-wide": 2 * n0, "weak": 900 * r["ranks"]}[r["series"]]
        check(abs(n - want) <= len(c["species"]), "%s np%d: %d particles (expected %d)" % (r["series"], r["ranks"], n, want))
        for sched in ("slurm", "pbs"):
            t = open(os.path.join(d, "job." + sched)).read()
            flag = "-n %d " if sched == "slurm" else "-np %d "
            check(not re.search(r"@[A-Z_]+@", t) and (flag % r["ranks"]) in t and "/work/" not in t,
                  "%s np%d: job.%s filled in (ranks %d, no machine paths)" % (r["series"], r["ranks"], sched, r["ranks"]))
        t = open(os.path.join(d, "job.slurm")).read()
        check("--nodes=%d" % r["ranks"] in t, "%s np%d: job.slurm asks for %d node(s) at 1 rank per node"
              % (r["series"], r["ranks"], r["ranks"]))
    dry = subprocess.run([py, TOOL, "submit", study, "--scheduler", "slurm", "--dry-run"], stdout=subprocess.PIPE,
                         text=True, check=True).stdout
    check(dry.count("sbatch job.slurm") == 6, "submit --scheduler slurm --dry-run: one sbatch per run")
    p = subprocess.run([py, TOOL, "submit", study, "--scheduler", "local", "--max-ranks", "2", "--ccdm", a.ccdm,
                        "--mpiexec", a.mpiexec])
    check(p.returncode == 0, "submit --scheduler local: every run finished (exit %d)" % p.returncode)
    subprocess.run([py, TOOL, "collect", study], check=True)
    rows = list(csv.DictReader(open(os.path.join(study, "scaling.csv"))))
    got = sorted((r["series"], int(r["ranks"])) for r in rows)
    want = sorted((s, k) for s in ("strong", "strong-wide", "weak") for k in (1, 2))
    check(got == want, "scaling.csv: one row per series and rank count: %s" % got)
    for r in rows:
        j = json.load(open(os.path.join(study, r["series"], "np" + r["ranks"], "run", "run.json")))
        check(int(j["ranks"]) == int(r["ranks"]) and int(j["steps"]) == 10 and int(r["steps"]) == 10,
              "%s np%s: run.json ranks and 10 steps" % (r["series"], r["ranks"]))
        sp, ef, k = float(r["speedup"]), float(r["efficiency"]), int(r["ranks"])
        if k == 1:
            check(sp == 1.0 and ef == 1.0, "%s np1: speedup 1 and efficiency 1 (the reference)" % r["series"])
        else:
            check(sp > 0 and abs(ef - sp / k) < 1e-3 * ef,
                  "%s np%d: efficiency %.4g = speedup %.4g / %d" % (r["series"], k, ef, sp, k))
    md = open(os.path.join(study, "scaling.md")).read()
    check(len([l for l in md.splitlines() if l.startswith("| ")]) == 7, "scaling.md: header and 6 rows")
    check(os.path.getsize(os.path.join(study, "scaling.png")) > 1000, "scaling.png written")
    print("%d failure(s)" % len(FAIL))
    return 1 if FAIL else 0


if __name__ == "__main__":
    sys.exit(main())
