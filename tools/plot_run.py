#!/usr/bin/python3
"""plot_run.py: turn a ccdm run folder into a page of PNGs.

    tools/plot_run.py RUN_DIR [--times 0.5 2.0 5.0] [--out RUN_DIR/plots]
                              [--slice 0.0015 0.0025] [--combined]

Writes into --out (default RUN_DIR/plots):
  pressure_drop.png        bottom-minus-top pressure drop vs time      (Feng & Yu 2004, Fig. 3)
  lacey_index.png          Lacey mixing index vs time                    (Fig. 4)
  force_over_weight.png    mean vertical fluid force / weight per species (Fig. 10)
  kinetic_energy.png       kinetic energy vs time (log scale)
  mean_z.png               mean height per species vs time
  profile.png              mass fraction of the first species (flotsam) per layer height, one
                           line per profile_<phase>.csv                  (Fig. 8)
  flow_pattern.png         particles whose centres lie in the thickness (y) slice
                           [1.5, 2.5] mm, drawn as circles of their true size, coloured by
                           species, at the --times (nearest snapshot)    (Figs. 1, 2, 11)
  index.html               all of the above on one page
  summary.png              (with --combined) all panels in one image

Only numpy, h5py and matplotlib (Agg) are used. Missing inputs are skipped with a note."""
import argparse
import csv
import glob
import html
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import h5py  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402

COLORS = ["tab:red", "tab:blue", "tab:green", "tab:orange", "tab:purple", "tab:brown"]


def note(msg):
    print("plot_run:", msg)


def read_timeseries(path):
    """Columns as numpy arrays (NaN for empty cells); 'phase' stays a list of strings."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        return None
    header, data = rows[0], [r for r in rows[1:] if len(r) == len(rows[0])]
    cols = {}
    for k, name in enumerate(header):
        vals = [r[k] for r in data]
        if name == "phase":
            cols[name] = vals
            continue
        cols[name] = np.array([float(v) if v != "" else np.nan for v in vals])
    return cols


def species_names(ts):
    return [k[len("mean_z_"):] for k in ts if k.startswith("mean_z_")]


def shade_phases(ax, ts):
    """Alternating light bands with the phase names, when there is more than one phase."""
    ph = ts.get("phase", [])
    if len(set(ph)) < 2:
        return
    t = ts["time"]
    start, band = 0, 0
    for i in range(1, len(ph) + 1):
        if i == len(ph) or ph[i] != ph[start]:
            end = t[i] if i < len(ph) else t[-1]
            ax.axvspan(t[start], end, color="0.92" if band % 2 == 0 else "0.98", zorder=0, lw=0)
            ax.text(t[start], 0.98, " " + ph[start], transform=ax.get_xaxis_transform(), va="top", fontsize=7,
                    color="0.4")
            start, band = i, band + 1


def time_plot(ts, keys, labels, ylabel, title, path, logy=False, hline=None):
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    shade_phases(ax, ts)
    any_data = False
    for k, (key, lab) in enumerate(zip(keys, labels)):
        y = ts.get(key)
        if y is None or np.all(np.isnan(y)):
            continue
        ok = ~np.isnan(y)
        if logy:
            ok &= y > 0
        ax.plot(ts["time"][ok], y[ok], lw=1.0, color=COLORS[k % len(COLORS)], label=lab)
        any_data = True
    if hline is not None:
        ax.axhline(hline, color="0.3", lw=0.8, ls="--")
    if logy and any_data:
        ax.set_yscale("log")
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    if len(keys) > 1 and any_data:
        ax.legend(fontsize=8)
    if not any_data:
        ax.text(0.5, 0.5, "no data", transform=ax.transAxes, ha="center")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def profile_plot(run, species, path):
    files = sorted(glob.glob(os.path.join(run, "profile_*.csv")))
    if not files:
        return None
    fig, ax = plt.subplots(figsize=(4.2, 4.8))
    for k, f in enumerate(files):
        with open(f, newline="") as fh:
            rows = list(csv.DictReader(fh))
        if not rows:
            continue
        first = [c for c in rows[0] if c.startswith("mass_fraction_")]
        if not first:
            continue
        col = first[0]
        z = np.array([0.5 * (float(r["z_lo"]) + float(r["z_hi"])) for r in rows])
        x = np.array([float(r[col]) if r[col] != "" else np.nan for r in rows])
        phase = os.path.basename(f)[len("profile_"):-len(".csv")]
        ax.plot(x, z * 1e3, "o-", ms=3, lw=1, color=COLORS[k % len(COLORS)], label=phase)
    ax.axvline(0.5, color="0.6", lw=0.8, ls=":")
    ax.set_xlim(0, 1)
    ax.set_xlabel(f"{col[len('mass_fraction_'):]} mass fraction")
    ax.set_ylabel("layer height (mm)")
    ax.set_title("frozen-bed profile (Fig. 8 style)", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def snapshot_index(run):
    """[(time, step, path)] of every particles_*.h5, sorted by time."""
    out = []
    for f in glob.glob(os.path.join(run, "particles_*.h5")):
        try:
            with h5py.File(f, "r") as h:
                out.append((float(np.ravel(h.attrs["time"])[0]), int(np.ravel(h.attrs["step"])[0]), f))
        except (OSError, KeyError) as e:
            note(f"skipping {f}: {e}")
    return sorted(out)


def domain_box(run):
    """(lo, hi) of the domain: run.json's case, else a fields file, else None."""
    try:
        with open(os.path.join(run, "run.json")) as f:
            case = json.load(f).get("case")
        if isinstance(case, str):
            lo = hi = None
            # the resolved YAML: look for "lo: [..]" and "hi: [..]" under domain (no YAML module needed)
            in_domain = False
            for line in case.splitlines():
                s = line.strip()
                if line.startswith("domain"):
                    in_domain = True
                    continue
                if in_domain and line and not line[0].isspace():
                    in_domain = False
                if in_domain and s.startswith("lo:"):
                    lo = [float(v) for v in s[3:].strip(" []").split(",")]
                if in_domain and s.startswith("hi:"):
                    hi = [float(v) for v in s[3:].strip(" []").split(",")]
            if lo and hi:
                return np.array(lo), np.array(hi)
        elif isinstance(case, dict) and "domain" in case:
            return np.array(case["domain"]["lo"], float), np.array(case["domain"]["hi"], float)
    except (OSError, ValueError, KeyError, TypeError):
        pass
    fields = sorted(glob.glob(os.path.join(run, "fields_*.h5")))
    if fields:
        with h5py.File(fields[0], "r") as h:
            o, d, c = (np.array(h.attrs[k], float) for k in ("origin", "spacing", "cells"))
            return o, o + d * c
    return None


