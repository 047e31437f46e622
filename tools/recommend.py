#!/usr/bin/python3
"""recommend.py: the cheapest settings of the work-precision study that meet an error target.

    tools/recommend.py PROBLEM --target pressure_drop=0.02,lacey=0.05 [--results DIR]
                       [--no-physics-change] [--json OUT]

PROBLEM is a problem of tools/workprec.py (bed, fullbed, packed, fluidized, terminal) or a case
file whose name maps to one (cases/feng2004/reduced.yaml -> bed,
cases/feng2004/feng2004-B-1.3-di-felice-original.yaml -> fullbed,
cases/verification/packed_bed.yaml -> packed, ...). Reads tools/results/workprec/points.csv and prints, among the points whose
relative error on EVERY targeted quantity is within its target, the cheapest (smallest
median wall time), its --set options, and its speedup over the case's own settings (the
`base` point, measured in the same invocation of workprec.py). Such a point is on the Pareto
front of (time, errors). A point that changes the physics (Young's modulus reduction) is
flagged, and left out with --no-physics-change. Quantities: bed, fullbed: pressure_drop, lacey,
bed_height; packed, fluidized: pressure_drop; terminal: slip.
"""
import argparse
import csv
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
RESULTS = os.path.join(HERE, "results", "workprec")
CASE_TO_PROBLEM = {"reduced": "bed", "feng2004-B-1.3-di-felice-original": "fullbed", "packed_bed": "packed", "fluidized_bed": "fluidized",
                   "terminal_velocity": "terminal"}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("problem")
    ap.add_argument("--target", required=True, help="QUANTITY=relative error[,...]")
    ap.add_argument("--results", default=RESULTS)
    ap.add_argument("--no-physics-change", action="store_true")
    ap.add_argument("--json")
    a = ap.parse_args()
    prob = a.problem
    stem = os.path.splitext(os.path.basename(prob))[0]
    prob = CASE_TO_PROBLEM.get(stem, stem)
    targets = {}
    for t in a.target.split(","):
        k, v = t.split("=")
        targets[k.strip()] = float(v)
    rows = [r for r in csv.DictReader(open(os.path.join(a.results, "points.csv"))) if r["problem"] == prob]
    if not rows:
        raise SystemExit("no points for problem '%s' in %s/points.csv" % (prob, a.results))
    for k in targets:
        if "err_" + k not in rows[0]:
            raise SystemExit("unknown quantity '%s' for %s (have: %s)" %
                             (k, prob, ", ".join(c[4:] for c in rows[0] if c.startswith("err_"))))
    ok = [r for r in rows if r["status"] == "ok" and r["err_" + next(iter(targets))] != ""]
    base = next((r for r in ok if r["setting"] == "base"), None)
    meet = [r for r in ok if all(float(r["err_" + k]) <= v for k, v in targets.items())
            and not (a.no_physics_change and r["physics_change"] == "1")]
    meet.sort(key=lambda r: float(r["wall_s_median"]))
    print("problem %s, targets %s, %d of %d points meet them" %
          (prob, ", ".join("%s <= %g %%" % (k, 100 * v) for k, v in targets.items()), len(meet), len(ok)))
    if base:
        print("own settings: %.1f s, errors %s" % (float(base["wall_s_median"]),
                                                    ", ".join("%s %.2f %%" % (k, 100 * float(base["err_" + k]))
                                                              for k in targets)))
    if not meet:
        print("no point meets the target")
        return 1
    best = meet[0]
    sp = float(base["wall_s_median"]) / float(best["wall_s_median"]) if base else float("nan")
    print("cheapest: %s (%s)%s\n  %s\n  wall %.1f s, speedup %.2fx over the own settings; errors %s" % (
        best["label"], best["setting"], "  [PHYSICS CHANGE: Young's modulus reduced]" if best["physics_change"] == "1"
        else "", best["sets"] or "(no --set: the case's own settings)", float(best["wall_s_median"]), sp,
        ", ".join("%s %.2f %%" % (k, 100 * float(best["err_" + k])) for k in targets)))
    if len(meet) > 1:
        print("next cheapest:")
        for r in meet[1:4]:
            print("  %-28s %.1f s  %s" % (r["label"], float(r["wall_s_median"]),
                                          ", ".join("%s %.2f %%" % (k, 100 * float(r["err_" + k])) for k in targets)))
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"problem": prob, "targets": targets, "cheapest": best, "speedup_over_own_settings": sp,
                       "own_settings": base, "meeting": [r["label"] for r in meet]}, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
