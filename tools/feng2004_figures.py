#!/usr/bin/python3
"""feng2004_figures.py: the Feng & Yu (2004) figures and a summary table from the matrix's run folders.

    tools/feng2004_figures.py ROOT [--out DIR] [--times 0.5 1 2 3 5] [--lacey-at 1 2 3 5]
                              [--window 1.0] [--slice 0.0015 0.0025] [--only PATTERN]... [--no-figure9]

ROOT is the --out root of tools/feng2004_matrix.py: one run folder per case (ROOT/<case name>/,
and ROOT/settle, which is skipped). Every folder with a timeseries.csv is used, whatever it
reached: a run that reached only 1 s gives its curves up to 1 s, blank flow-pattern panels
after that and empty table cells for later times; a case without a folder is left out.

Time is counted from the moment the gas comes on (the start of the first phase with an
inlet_velocity), as in the paper, whether the run started from the shared packing (gas on
at 0) or ran its own settle phase (gas on at 0.6 s).

Runs are grouped into families by drag law and coupling scheme: di-felice-feng2004 (scheme
3: the paper's Figures 1-4, 8, 10, 11), ergun-wen-yu (Figs 12-14), di-felice-original, and
the schemes 1/2/3 at 1.3 m/s. Written into --out (default ROOT/figures):

  flow_<model>_<family>.png        particles with 1.5 mm < y < 2.5 mm coloured by species, one
                                   row per U, one column per --times        (Figs 1, 2, 11)
  pressure_drop_<family>.png       bed pressure drop vs time, one row per U, one column per
                                   model, the fluidized-bed value W/A dashed (Fig 3)
  lacey_<family>.png               Lacey index vs time, one panel per U, one line per model (Fig 4)
  force_over_weight_<family>.png   mean vertical fluid force / weight per species, one row
                                   per U, one column per model, 0.05 s running mean (Fig 10)
  profiles_<family>.png            frozen-bed flotsam mass fraction vs height, from
                                   profile_freeze.csv, one panel per U           (Fig 8)
  schemes_1.3.png                  Lacey index and pressure drop of schemes 1, 2, 3 at 1.3 m/s
  drag_1.3.png                     Lacey index of the drag laws at 1.3 m/s (Figs 12-14 vs 4)
  figure9.png, figure9.csv         tools/figure9.py, when the figure9 program is built
  summary.csv, summary.md          one row per run: time reached, mean and std of the pressure
                                   drop over the fluidized window, Lacey index at the
                                   --lacey-at times and at the end of fluidization, mean fluid
                                   force / weight per species, final mean heights, frozen-bed
                                   flotsam fraction of the top and bottom layers, ranks, wall
                                   seconds (summed over the driver's sittings), git revision

The fluidized window is [--window, end of fluidization reached] seconds after the gas comes
on (the transient left out); a run that did not get past --window uses the second half of
what it reached. Uses tools/plot_run.py's readers. Only numpy, h5py, matplotlib and PyYAML."""
import argparse
import csv
import fnmatch
import glob
import json
import math
import os
import re
import subprocess
import sys
import time

import matplotlib

matplotlib.use("Agg")
import h5py  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plot_run  # noqa: E402

YAML_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
MODELS = ["A", "A-surface", "B"]
MODEL_STYLE = {"A": ("black", "-"), "A-surface": ("tab:blue", "--"), "B": ("0.55", "-")}  # paper: A black, B gray
SPECIES_COLORS = plot_run.COLORS
FAMILY_TITLE = {"di-felice-feng2004": "Di Felice, feng2004 reading (the paper's)",
                "di-felice-original": "Di Felice, original reading",
                "ergun-wen-yu": "Ergun + Wen & Yu"}
FAMILY_ORDER = ["di-felice-feng2004", "ergun-wen-yu", "di-felice-original"]
G = 9.81


def note(msg):
    print("feng2004_figures:", msg, flush=True)


# ---------------------------------------------------------------------------------------
# Runs