def flow_pattern_plot(run, times, yslice, species, path):
    snaps = snapshot_index(run)
    if not snaps:
        return None
    if not times:  # default: up to 4 snapshots spread over the run
        idx = np.unique(np.linspace(0, len(snaps) - 1, min(4, len(snaps))).round().astype(int))
        chosen = [snaps[i] for i in idx]
    else:
        chosen = [min(snaps, key=lambda s: abs(s[0] - t)) for t in times]
    box = domain_box(run)
    n = len(chosen)
    width = 2.2
    if box is not None:
        aspect = (box[1][2] - box[0][2]) / max(box[1][0] - box[0][0], 1e-30)
    else:
        aspect = 4.0
    fig, axes = plt.subplots(1, n, figsize=(width * n + 0.6, min(width * aspect, 9.0) + 0.8), squeeze=False)
    for ax, (t, step, f) in zip(axes[0], chosen):
        with h5py.File(f, "r") as h:
            x = np.asarray(h["position"])
            d = np.asarray(h["diameter"])
            sp = np.asarray(h["species"])
        sel = (x[:, 1] >= yslice[0]) & (x[:, 1] <= yslice[1]) if len(x) else np.zeros(0, bool)
        for s in np.unique(sp[sel]) if sel.any() else []:
            m = sel & (sp == s)
            ec = EllipseCollection(d[m], d[m], np.zeros(m.sum()), units="xy", offsets=x[m][:, [0, 2]],
                                   offset_transform=ax.transData, facecolors=COLORS[int(s) % len(COLORS)],
                                   edgecolors="none")
            ax.add_collection(ec)
        if box is not None:
            ax.set_xlim(box[0][0], box[1][0])
            ax.set_ylim(box[0][2], box[1][2])
        elif len(x):
            ax.set_xlim(x[:, 0].min(), x[:, 0].max())
            ax.set_ylim(x[:, 2].min(), x[:, 2].max())
        ax.set_aspect("equal")
        ax.set_title(f"t = {t:.3g} s", fontsize=9)
        ax.set_xticks([])
        ax.set_yticks([])
    names = species or [f"species {k}" for k in range(int(max(sp.max() + 1, 1)) if len(sp) else 0)]
    handles = [plt.Line2D([], [], marker="o", ls="", color=COLORS[k % len(COLORS)], label=name)
               for k, name in enumerate(names)]
    if handles:
        fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8, frameon=False)
    fig.suptitle(f"particles with {yslice[0] * 1e3:g} mm <= y <= {yslice[1] * 1e3:g} mm", fontsize=9)
    fig.tight_layout(rect=(0, 0.05, 1, 0.96))
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return path


