#!/usr/bin/python3
"""Shared helpers for the robustness and restart tests (tests/stability/test_*.py).

Every test runs the real `ccdm` binary (under mpirun for more than one rank) on the small cases
in tests/data/stability/ and inspects exit codes, messages and the run folder (SPEC.md).
"""
import argparse
import glob
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.normpath(os.path.join(HERE, "..", "data", "stability"))

FAILURES = []
_ARGS = None


def parse_args(extra=None):
    p = argparse.ArgumentParser()
    p.add_argument("--ccdm", required=True)
    p.add_argument("--mpiexec", default="mpirun")
    p.add_argument("--workdir", default=None, help="kept after the test when given")
    if extra:
        extra(p)
    a = p.parse_args()
    if a.workdir is None:
        a.workdir = tempfile.mkdtemp(prefix="ccdm_stab_")
        a.keep = False
    else:
        os.makedirs(a.workdir, exist_ok=True)
        a.keep = True
    global _ARGS
    _ARGS = a
    os.environ.setdefault("OMPI_ALLOW_RUN_AS_ROOT", "1")
    os.environ.setdefault("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
    return a


def case(name):
    return os.path.join(DATA, name)


def command(args, case_file, out, ranks=1, sets=(), restart=None, quiet=True):
    cmd = []
    if ranks > 1:
        cmd += [args.mpiexec, "--oversubscribe", "--bind-to", "none", "-np", str(ranks)]
    cmd += [args.ccdm, "run", case_file, "--out", out]
    for s in sets:
        cmd += ["--set", s]
    if restart:
        cmd += ["--restart", restart]
    if quiet:
        cmd.append("--quiet")
    return cmd


def run(args, case_file, out, ranks=1, sets=(), restart=None, env=None, timeout=300):
    """Runs ccdm to the end; returns (exit code, stdout+stderr, wall seconds)."""
    cmd = command(args, case_file, out, ranks, sets, restart)
    e = dict(os.environ)
    if env:
        e.update(env)
    t0 = time.time()
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=e, timeout=timeout)
    wall = time.time() - t0
    text = r.stdout.decode(errors="replace")
    print(f"[{wall:6.1f} s] rc={r.returncode}: {' '.join(cmd)}", flush=True)
    return r.returncode, text, wall


def check(cond, msg):
    if cond:
        print("  ok:", msg, flush=True)
    else:
        print("  FAIL:", msg, flush=True)
        FAILURES.append(msg)
    return cond


def require(cond, msg, output=None):
    """A check whose failure makes the rest of the test meaningless."""
    if not check(cond, msg):
        if output is not None:
            print("---- ccdm output ----\n" + output[-4000:] + "\n---------------------")
        finish(_ARGS)


def finish(args):
    """Exit 1 if any check failed (the work folder is kept for inspection), else 0 (removed)."""
    if FAILURES:
        if args is not None:
            print("run folders kept in", args.workdir)
        print(f"{len(FAILURES)} check(s) failed:")
        for f in FAILURES:
            print("  -", f)
        sys.exit(1)
    if args is not None and not args.keep:
        shutil.rmtree(args.workdir, ignore_errors=True)
    print("all checks passed")
    sys.exit(0)


def no_crash_text(text):
    """True if the output shows no crash (signal, uncaught exception). An MPI_Abort banner is
    not one: src/app/main.cpp ends a failed multi-rank run with MPI_Abort(code)."""
    bad = ["Segmentation fault", "terminate called", "core dumped", "Aborted (",
           "signal 11", "std::bad_alloc", "AddressSanitizer"]
    return not any(b in text for b in bad)


def step_files(out, prefix):
    """{step: path} of DIR/prefix_NNNNNN.h5 (never .tmp files)."""
    res = {}
    for f in glob.glob(os.path.join(out, prefix + "_*.h5")):
        m = re.fullmatch(prefix + r"_(\d+)\.h5", os.path.basename(f))
        if m:
            res[int(m.group(1))] = f
    return res


def last_file(out, prefix):
    files = step_files(out, prefix)
    return files[max(files)] if files else None


def read_particles(path, with_force=True):
    """Datasets of a particles_*.h5 snapshot (or /particles of a checkpoint), sorted by id."""
    with h5py.File(path, "r") as f:
        g = f["particles"] if "particles" in f else f
        ids = np.asarray(g["id"][...])
        order = np.argsort(ids, kind="stable")
        out = {}
        for k in g.keys():
            if isinstance(g[k], h5py.Dataset) and g[k].shape and g[k].shape[0] == ids.shape[0]:
                if not with_force and k == "fluid_force":
                    continue
                out[k] = np.asarray(g[k][...])[order]
        return out