class Run:
    """One run folder: its case (from run.json's resolved case), timeseries and snapshots."""

    def __init__(self, path):
        self.path = path
        self.name = os.path.basename(os.path.normpath(path))
        self.info = {}
        try:
            with open(os.path.join(path, "run.json")) as f:
                self.info = json.load(f)
        except (OSError, ValueError):
            pass
        case = self.info.get("case")
        if isinstance(case, str):
            try:
                case = yaml.load(case, Loader=YAML_LOADER)
            except yaml.YAMLError:
                case = None
        self.case = case if isinstance(case, dict) else {}
        gas = self.case.get("gas") or {}
        self.model = gas.get("formulation", "?")
        self.drag = gas.get("drag", "?")
        self.dff = gas.get("di_felice_form", "original") if self.drag == "di-felice" else ""
        self.scheme = int(gas.get("coupling_scheme", 3))
        phases = self.case.get("phases") or []
        self.t0 = 0.0  # gas on
        self.U = None
        for p in phases:
            if p.get("inlet_velocity") is not None:
                self.U = float(p["inlet_velocity"])
                break
            self.t0 += float(p.get("duration", 0))
        self.fluidize_duration = next((float(p["duration"]) for p in phases if p.get("inlet_velocity") is not None),
                                      None)
        self.ts = plot_run.read_timeseries(os.path.join(path, "timeseries.csv"))
        self.species = plot_run.species_names(self.ts) if self.ts else []
        self.status = str(self.info.get("status", "?"))
        self._snaps = None

    @property
    def ok(self):
        return self.ts is not None and len(self.ts.get("time", [])) > 0 and self.U is not None

    @property
    def family(self):
        return f"{self.drag}-{self.dff}" if self.drag == "di-felice" else self.drag

    def t(self):
        return self.ts["time"] - self.t0

    def fluid_mask(self):
        ph = np.array(self.ts["phase"])
        return ph == "fluidize" if (ph == "fluidize").any() else ~np.isnan(self.ts["pressure_drop"])

    def t_reached(self):
        return float(self.t()[-1])

    def snaps(self):
        if self._snaps is None:
            self._snaps = plot_run.snapshot_index(self.path)
        return self._snaps

    def snapshot_near(self, t_gas, tol):
        s = self.snaps()
        if not s:
            return None
        best = min(s, key=lambda x: abs(x[0] - self.t0 - t_gas))
        return best if abs(best[0] - self.t0 - t_gas) <= tol else None

    def wall_total(self):
        """Wall seconds of the whole run: the sum over sittings.csv (tools/feng2004_matrix.py),
        else run.json's wall_seconds (the last ccdm process only)."""
        try:
            with open(os.path.join(self.path, "sittings.csv"), newline="") as f:
                return round(sum(float(r["wall_seconds"]) for r in csv.DictReader(f)), 1)
        except (OSError, ValueError, KeyError):
            w = self.info.get("wall_seconds")
            return round(float(w), 1) if w is not None else math.nan

    def weight_per_area(self):
        """W/A of the bed: total particle weight less buoyancy over the cross-section (Pa)."""
        try:
            dom = self.case["domain"]
            area = (dom["hi"][0] - dom["lo"][0]) * (dom["hi"][1] - dom["lo"][1])
            mats = self.case["materials"]
            rho_g = float((self.case.get("gas") or {}).get("density", 1.205))
            m = 0.0
            for s in self.case["species"]:
                mat = mats[s.get("material", next(iter(mats)))]
                count = s.get("count")
                if count is None:
                    return None
                m += count * math.pi / 6 * s["diameter"] ** 3 * (mat["density"] - rho_g)
            return m * G / area
        except (KeyError, TypeError, IndexError, StopIteration):
            return None


def find_runs(root, patterns):
    runs = []
    for d in sorted(glob.glob(os.path.join(root, "*"))):
        if not os.path.isdir(d) or os.path.basename(d) in ("settle", "figures"):
            continue
        if not os.path.exists(os.path.join(d, "timeseries.csv")):
            continue
        name = os.path.basename(d)
        if patterns and not any(fnmatch.fnmatchcase(name, p) for p in patterns):
            continue
        r = Run(d)
        if not r.ok:
            note(f"skipping {d}: no timeseries rows or no gas phase in run.json")
            continue
        runs.append(r)
    return runs


def main_family(runs, family):
    """The scheme-3 runs of one family, {(model, U): run}."""
    out = {}
    for r in runs:
        if r.family == family and r.scheme == 3:
            out[(r.model, r.U)] = r
    return out


def velocities(fam):
    return sorted({u for (_, u) in fam})


def models(fam):
    return [m for m in MODELS if any(k[0] == m for k in fam)] + sorted({k[0] for k in fam} - set(MODELS))