def combined(pngs, path):
    imgs = [plt.imread(p) for p in pngs]
    cols = 2
    rows = math.ceil(len(imgs) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(12, 4.2 * rows), squeeze=False)
    for ax in axes.ravel():
        ax.axis("off")
    for ax, im in zip(axes.ravel(), imgs):
        ax.imshow(im)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write_index(run, out, pngs):
    title = os.path.basename(os.path.abspath(run))
    parts = [f"<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>ccdm run {html.escape(title)}</title>"
             "<style>body{font-family:sans-serif} img{max-width:48%;margin:4px;border:1px solid #ddd}</style>"
             f"</head><body><h1>ccdm run {html.escape(title)}</h1>"]
    try:
        with open(os.path.join(run, "run.json")) as f:
            rj = json.load(f)
        keys = ["status", "ranks", "steps", "simulated_time", "wall_seconds", "particle_steps_per_second"]
        parts.append("<p>" + ", ".join(f"{k}: {html.escape(str(rj.get(k)))}" for k in keys if k in rj) + "</p>")
    except (OSError, ValueError):
        pass
    for p in pngs:
        name = os.path.relpath(p, out)
        parts.append(f"<a href='{html.escape(name)}'><img src='{html.escape(name)}' alt='{html.escape(name)}'></a>")
    parts.append("</body></html>\n")
    path = os.path.join(out, "index.html")
    with open(path, "w") as f:
        f.write("\n".join(parts))
    return path


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("run", help="run folder (timeseries.csv, profile_*.csv, particles_*.h5, run.json)")
    ap.add_argument("--times", type=float, nargs="*", default=None, help="flow-pattern times (s); nearest snapshot")
    ap.add_argument("--out", default=None, help="output folder (default RUN/plots)")
    ap.add_argument("--slice", type=float, nargs=2, default=[0.0015, 0.0025], metavar=("YLO", "YHI"),
                    help="thickness slice of the flow pattern, m (default 0.0015 0.0025)")
    ap.add_argument("--combined", action="store_true", help="also write summary.png with every panel")
    a = ap.parse_args(argv)
    out = a.out or os.path.join(a.run, "plots")
    os.makedirs(out, exist_ok=True)
    pngs = []
    ts_path = os.path.join(a.run, "timeseries.csv")
    species = []
    if os.path.exists(ts_path):
        ts = read_timeseries(ts_path)
        species = species_names(ts)
        P = lambda n: os.path.join(out, n)  # noqa: E731
        pngs.append(time_plot(ts, ["pressure_drop"], ["pressure drop"], "pressure drop (Pa)",
                              "bed pressure drop (Fig. 3 style)", P("pressure_drop.png")))
        pngs.append(time_plot(ts, ["lacey_index"], ["M"], "Lacey index M", "mixing index (Fig. 4 style)",
                              P("lacey_index.png")))
        pngs.append(time_plot(ts, [f"fz_fluid_over_weight_{s}" for s in species], species, "mean $F_z$ / weight",
                              "fluid force over weight (Fig. 10 style)", P("force_over_weight.png"), hline=1.0))
        pngs.append(time_plot(ts, ["kinetic_energy"], ["E"], "kinetic energy (J)", "kinetic energy",
                              P("kinetic_energy.png"), logy=True))
        pngs.append(time_plot(ts, [f"mean_z_{s}" for s in species], species, "mean height (m)",
                              "mean height per species", P("mean_z.png")))
    else:
        note(f"no {ts_path}")
    p = profile_plot(a.run, species, os.path.join(out, "profile.png"))
    if p:
        pngs.append(p)
    else:
        note("no profile_*.csv")
    p = flow_pattern_plot(a.run, a.times, a.slice, species, os.path.join(out, "flow_pattern.png"))
    if p:
        pngs.append(p)
    else:
        note("no particles_*.h5")
    if not pngs:
        note("nothing to plot")
        return 1
    if a.combined:
        combined(pngs, os.path.join(out, "summary.png"))
    idx = write_index(a.run, out, pngs)
    note(f"{len(pngs)} plots -> {idx}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
