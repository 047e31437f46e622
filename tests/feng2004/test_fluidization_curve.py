#!/usr/bin/python3
"""tools/fluidization_curve.py end to end on a small Feng & Yu mixture (800 x 1 mm + 100 x 2 mm in
the reduced bed's box, 0.08 s settle, the inlet velocity raised 0 -> 1.6 m/s over 0.4 s) under
both Di Felice readings. Checks: the tool writes its CSV, JSON and PNG; each bed reaches a
plateau (the fluidized bed carries most of its weight: pressure drop > 0.5 W/A; the bottom and
top half cells and the side walls carry the rest in so shallow a bed); and the minimum
fluidization velocity of the paper's reading (feng2004, C1) is 1.4-2.2 times that of the original
one (C2): Di Felice's drag differs by the factor eps between them (PHYSICS.md 2.2), which puts
U_mf 1.7-1.9 x higher under C1 (PHYSICS.md 5.3; the reduced bed, ramped over 1.6 s, gives 1.74).
"""
import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ccdm", required=True)
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    cmd = ["/usr/bin/python3", os.path.join(ROOT, "tools", "fluidization_curve.py"), "--ccdm", a.ccdm,
           "--work", a.work, "--settle", "0.08", "--ramp", "0.4",
           "--set", "species.0.count=800", "--set", "species.1.count=100"]
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    print(r.stdout)
    if r.returncode != 0:
        sys.exit("fluidization_curve.py failed (exit %d)" % r.returncode)
    for f in ("fluidization_curve.csv", "fluidization_curve.json", "fluidization_curve.png"):
        if not os.path.getsize(os.path.join(a.work, f)):
            sys.exit("empty " + f)
    res = {x["variant"]: x for x in json.load(open(os.path.join(a.work, "fluidization_curve.json")))["results"]}
    bad = []
    for name in ("original", "feng2004"):
        x = res[name]
        if not x["plateau_over_weight"] > 0.5:
            bad.append("%s: plateau %.3f W/A, expected > 0.5" % (name, x["plateau_over_weight"]))
        if not x.get("umf_rise"):
            bad.append("%s: no U_mf on the rise" % name)
    if not bad:
        ratio = res["feng2004"]["umf_rise"] / res["original"]["umf_rise"]
        print("U_mf feng2004 / original = %.3f / %.3f = %.3f" % (res["feng2004"]["umf_rise"], res["original"]["umf_rise"], ratio))
        if not 1.4 <= ratio <= 2.2:
            bad.append("U_mf ratio C1 / C2 %.3f outside [1.4, 2.2]" % ratio)
    if bad:
        sys.exit("FAILED: " + "; ".join(bad))
    print("PASSED")


if __name__ == "__main__":
    main()