# ---------------------------------------------------------------------------------------
# Figures


def draw_particles(ax, snap_file, yslice, box):
    """Particles with centre yslice[0] < y < yslice[1], true size, coloured by species."""
    try:
        with h5py.File(snap_file, "r") as h:
            x = np.asarray(h["position"])
            d = np.asarray(h["diameter"])
            sp = np.asarray(h["species"])
    except (OSError, KeyError) as e:
        note(f"skipping {snap_file}: {e}")
        return False
    sel = (x[:, 1] > yslice[0]) & (x[:, 1] < yslice[1]) if len(x) else np.zeros(0, bool)
    for s in np.unique(sp[sel]) if sel.any() else []:
        m = sel & (sp == s)
        ax.add_collection(EllipseCollection(d[m], d[m], np.zeros(m.sum()), units="xy", offsets=x[m][:, [0, 2]],
                                            offset_transform=ax.transData,
                                            facecolors=SPECIES_COLORS[int(s) % len(SPECIES_COLORS)],
                                            edgecolors="none"))
    return True


def flow_figure(fam, model, times, yslice, title, path, dpi=110):
    rows = [(u, fam[(model, u)]) for u in velocities(fam) if (model, u) in fam]
    if not rows:
        return None
    box = plot_run.domain_box(rows[0][1].path)
    lo, hi = (box if box is not None else (np.zeros(3), np.array([0.065, 0.0081, 0.26])))
    # show the lower part of the bed (the bed rarely rises above ~60 % of the 260 mm)
    ztop = lo[2] + min(hi[2] - lo[2], 2.2 * (hi[0] - lo[0]) + 0.02)
    ztop = hi[2] if hi[2] - lo[2] < 3 * (hi[0] - lo[0]) else ztop
    aspect = (ztop - lo[2]) / (hi[0] - lo[0])
    w = 1.4
    fig, axes = plt.subplots(len(rows), len(times), figsize=(w * len(times) + 0.8, w * aspect * len(rows) + 0.9),
                             squeeze=False)
    for i, (u, run) in enumerate(rows):
        tol = 0.51 * float((run.case.get("output") or {}).get("snapshot_every", 0.05) or 0.05)
        for j, t in enumerate(times):
            ax = axes[i][j]
            ax.set_xlim(lo[0], hi[0])
            ax.set_ylim(lo[2], ztop)
            ax.set_aspect("equal")
            ax.set_xticks([])
            ax.set_yticks([])
            s = run.snapshot_near(t, tol)
            if s is None or not draw_particles(ax, s[2], yslice, box):
                ax.text(0.5, 0.5, "not\nreached", transform=ax.transAxes, ha="center", va="center", fontsize=7,
                        color="0.5")
            if i == 0:
                ax.set_title(f"{t:g} s", fontsize=8)
            if j == 0:
                ax.set_ylabel(f"U = {u:g} m/s", fontsize=8)
    species = rows[0][1].species
    handles = [plt.Line2D([], [], marker="o", ls="", color=SPECIES_COLORS[k % len(SPECIES_COLORS)], label=n)
               for k, n in enumerate(species)]
    fig.legend(handles=handles, loc="lower center", ncol=max(1, len(handles)), fontsize=8, frameon=False)
    fig.suptitle(f"{title}\nparticles with {yslice[0] * 1e3:g} mm < y < {yslice[1] * 1e3:g} mm; time after "
                 "the gas comes on", fontsize=8)
    fig.tight_layout(rect=(0, 0.03, 1, 0.95))
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def running_mean(t, y, width):
    """Centred running mean over `width` seconds (NaNs ignored)."""
    if len(t) < 2:
        return y
    dt = np.nanmedian(np.diff(t))
    n = min(len(y), max(1, int(round(width / dt))))
    ok = ~np.isnan(y)
    num = np.convolve(np.where(ok, y, 0.0), np.ones(n), "same")
    den = np.convolve(ok.astype(float), np.ones(n), "same")
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / den, np.nan)