def read_fields(path):
    with h5py.File(path, "r") as f:
        return {k: np.asarray(f[k][...]) for k in f.keys() if isinstance(f[k], h5py.Dataset)}


def compare_exact(a, b, what):
    """Bitwise comparison of two dicts of arrays; returns (ok, report)."""
    ok = True
    rep = []
    if sorted(a) != sorted(b):
        return False, f"{what}: different datasets {sorted(a)} vs {sorted(b)}"
    for k in sorted(a):
        x, y = a[k], b[k]
        if x.shape != y.shape:
            ok = False
            rep.append(f"{k}: shapes {x.shape} vs {y.shape}")
            continue
        same = np.array_equal(x.view(np.uint8) if x.dtype.kind == "f" else x,
                              y.view(np.uint8) if y.dtype.kind == "f" else y)
        if not same:
            ok = False
            if x.dtype.kind == "f":
                d = np.abs(x.astype(float) - y.astype(float))
                scale = max(np.max(np.abs(x)), 1e-300)
                rep.append(f"{k}: max |diff| {np.nanmax(d):.3e} (max |value| {scale:.3e}), "
                           f"{np.count_nonzero(d)} of {d.size} values differ")
            else:
                rep.append(f"{k}: {np.count_nonzero(x != y)} of {x.size} values differ")
    return ok, f"{what}: " + ("bit-identical" if ok else "; ".join(rep))


def run_json(out):
    with open(os.path.join(out, "run.json")) as f:
        return json.load(f)


def timeseries(out):
    """timeseries.csv as (header list, list of rows as string lists)."""
    with open(os.path.join(out, "timeseries.csv")) as f:
        lines = [l.rstrip("\n") for l in f if l.strip()]
    head = lines[0].split(",")
    return head, [l.split(",") for l in lines[1:]]


def column(out, name):
    head, rows = timeseries(out)
    i = head.index(name)
    return np.array([float(r[i]) if r[i] != "" else np.nan for r in rows])


def checkpoint_readable(path):
    """Opens a checkpoint with h5py and reads every dataset; returns (ok, step or error)."""
    try:
        with h5py.File(path, "r") as f:
            def visit(name, obj):
                if isinstance(obj, h5py.Dataset):
                    obj[...]
            f.visititems(visit)
            step = int(np.asarray(f["state"].attrs["step"]))
            n = f["particles"]["id"].shape[0]
            if f.attrs.get("format") not in (b"ccdm-checkpoint", "ccdm-checkpoint"):
                return False, f"format attribute {f.attrs.get('format')!r}"
        return True, (step, n)
    except Exception as e:  # noqa: BLE001 - any failure to read is the finding
        return False, repr(e)


# Material and contact numbers of the stability cases (tests/data/stability/*.yaml): glass.
RHO, E, NU = 2500.0, 1.0e8, 0.3
G = 9.81


def hertz_collision_time(d1, d2, v, rho=RHO, e=E, nu=NU):
    """Elastic Hertz contact duration t_c = 2.87 (m*^2 / (R* E*^2 v))^(1/5) (PHYSICS.md 1.4)."""
    m1, m2 = rho * np.pi / 6 * d1**3, rho * np.pi / 6 * d2**3
    ms = m1 * m2 / (m1 + m2)
    rs = (d1 / 2) * (d2 / 2) / (d1 / 2 + d2 / 2)
    es = e / (2 * (1 - nu**2))
    return 2.87 * (ms**2 / (rs * es**2 * v)) ** 0.2


def rayleigh_time(d, rho=RHO, e=E, nu=NU):
    gm = e / (2 * (1 + nu))
    return np.pi * (d / 2) * np.sqrt(rho / gm) / (0.1631 * nu + 0.8766)


def potential_energy_bound(snap0, zlo=0.0):
    """Largest kinetic energy gravity can give: sum m g (z0 - zlo - r) over the initial snapshot."""
    p = read_particles(snap0)
    d = p["diameter"]
    m = RHO * np.pi / 6 * d**3
    return float(np.sum(m * G * (p["position"][:, 2] - zlo - d / 2))), p
