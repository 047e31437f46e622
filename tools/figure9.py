#!/usr/bin/python3
"""Feng & Yu (2004) Figure 9 reconstruction (PHYSICS.md 5.7), computed by ccdm's coupling kernels.

Runs the C++ tool `figure9` (target in src/coupling/CMakeLists.txt), which evaluates the
particle-fluid force of a uniform well-mixed packed binary bed (1 mm / 2 mm, equal solid volume,
particles at rest, U = 1 m/s) through deposit -> cell_fields -> particle_forces, and writes
figure9.csv; this script then plots figure9.png (force / particle weight against voidage, for
models B, A with the volume rule and A with the surface rule, under both Di Felice forms and
Ergun-Wen-Yu).

Usage: tools/figure9.py [--exe BUILD/src/coupling/figure9] [--out DIR]
"""
import argparse
import csv
import glob
import os
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def find_exe(root):
    hits = sorted(glob.glob(os.path.join(root, "build*", "src", "coupling", "figure9")),
                  key=os.path.getmtime, reverse=True)
    return hits[0] if hits else None


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--exe", default=None, help="path of the figure9 executable")
    ap.add_argument("--out", default=".", help="folder for figure9.csv and figure9.png")
    a = ap.parse_args()
    exe = a.exe or find_exe(root)
    if not exe or not os.path.exists(exe):
        sys.exit("figure9.py: build the figure9 target first (cmake --build BUILD --target figure9)")
    os.makedirs(a.out, exist_ok=True)
    csv_path = os.path.join(a.out, "figure9.csv")
    subprocess.run([exe, csv_path], check=True)
    with open(csv_path) as fh:
        rows = list(csv.DictReader(fh))
    eps = [float(r["eps"]) for r in rows]
    laws = [("df_original", "Di Felice, original (C2)"), ("df_feng2004", "Di Felice, feng2004 (C1)"),
            ("ergun_wen_yu", "Ergun + Wen-Yu")]
    forms = [("B", "model B", "-"), ("Avol", "model A, volume rule", "--"),
             ("Asurf", "model A, surface rule", ":")]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.8), sharey=True)
    for ax, (tag, title) in zip(axes, laws):
        for ftag, fname, ls in forms:
            for size, color in (("1mm", "tab:blue"), ("2mm", "tab:red")):
                col = "%s_%s_%s" % (tag, ftag, size)
                ax.plot(eps, [float(r[col]) for r in rows], ls, color=color,
                        label="%s, %s" % (fname, size.replace("mm", " mm")))
        ax.set_title(title)
        ax.set_xlabel("voidage $\\varepsilon$")
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("particle-fluid force / particle weight")
    axes[0].legend(fontsize=7)
    fig.suptitle("Feng & Yu (2004) Fig. 9 reconstruction: packed binary bed at rest, U = 1 m/s "
                 "(ccdm coupling kernels)")
    fig.tight_layout()
    png = os.path.join(a.out, "figure9.png")
    fig.savefig(png, dpi=120)
    print("wrote %s and %s" % (csv_path, png))


if __name__ == "__main__":
    main()