def grid_time_figure(fam, key_fn, ylabel, title, path, hline_fn=None, smooth=None, sharey=True):
    us, ms = velocities(fam), models(fam)
    if not us:
        return None
    fig, axes = plt.subplots(len(us), len(ms), figsize=(3.4 * len(ms) + 0.6, 2.1 * len(us) + 0.8), squeeze=False,
                             sharex=True, sharey=sharey)
    legend_done = False
    for i, u in enumerate(us):
        for j, m in enumerate(ms):
            ax = axes[i][j]
            run = fam.get((m, u))
            if i == 0:
                ax.set_title(f"model {m}", fontsize=9)
            if j == 0:
                ax.set_ylabel(f"U = {u:g} m/s\n{ylabel}", fontsize=8)
            if i == len(us) - 1:
                ax.set_xlabel("time after gas on (s)", fontsize=8)
            ax.tick_params(labelsize=7)
            if run is None:
                ax.text(0.5, 0.5, "not run", transform=ax.transAxes, ha="center", color="0.5", fontsize=8)
                continue
            fl = run.fluid_mask()
            t = run.t()[fl]
            for k, (key, lab) in enumerate(key_fn(run)):
                y = run.ts.get(key)
                if y is None:
                    continue
                y = y[fl]
                c = SPECIES_COLORS[k % len(SPECIES_COLORS)] if len(key_fn(run)) > 1 else "black"
                if smooth:
                    ax.plot(t, y, lw=0.3, color=c, alpha=0.35)
                    ax.plot(t, running_mean(t, y, smooth), lw=1.0, color=c, label=lab)
                else:
                    ax.plot(t, y, lw=0.5, color=c, label=lab)
            if hline_fn:
                h = hline_fn(run)
                if h is not None:
                    ax.axhline(h, color="0.4", lw=0.8, ls="--")
            if len(key_fn(run)) > 1 and ax.get_legend_handles_labels()[0] and not legend_done:
                ax.legend(fontsize=7)
                legend_done = True
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def lacey_figure(fam, title, path):
    us = velocities(fam)
    if not us:
        return None
    n = len(us)
    cols = min(n, 2)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.0 * rows), squeeze=False, sharey=True)
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    for ax, u in zip(axes.ravel(), us):
        for m in models(fam):
            run = fam.get((m, u))
            if run is None:
                continue
            fl = run.fluid_mask()
            c, ls = MODEL_STYLE.get(m, ("tab:green", ":"))
            ax.plot(run.t()[fl], run.ts["lacey_index"][fl], color=c, ls=ls, lw=1.0, label=f"model {m}")
        ax.set_title(f"U = {u:g} m/s", fontsize=9)
        ax.set_xlabel("time after gas on (s)", fontsize=8)
        ax.set_ylabel("Lacey index M", fontsize=8)
        ax.set_ylim(0, 1.05)
        ax.tick_params(labelsize=7)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    fig.suptitle(title + " (Fig. 4 style)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def frozen_profile_path(run, phase="freeze"):
    """(path, t) of the run's frozen-bed profile: its own profile_<phase>.csv (t: the end of its
    fluidization), else that of its newest completed freeze_at_<T>s folder
    (tools/feng2004_matrix.py --freeze-now: the bed frozen at T s after the gas came on)."""
    own = os.path.join(run.path, f"profile_{phase}.csv")
    if os.path.exists(own):
        return own, run.fluidize_duration
    best = None
    for d in glob.glob(os.path.join(run.path, "freeze_at_*s")):
        m = re.fullmatch(r"freeze_at_([0-9.e+-]+)s", os.path.basename(d))
        f = os.path.join(d, f"profile_{phase}.csv")
        if m and os.path.exists(f) and (best is None or float(m.group(1)) > best[1]):
            best = (f, float(m.group(1)))
    return best if best else (None, None)


def read_profile(run, phase="freeze"):
    """(z, flotsam mass fraction, time frozen at) of the run's frozen-bed profile, or None."""
    p, t_frozen = frozen_profile_path(run, phase)
    if p is None:
        return None
    with open(p, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or not run.species:
        return None
    col = f"mass_fraction_{run.species[0]}"
    if col not in rows[0]:
        return None
    z = np.array([0.5 * (float(r["z_lo"]) + float(r["z_hi"])) for r in rows])
    x = np.array([float(r[col]) if r[col] != "" else np.nan for r in rows])
    return z, x, t_frozen


def profiles_figure(fam, title, path):
    us = velocities(fam)
    have = {k: read_profile(r) for k, r in fam.items()}
    if not any(v is not None for v in have.values()):
        return None
    fig, axes = plt.subplots(1, len(us), figsize=(2.9 * len(us) + 0.4, 4.2), squeeze=False, sharey=True)
    for ax, u in zip(axes[0], us):
        for m in models(fam):
            pr = have.get((m, u))
            if pr is None:
                continue
            z, x, t_frozen = pr
            ok = ~np.isnan(x)
            c, ls = MODEL_STYLE.get(m, ("tab:green", ":"))
            at = f", frozen at {t_frozen:g} s" if t_frozen is not None else ""
            ax.plot(x[ok], z[ok] * 1e3, marker="o", ms=2.5, color=c, ls=ls, lw=1.0, label=f"model {m}{at}")
        ax.axvline(0.5, color="0.7", lw=0.8, ls=":")
        ax.set_xlim(0, 1)
        ax.set_title(f"U = {u:g} m/s", fontsize=9)
        ax.set_xlabel("flotsam mass fraction", fontsize=8)
        ax.tick_params(labelsize=7)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    axes[0][0].set_ylabel("layer height (mm)", fontsize=8)
    fig.suptitle(title + ": frozen-bed profiles, profile_freeze.csv (Fig. 8 style)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def comparison_figure(runs, select, label_of, order, title, path, keys=("lacey_index",)):
    """One panel per model and key at U = 1.3 m/s; one line per run chosen by `select`, in the
    order of `order` (the reference first, drawn black). Models with a single line are left out."""
    chosen = [r for r in runs if r.U is not None and abs(r.U - 1.3) < 1e-9 and select(r)]
    ms = [m for m in MODELS if len({label_of(r) for r in chosen if r.model == m}) >= 2]
    if not ms:
        return None
    ylab = {"lacey_index": "Lacey index M", "pressure_drop": "pressure drop (Pa)"}
    fig, axes = plt.subplots(len(keys), len(ms), figsize=(3.6 * len(ms) + 0.4, 2.8 * len(keys) + 0.6),
                             squeeze=False, sharex=True)
    styles = ["black", "tab:red", "tab:blue", "tab:green", "tab:orange"]
    labels = [x for x in order if x in {label_of(r) for r in chosen}]
    labels += sorted({label_of(r) for r in chosen} - set(labels))
    for j, m in enumerate(ms):
        for i, key in enumerate(keys):
            ax = axes[i][j]
            for r in chosen:
                if r.model != m:
                    continue
                fl = r.fluid_mask()
                k = labels.index(label_of(r))
                y = r.ts[key][fl]
                if key == "pressure_drop":
                    y = running_mean(r.t()[fl], y, 0.05)
                ax.plot(r.t()[fl], y, lw=0.9, color=styles[k % len(styles)], label=label_of(r))
            if i == 0:
                ax.set_title(f"model {m}, U = 1.3 m/s", fontsize=9)
            if key == "lacey_index":
                ax.set_ylim(0, 1.05)
            ax.set_ylabel(ylab.get(key, key) + (" (0.05 s mean)" if key == "pressure_drop" else ""), fontsize=8)
            ax.tick_params(labelsize=7)
            if i == len(keys) - 1:
                ax.set_xlabel("time after gas on (s)", fontsize=8)
            if ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=7)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


# ---------------------------------------------------------------------------------------
# Summary


def value_at(t, y, t_want, tol):
    """y at the sample nearest t_want, or NaN when no sample within tol."""
    if len(t) == 0:
        return math.nan
    i = int(np.argmin(np.abs(t - t_want)))
    return float(y[i]) if abs(t[i] - t_want) <= tol else math.nan


def summarize(run, lacey_at, window_start):
    fl = run.fluid_mask()
    t = run.t()[fl]
    row = {"case": run.name, "model": run.model, "U": run.U, "drag": run.drag, "di_felice_form": run.dff or "-",
           "scheme": run.scheme, "status": "stopped" if "stopped by signal" in run.status else run.status.split(":")[0], "t_reached": round(run.t_reached(), 4),
           "fluidized_until": round(float(t[-1]), 4) if len(t) else math.nan}
    if len(t):
        t_end = float(t[-1])
        w0 = window_start if t_end > window_start else 0.5 * (float(t[0]) + t_end)
        win = t >= w0
        row["window"] = f"{w0:g}-{t_end:.3g}"
        dp = run.ts["pressure_drop"][fl][win]
        row["dp_mean"] = float(np.nanmean(dp)) if np.any(~np.isnan(dp)) else math.nan
        row["dp_std"] = float(np.nanstd(dp)) if np.any(~np.isnan(dp)) else math.nan
        wa = run.weight_per_area()
        row["dp_over_W/A"] = row["dp_mean"] / wa if wa else math.nan
        lac = run.ts["lacey_index"][fl]
        tol = 0.51 * float((run.case.get("output") or {}).get("timeseries_every", 1e-3) or 1e-3) + 1e-9
        for ta in lacey_at:
            row[f"M_{ta:g}s"] = value_at(t, lac, ta, tol)
        row["M_window_mean"] = float(np.nanmean(lac[win])) if np.any(~np.isnan(lac[win])) else math.nan
        for s in run.species:
            f = run.ts.get(f"fz_fluid_over_weight_{s}")
            row[f"fz/w_{s}"] = float(np.nanmean(f[fl][win])) if f is not None else math.nan
    else:
        row["window"] = ""
    row["ranks"] = run.info.get("ranks", "")
    row["wall_s"] = run.wall_total()
    row["git_revision"] = str(run.info.get("git_revision", ""))[:12]
    for s in run.species:
        z = run.ts.get(f"mean_z_{s}")
        row[f"z_final_{s}_mm"] = float(z[-1]) * 1e3 if z is not None else math.nan
    pr = read_profile(run)
    row["frozen_flotsam_top"] = row["frozen_flotsam_bottom"] = math.nan
    row["frozen_at_s"] = pr[2] if pr is not None and pr[2] is not None else math.nan
    if pr is not None:
        x = pr[1][~np.isnan(pr[1])]
        if len(x):
            row["frozen_flotsam_bottom"], row["frozen_flotsam_top"] = float(x[0]), float(x[-1])
    return row


def fmt(v):
    if isinstance(v, float):
        if math.isnan(v):
            return ""
        return f"{v:.4g}"
    return str(v)


def write_summary(rows, out, lacey_at, window, command):
    cols = []
    for r in rows:
        for k in r:
            if k not in cols:
                cols.append(k)
    csv_path = os.path.join(out, "summary.csv")
    with open(csv_path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for r in rows:
            w.writerow([fmt(r.get(k, "")) for k in cols])
    md_path = os.path.join(out, "summary.md")
    with open(md_path, "w") as f:
        f.write("# Feng & Yu 2004 matrix: summary\n\n")
        f.write(f"Written {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} by `{command}`.\n\n")
        f.write(f"Times after the gas comes on. Pressure drop (Pa) and fluid force over weight: mean over the "
                f"fluidized window [{window:g} s, end of fluidization reached] (the second half of what was reached "
                f"when that is shorter than {window:g} s); M: Lacey index; z_final: mean height at the last row; "
                "frozen flotsam: flotsam mass fraction of the bottom and top layers of profile_freeze.csv, of the bed "
                "frozen at frozen_at_s after the gas came on (the run's own freeze phase, else its newest "
                "`tools/feng2004_matrix.py --freeze-now` folder); "
                "wall_s: wall seconds of the whole run (sum over the sittings of tools/feng2004_matrix.py, else "
                "the last ccdm process). Empty: not reached.\n\n")
        f.write("| " + " | ".join(cols) + " |\n")
        f.write("|" + "|".join("---" for _ in cols) + "|\n")
        for r in rows:
            f.write("| " + " | ".join(fmt(r.get(k, "")) for k in cols) + " |\n")
    return csv_path, md_path


# ---------------------------------------------------------------------------------------


def run_figure9(out):
    here = os.path.dirname(os.path.abspath(__file__))
    script = os.path.join(here, "figure9.py")
    if not os.path.exists(script):
        return None
    r = subprocess.run([sys.executable, script, "--out", out], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                       text=True)
    if r.returncode != 0:
        note("no figure9.png: " + r.stdout.strip().splitlines()[-1] if r.stdout.strip() else "figure9.py failed")
        return None
    return os.path.join(out, "figure9.png")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0], epilog=__doc__.split("\n", 2)[2],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("root", help="root of the run folders (tools/feng2004_matrix.py --out)")
    ap.add_argument("--out", default=None, help="output folder (ROOT/figures)")
    ap.add_argument("--times", type=float, nargs="+", default=[0.0, 0.5, 1.0, 2.0, 3.0, 5.0],
                    help="flow-pattern times after gas on (s)")
    ap.add_argument("--lacey-at", type=float, nargs="+", default=[0.5, 1.0, 2.0, 3.0, 5.0],
                    help="summary: Lacey index at these times after gas on (s)")
    ap.add_argument("--window", type=float, default=1.0, help="start of the fluidized window after gas on (s)")
    ap.add_argument("--slice", type=float, nargs=2, default=[0.0015, 0.0025], metavar=("YLO", "YHI"),
                    help="thickness slice of the flow patterns (m)")
    ap.add_argument("--only", action="append", default=[], metavar="PATTERN", help="runs whose name matches this shell pattern")
    ap.add_argument("--no-figure9", action="store_true", help="do not run tools/figure9.py")
    ap.add_argument("--dpi", type=int, default=110, help="resolution of the flow patterns (110)")
    a = ap.parse_args(argv)
    out = a.out or os.path.join(a.root, "figures")
    os.makedirs(out, exist_ok=True)
    runs = find_runs(a.root, a.only)
    if not runs:
        note(f"no run folder with a timeseries.csv under {a.root}")
        return 1
    note(f"{len(runs)} run(s): " + ", ".join(f"{r.name} ({r.t_reached():.3g} s)" for r in runs))
    pngs = []
    P = lambda n: os.path.join(out, n)  # noqa: E731
    for family in sorted({r.family for r in runs}, key=lambda f: (FAMILY_ORDER + [f]).index(f)):
        fam = main_family(runs, family)
        if not fam:
            continue
        title = FAMILY_TITLE.get(family, family) + ", scheme 3"
        for m in models(fam):
            pngs.append(flow_figure(fam, m, a.times, a.slice, f"model {m}, {title} (Figs. 1, 2, 11 style)",
                                    P(f"flow_{m}_{family}.png"), a.dpi))
        pngs.append(grid_time_figure(fam, lambda r: [("pressure_drop", "pressure drop")], "pressure drop (Pa)",
                                     f"{title}: bed pressure drop (Fig. 3 style); dashed: W/A",
                                     P(f"pressure_drop_{family}.png"), hline_fn=lambda r: r.weight_per_area()))
        pngs.append(lacey_figure(fam, title, P(f"lacey_{family}.png")))
        pngs.append(grid_time_figure(fam, lambda r: [(f"fz_fluid_over_weight_{s}", s) for s in r.species],
                                     "mean $F_z$ / weight", f"{title}: mean vertical fluid force over weight per "
                                     "species (Fig. 10 style; thick: 0.05 s running mean)",
                                     P(f"force_over_weight_{family}.png"), hline_fn=lambda r: 1.0, smooth=0.05))
        pngs.append(profiles_figure(fam, title, P(f"profiles_{family}.png")))
    pngs.append(comparison_figure(runs, lambda r: r.family == "di-felice-feng2004", lambda r: f"scheme {r.scheme}",
                                  ["scheme 3", "scheme 1", "scheme 2"],
                                  "coupling schemes 1, 2, 3 (Di Felice, feng2004 reading)", P("schemes_1.3.png"),
                                  keys=("lacey_index", "pressure_drop")))
    pngs.append(comparison_figure(runs, lambda r: r.scheme == 3, lambda r: FAMILY_TITLE.get(r.family, r.family),
                                  [FAMILY_TITLE[k] for k in FAMILY_ORDER],
                                  "drag laws at 1.3 m/s, scheme 3 (Figs. 12-14 vs 4)", P("drag_1.3.png")))
    if not a.no_figure9:
        pngs.append(run_figure9(out))
    pngs = [p for p in pngs if p]
    rows = [summarize(r, a.lacey_at, a.window) for r in
            sorted(runs, key=lambda r: (FAMILY_ORDER.index(r.family) if r.family in FAMILY_ORDER else 9, r.scheme != 3,
                                        r.scheme, MODELS.index(r.model) if r.model in MODELS else 9, r.U))]
    c, m = write_summary(rows, out, a.lacey_at, a.window, " ".join(["tools/feng2004_figures.py"] + sys.argv[1:]))
    note(f"{len(pngs)} figure(s) and {os.path.basename(c)}, {os.path.basename(m)} -> {out}")
    for p in pngs:
        print("  " + os.path.relpath(p, out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
