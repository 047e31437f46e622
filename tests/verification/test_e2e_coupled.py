#!/usr/bin/python3
"""End-to-end verification of the coupled CFD-DEM solver through the real `ccdm` binary.

Each test runs a case of cases/verification/ (with --set overrides), reads the run folder
(timeseries.csv, particles_*.h5, fields_*.h5, run.json) and compares with an analytic value
computed HERE from the resolved case's parameters (drag laws: the independent Python
formulas of tests/data/reference/make_drag_reference.py, written from PHYSICS.md 2.2).
What each test verifies, the analytic value and the tolerance: cases/verification/README.md.

usage: test_e2e_coupled.py --ccdm EXE --mpiexec MPIEXEC --test NAME [--work DIR] [--keep]
tests: terminal, packed_<law>, fluidized, formulations, parallel, feng_regression
"""
import argparse
import csv
import glob
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

import h5py
import numpy as np
import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
CASES = os.path.join(ROOT, "cases", "verification")
REF = os.path.join(ROOT, "tests", "data", "reference")
sys.path.insert(0, REF)
import make_drag_reference as drag  # noqa: E402  (independent drag formulas, PHYSICS.md 2.2)

FAILURES = []


def check(ok, what):
    print(("PASS  " if ok else "FAIL  ") + what, flush=True)
    if not ok:
        FAILURES.append(what)


# ------------------------------------------------------------------------------------------
# running ccdm and reading a run folder

class Runner:
    def __init__(self, args):
        self.exe = args.ccdm
        self.mpiexec = args.mpiexec
        self.work = args.work or tempfile.mkdtemp(prefix="ccdm_e2e_")
        self.keep = args.keep
        os.makedirs(self.work, exist_ok=True)

    def run(self, case, name, sets=(), np_=1):
        out = os.path.join(self.work, name)
        shutil.rmtree(out, ignore_errors=True)
        cmd = [self.mpiexec, "--oversubscribe", "--bind-to", "none", "-np", str(np_), self.exe, "run",
               os.path.join(CASES, case), "--out", out, "--quiet"]
        for s in sets:
            cmd += ["--set", s]
        t0 = time.time()
        r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        wall = time.time() - t0
        print("ran (%.1f s wall, exit %d): %s" % (wall, r.returncode, " ".join(cmd)), flush=True)
        if r.returncode != 0:
            print(r.stdout)
            raise SystemExit("ccdm run failed with exit code %d" % r.returncode)
        return Run(out)

    def cleanup(self):
        if not self.keep and not FAILURES:
            shutil.rmtree(self.work, ignore_errors=True)
        else:
            print("run folders kept in", self.work)


class Run:
    def __init__(self, out):
        self.out = out
        with open(os.path.join(out, "run.json")) as fh:
            self.info = json.load(fh)
        self.case = yaml.safe_load(self.info["case"])
        with open(os.path.join(out, "timeseries.csv")) as fh:
            rows = list(csv.DictReader(fh))
        self.phase = np.array([r["phase"] for r in rows])
        self.ts = {}
        for k in rows[0]:
            if k == "phase":
                continue
            self.ts[k] = np.array([float(r[k]) if r[k] not in ("", "nan") else np.nan for r in rows])

    def phase_window(self, phase, frac):
        """Rows of `phase` in the last `frac` of its duration."""
        m = self.phase == phase
        t = self.ts["time"][m]
        t0, t1 = t.min(), t.max()
        return m & (self.ts["time"] >= t1 - frac * (t1 - t0) - 1e-12)

    def last(self, kind):
        files = sorted(glob.glob(os.path.join(self.out, kind + "_*.h5")))
        return h5py.File(files[-1], "r")

    def gas(self):
        g = self.case["gas"]
        assert abs(g["density"] - drag.RHO) < 1e-12 and abs(g["viscosity"] - drag.MU) < 1e-15, \
            "the drag reference formulas assume rho_g = 1.205, mu = 1.8e-5"
        return g

    def species(self, i=0):
        s = self.case["species"][i]
        rho_p = self.case["materials"][s["material"]]["density"]
        return s, rho_p

    def gravity(self):
        return -self.case["domain"]["gravity"][2]

    def area(self):
        lo, hi = self.case["domain"]["lo"], self.case["domain"]["hi"]
        return (hi[0] - lo[0]) * (hi[1] - lo[1])


# ------------------------------------------------------------------------------------------
# drag laws: model-B per-particle force f^B(d, eps, w) (PHYSICS.md 2.1-2.2)

def f_b(law, form, d, eps, w):
    if law == "di-felice":
        f = drag.F_DF(d, eps, w)
        return f / eps if form == "original" else f
    if law == "ergun-wen-yu":
        return drag.fA_gidaspow(d, eps, w) / eps
    if law == "koch-hill":
        return drag.fA_kochhill(d, eps, w) / eps
    if law == "beetstra":
        return drag.fA_beetstra(d, eps, w) / eps
    if law == "schiller-naumann":
        return drag.f_sn(d, w)
    raise ValueError(law)


def solve_monotone(fun, target, lo, hi):
    """w with fun(w) = target for increasing fun (bisection to machine precision)."""
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if fun(mid) < target:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def terminal_slip(law, form, d, rho_p, eps, g):
    """Slip w with f^B(d, eps, w) = V_p (rho_p - rho_g) g: the model-B balance of a hovering
    particle (model A gives the same total, PHYSICS.md 2.1)."""
    weight = math.pi * d ** 3 / 6.0 * (rho_p - drag.RHO) * g
    return solve_monotone(lambda w: f_b(law, form, d, eps, w), weight, 1e-6, 100.0)


# ------------------------------------------------------------------------------------------
# tests

def sphere_slab_fraction(zc, r, a, b):
    """Volume fraction of a sphere (centre zc, radius r) between the planes z = a and z = b."""
    def cap_below(z):  # volume of the sphere below plane z
        h = min(max(z - (zc - r), 0.0), 2 * r)
        return math.pi * h * h * (3 * r - h) / 3.0
    return (cap_below(b) - cap_below(a)) / (4.0 / 3.0 * math.pi * r ** 3)


def test_terminal(R):
    ref = json.load(open(os.path.join(REF, "targets.json")))["terminal"]
    g0 = 9.81
    # cross-check of the balance solver at eps = 1 against PHYSICS.md 5.1 (targets.json)
    for d in (0.001, 0.002):
        for law, key in (("di-felice", "DiFelice"), ("schiller-naumann", "SchillerNaumann")):
            w1 = terminal_slip(law, "original", d, 2500.0, 1.0, g0)
            check(abs(w1 / ref[str(d)][key] - 1) < 1e-3,
                  "eps=1 terminal velocity %s d=%g: %.4f m/s vs PHYSICS 5.1 %.4f" % (law, d, w1, ref[str(d)][key]))
    cases = [(d, w, h, law, "B") for d, w, h in ((0.001, 0.008, 0.08), (0.002, 0.012, 0.12))
             for law in ("di-felice", "schiller-naumann")] + [(0.001, 0.008, 0.08, "di-felice", "A")]
    for d, width, height, law, form in cases:
        if True:
            dz = height / 10
            vcell = width * width * dz
            eps0 = 1.0 - math.pi * d ** 3 / 6.0 / vcell  # particle wholly inside one cell
            wt0 = terminal_slip(law, "original", d, 2500.0, eps0, g0)
            zc = 4.5 * dz  # centre of cell 4
            h = 0.5 * d + 1e-5  # the insertion region holds the sphere within 10 um of zc
            sets = ["gas.drag=" + law, "species.0.diameter=%r" % d,
                    "domain.hi=[%r,%r,%r]" % (width, width, height),
                    "insertion.region.lo=[%r,%r,%r]" % (0.5 * width - h, 0.5 * width - h, zc - h),
                    "insertion.region.hi=[%r,%r,%r]" % (0.5 * width + h, 0.5 * width + h, zc + h),
                    "phases.0.inlet_velocity=%r" % (eps0 * wt0), "gas.formulation=" + form]
            run = R.run("terminal_velocity.yaml", "terminal_%s_%g_%s" % (law, d, form), sets)
            law = "%s (%s)" % (law, form)
            s, rho_p = run.species()
            gas = run.gas()
            p, f = run.last("particles"), run.last("fields")
            z = p["position"][0, 2]
            v = p["velocity"][0]
            eps = f["voidage"][:, 0, 0]
            u = f["gas_velocity"][:, 0, 0, :]
            # the particle's share of each cell layer (1 cell across): gas velocity and voidage
            # seen by the particle
            wts = np.array([sphere_slab_fraction(z, 0.5 * d, k * dz, (k + 1) * dz) for k in range(len(eps))])
            eps_p = float(np.dot(wts, eps))
            u_p = wts @ u
            slip = float(np.linalg.norm(u_p - v))
            wt = terminal_slip(gas["drag"], gas.get("di_felice_form", "original"), s["diameter"], rho_p, eps_p,
                               run.gravity())
            vsol = float((1 - eps).sum()) * vcell
            check(abs(vsol / (math.pi * d ** 3 / 6) - 1) < 1e-6,
                  "%s d=%g: solids volume in the voidage field %.6g m^3 = V_p (particle at eps %.5f, started in "
                  "eps %.5f)" % (law, d, vsol, eps_p, eps0))
            check(abs(slip / wt - 1) < 0.01,
                  "%s d=%g: slip |u_gas - v| = %.4f m/s vs terminal velocity at eps=%.4f: %.4f m/s (err %.3f %%)"
                  % (law, d, slip, eps_p, wt, 100 * (slip / wt - 1)))
            win = run.phase_window("hover", 0.2)
            fw = run.ts["fz_fluid_over_weight_p"][win]
            check(abs(fw.mean() - 1) < 0.01,
                  "%s d=%g: fz_fluid / weight over the last 20 %% = %.4f (1 within 1 %%)" % (law, d, fw.mean()))
            check(z - 0.5 * d > d and z + 0.5 * d < height - d,
                  "%s d=%g: particle hovers clear of floor and lid: z = %.4f m (started at %.4f m)" % (law, d, z, zc))
            check(abs(v[2]) < 0.01 * wt,
                  "%s d=%g: particle steady (hovering): v_z = %.4g m/s, |v_z| < 1 %% of w_t" % (law, d, v[2]))


def packed_prediction(run, fields):
    """Pressure drop between the bottom and top cell-layer centres predicted by the drag law
    from the MEASURED layer voidage: -dP/dz = n f^B(eps, U/eps) = (1-eps)/V_p f^B per layer,
    integrated with the trapezoid rule between the cell centres (the staggered faces carry the
    mean of their two cells)."""
    gas = run.gas()
    s, _ = run.species()
    d = s["diameter"]
    vp = math.pi * d ** 3 / 6.0
    U = [ph for ph in run.case["phases"] if ph.get("gas", True)][-1]["inlet_velocity"]
    eps = fields["voidage"][:].mean(axis=(1, 2))
    dz = float(fields.attrs["spacing"][2])
    gk = np.array([(1 - e) / vp * f_b(gas["drag"], gas.get("di_felice_form", "original"), d, e, U / e)
                   if e < 1 else 0.0 for e in eps])
    return dz * (0.5 * gk[0] + gk[1:-1].sum() + 0.5 * gk[-1]), eps


def bed_state(run):
    p = run.last("particles")
    z = p["position"][:, 2]
    r = 0.5 * p["diameter"][:]
    n = len(z)
    # bed height: mean top of the 5 % highest particles; mean voidage below it
    top = np.sort(z + r)[-max(1, n // 20):].mean()
    eps = 1 - (math.pi / 6 * (p["diameter"][:] ** 3).sum()) / (run.area() * top)
    return n, top, eps, z.mean()


def test_packed(R, law, form="original", sets=(), name=None, tol=0.02, np_=1):
    sets = ["gas.drag=" + law, "gas.di_felice_form=" + form] + list(sets)
    run = R.run("packed_bed.yaml", name or "packed_%s_%s" % (law, form), sets, np_)
    win = run.phase_window("flow", 0.5)
    dp = float(np.mean(run.ts["pressure_drop"][win]))
    f = run.last("fields")
    pred, eps = packed_prediction(run, f)
    n, h, eb, _ = bed_state(run)
    gas = run.gas()
    s, rho_p = run.species()
    d = s["diameter"]
    vp = math.pi * d ** 3 / 6.0
    U = [ph for ph in run.case["phases"] if ph.get("gas", True)][-1]["inlet_velocity"]
    dz = float(f.attrs["spacing"][2])
    label = "%s (%s, %s)" % (law, form, " ".join(sets[2:]) or "B")
    print("  bed: %d particles, height %.5f m, mean voidage %.4f; layer voidage %s" %
          (n, h, eb, np.array2string(eps[eps < 1], precision=3)))
    # (a) inside the bed (bottom layer centre to the centre of the layer 3 cells below the
    # top of the bed): pressure field vs the drag law integrated over the measured layers
    ktop = int(h / dz) - 3
    p = f["pressure"][:].mean(axis=(1, 2))
    gk = np.array([(1 - e) / vp * f_b(gas["drag"], gas.get("di_felice_form", "original"), d, e, U / e) for e in eps[:ktop + 1]])
    pin = dz * (0.5 * gk[0] + gk[1:-1].sum() + 0.5 * gk[-1])
    check(abs((p[0] - p[ktop]) / pin - 1) < tol,
          "packed bed %s: pressure difference inside the bed (layers 0..%d) %.3f Pa vs drag law at the measured "
          "layer voidage %.3f Pa (err %.2f %%, tol %.0f %%)" % (label, ktop, p[0] - p[ktop], pin,
                                                                100 * ((p[0] - p[ktop]) / pin - 1), 100 * tol))
    # (b) the whole column: time-averaged pressure_drop (bottom minus top cell-layer centre) vs
    # the drag law at the measured voidage of every layer, trapezoid rule between the centres
    check(abs(dp / pred - 1) < tol,
          "packed bed %s: time-averaged pressure_drop %.3f Pa vs drag law at the measured layer voidage %.3f Pa "
          "(err %.2f %%, tol %.0f %%)" % (label, dp, pred, 100 * (dp / pred - 1), 100 * tol))
    # for information: a uniform bed of the measured mean voidage and (top-5 %) height
    pbed = (1 - eb) / vp * f_b(gas["drag"], gas.get("di_felice_form", "original"), d, eb, U / eb) * (h - 0.5 * dz)
    print("  (uniform bed of voidage %.4f up to %.5f m would give %.3f Pa)" % (eb, h, pbed))
    ke = run.ts["kinetic_energy"][win].max()
    mass = n * vp * rho_p
    vrms = math.sqrt(2 * ke / mass)
    check(vrms < 0.01, "packed bed %s stays packed: rms particle velocity %.3g m/s < 0.01 m/s" % (label, vrms))
    return run, dp, bed_state(run)


def snapshots(run):
    out = {}
    for fn in sorted(glob.glob(os.path.join(run.out, "particles_*.h5"))):
        h = h5py.File(fn, "r")
        out[round(float(h.attrs["time"]), 9)] = h
    return out


def fluidized_check(run, label, skip=0.3, tol=0.03):
    """Time-averaged pressure_drop of a fluidized bed vs its buoyant weight over the area,
    W_b/A, with (i) the whole-bed momentum balance over the window [t_a, t_end] (the particles'
    momentum change from the snapshots, divided by the window) and (ii) the share of the bottom
    cell layer that lies below the bottom cell centre: pressure_drop is taken from that centre
    (SPEC.md), and the staggered gas momentum puts half of a cell's particle force on each side
    of its centre, so half of layer 0's fluid force (fraction phi_0, snapshots) is not in it."""
    s, rho_p = run.species()
    d = s["diameter"]
    mp = math.pi * d ** 3 / 6.0 * rho_p
    n = int(run.info["n_particles"])
    g = run.gravity()
    A = run.area()
    wb = n * mp * (1 - drag.RHO / rho_p) * g
    ph = [p for p in run.case["phases"] if p.get("gas", True)][-1]
    snaps = snapshots(run)
    t_end = max(snaps)
    t_phase0 = t_end - ph["duration"]
    t_a = min(t for t in snaps if t >= t_phase0 + skip - 1e-9)
    T = t_end - t_a
    dmom = mp * (float(snaps[t_end]["velocity"][:, 2].sum()) - float(snaps[t_a]["velocity"][:, 2].sum()))
    dz = (run.case["domain"]["hi"][2] - run.case["domain"]["lo"][2]) / run.case["gas"]["cells"][2]
    phi = []
    for t, h in snaps.items():
        if t >= t_a - 1e-9:
            z = h["position"][:, 2]
            fz = h["fluid_force"][:, 2]
            phi.append(float(fz[z < run.case["domain"]["lo"][2] + dz].sum() / fz.sum()))
    phi0 = float(np.mean(phi))
    m = (run.ts["time"] > t_a + 1e-9) & (run.phase == ph["name"])
    dp = float(np.mean(run.ts["pressure_drop"][m]))
    expect = (wb + dmom / T) * (1 - 0.5 * phi0) / A
    print("  W_b/A = %.3f Pa, momentum change / (T A) = %.3f Pa, phi_0 = %.4f, window %.3f-%.3f s"
          % (wb / A, dmom / T / A, phi0, t_a, t_end))
    check(abs(dp / expect - 1) < tol,
          "fluidized bed %s: time-averaged pressure_drop %.3f Pa vs buoyant weight / area (momentum- and "
          "bottom-layer-corrected) %.3f Pa (err %.2f %%, tol %.0f %%; uncorrected W_b/A %.3f Pa)"
          % (label, dp, expect, 100 * (dp / expect - 1), 100 * tol, wb / A))
    fw = float(np.mean(run.ts["fz_fluid_over_weight_" + s["name"]][m]))
    check(fw > 0.9, "fluidized bed %s: mean fluid force / weight %.4f (> 0.9: the bed is fluidized, not packed)"
          % (label, fw))
    # Newton's third law between the two phases: the gas loses, as pressure drop, the fluid
    # force it puts on the particles (same rows), less the bottom half layer as above. Unlike
    # the weight balance this holds whatever part of the weight the floor carries.
    # (fz_fluid_over_weight is over the particles' weight n m_p g, buoyancy in the fluid force)
    ff = fw * n * mp * g * (1 - 0.5 * phi0) / A
    check(abs(dp / ff - 1) < 0.015,
          "fluidized bed %s: time-averaged pressure_drop %.3f Pa vs mean fluid force on the particles / area "
          "(bottom-layer-corrected) %.3f Pa (err %.2f %%, tol 1.5 %%)" % (label, dp, ff, 100 * (dp / ff - 1)))
    # the premise: no particle reached the lid (one pinned under it is held by the lid, not the gas)
    top = run.case["domain"]["hi"][2]
    zmax = max(float(h["position"][:, 2].max()) for h in snaps.values())
    check(zmax < top - 2 * d, "fluidized bed %s: highest particle in any snapshot %.4f m, lid at %.3f m"
          % (label, zmax, top))
    mz = run.ts["mean_z_" + s["name"]]
    return dp, expect, float(np.mean(mz[m]))


def test_fluidized(R):
    run = R.run("fluidized_bed.yaml", "fluidized_B")
    dp, expect, mz = fluidized_check(run, "B, di-felice")
    # the fluidized bed is expanded: mean height above that of the settled bed
    settled = run.ts["mean_z_p"][run.phase == "settle"][-1]
    check(mz > 1.1 * settled, "fluidized bed expanded: mean particle height %.5f m vs settled %.5f m" % (mz, settled))


def test_formulations(R):
    # packed bed (same settled packing, gas off while settling): A, A-surface and B
    res = {}
    for form in ("B", "A", "A-surface"):
        run, dp, _ = test_packed(R, "di-felice", "original", ["gas.formulation=" + form], "packed_" + form)
        res[form] = (run, dp)
    ta = res["A"][0].ts["pressure_drop"]
    ts = res["A-surface"][0].ts["pressure_drop"]
    m = np.isfinite(ta)
    dev = float(np.max(np.abs(ts[m] - ta[m]) / np.abs(ta[m]).max()))
    check(len(ta) == len(ts) and dev < 1e-9,
          "monosized packed bed: A-surface pressure_drop equals A at every row (max rel. difference %.2g)" % dev)
    za = snapshots(res["A"][0])
    zs = snapshots(res["A-surface"][0])
    t = max(za)
    dx = float(np.max(np.abs(za[t]["position"][:] - zs[t]["position"][:])))
    check(dx < 1e-9, "monosized packed bed: A-surface particle positions equal A (max |dx| %.2g m)" % dx)
    for form in ("A", "A-surface"):
        r = res[form][1] / res["B"][1] - 1
        check(abs(r) < 0.01, "monosized packed bed: pressure drop %s %.3f Pa vs B %.3f Pa (diff %.3f %%, tol 1 %%)"
              % (form, res[form][1], res["B"][1], 100 * r))
    # The fluidized bed under model A is its own test, fluidized_A (below).


def test_fluidized_A(R):
    """Model A in the fluidized bed: the same checks as model B. Until 2026-12-16 this was a
    'known defect' (-4.6 %): the column was 0.1 m tall and model A's slugs pinned 5 % of the
    particles under the lid, where the lid, not the gas, held them; in the 0.3 m column nothing
    reaches the lid and the gas and the particles balance (cases/verification/README.md)."""
    run = R.run("fluidized_bed.yaml", "fluidized_A", ["gas.formulation=A"])
    fluidized_check(run, "A, di-felice")


def test_parallel(R):
    """The packed-bed case on 1, 2 and 4 ranks. The settling is chaotic (the summation order
    differs with the decomposition), so the packings differ slightly; the pressure drop is very
    sensitive to the packing (d ln dP / d ln H ~ -5 at fixed solids), hence compared through its
    ratio to the drag law at each run's own measured voidage."""
    out = {}
    for np_ in (1, 2, 4):
        run, dp, (n, h, eb, mz) = test_packed(R, "di-felice", "original", [], "parallel_np%d" % np_, np_=np_)
        check(int(run.info["ranks"]) == np_, "run.json ranks = %s" % run.info["ranks"])
        pred, _ = packed_prediction(run, run.last("fields"))
        out[np_] = (n, h, mz, dp, dp / pred)
        print("  np=%d: %d particles, bed height %.5f m, mean z %.6f m, pressure drop %.3f Pa (%.4f of the drag "
              "law)" % ((np_,) + out[np_]))
    n1, h1, z1, p1, q1 = out[1]
    for np_ in (2, 4):
        n, h, z, p, q = out[np_]
        check(n == n1, "np=%d: particle count %d = %d (np=1)" % (np_, n, n1))
        check(abs(z / z1 - 1) < 0.01, "np=%d: mean particle height %.6f m vs np=1 %.6f m (diff %.3f %%, tol 1 %%)"
              % (np_, z, z1, 100 * (z / z1 - 1)))
        check(abs(h / h1 - 1) < 0.02, "np=%d: bed height %.5f m vs np=1 %.5f m (diff %.3f %%, tol 2 %%)"
              % (np_, h, h1, 100 * (h / h1 - 1)))
        check(abs(q / q1 - 1) < 0.01, "np=%d: pressure drop / drag law %.4f vs np=1 %.4f (diff %.3f %%, tol 1 %%); "
              "raw %.3f vs %.3f Pa" % (np_, q, q1, 100 * (q / q1 - 1), p, p1))


FENG_REF = os.path.join(REF, "e2e_feng_reduced_short.json")
# A short version of cases/feng2004/reduced.yaml (1600 x 1 mm + 200 x 2 mm, model B, Di Felice
# feng2004 form, 1.3 m/s): phases shortened, Young's modulus 1e8 -> 5e6 Pa so that
# dt = 1e-5 s resolves the Rayleigh time (6.1e-5 s), gas every 4 DEM steps.
FENG_SETS = ["gas.di_felice_form=feng2004", "materials.glass.youngs_modulus=5.0e6", "time.dt=1.0e-5", "gas.coupling_interval=4",
             "phases.0.duration=0.15", "phases.1.duration=0.25", "phases.2.duration=0.05",
             "output.snapshot_every=0.05", "output.checkpoint_every=0"]


def feng_metrics(run):
    fl = run.phase == "fluidize"
    t = run.ts["time"][fl]
    win = fl & (run.ts["time"] >= t.min() + 0.5 * (t.max() - t.min()))
    return {"pressure_drop_fluidize_mean": float(np.mean(run.ts["pressure_drop"][win])),
            "lacey_fluidize_mean": float(np.nanmean(run.ts["lacey_index"][win])),
            "lacey_final": float(run.ts["lacey_index"][-1]),
            "mean_z_flotsam_final": float(run.ts["mean_z_flotsam"][-1]),
            "mean_z_jetsam_final": float(run.ts["mean_z_jetsam"][-1]),
            "n_particles": int(run.info["n_particles"])}


def test_feng_regression(R, write):
    case = os.path.join(ROOT, "cases", "feng2004", "reduced.yaml")
    out = os.path.join(R.work, "feng_reduced_short")
    shutil.rmtree(out, ignore_errors=True)
    cmd = [R.mpiexec, "--oversubscribe", "--bind-to", "none", "-np", "1", R.exe, "run", case, "--out", out, "--quiet"]
    for s in FENG_SETS:
        cmd += ["--set", s]
    t0 = time.time()
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    print("ran (%.1f s wall, exit %d): %s" % (time.time() - t0, r.returncode, " ".join(cmd)), flush=True)
    if r.returncode != 0:
        print(r.stdout)
        raise SystemExit("ccdm run failed with exit code %d" % r.returncode)
    run = Run(out)
    m = feng_metrics(run)
    if write:
        ref = {"command": "tests/verification/test_e2e_coupled.py --test feng_regression --write-reference "
                          "(runs: ccdm run cases/feng2004/reduced.yaml on 1 rank with --set " + " --set ".join(FENG_SETS) + ")",
               "ccdm_version": run.info.get("version"), "git_revision": run.info.get("git_revision"),
               "values": m,
               "note": "seed-to-seed spread (seeds 1, 2, 3) when written: pressure drop 203.8-208.8 Pa, "
                       "Lacey (fluidize mean) 0.988-0.993"}
        with open(FENG_REF, "w") as fh:
            json.dump(ref, fh, indent=1)
        print("wrote", FENG_REF, json.dumps(m))
        return
    ref = json.load(open(FENG_REF))["values"]
    check(m["n_particles"] == ref["n_particles"], "Feng reduced: %d particles" % m["n_particles"])
    # bounds: 5 % on the pressure drop (2.5 % seed-to-seed spread), 0.03 on the Lacey index
    # (0.005 seed-to-seed), 10 % on the species mean heights
    r = m["pressure_drop_fluidize_mean"] / ref["pressure_drop_fluidize_mean"] - 1
    check(abs(r) < 0.05, "Feng reduced: time-averaged pressure drop %.3f Pa vs reference %.3f Pa (diff %.2f %%, "
          "tol 5 %%)" % (m["pressure_drop_fluidize_mean"], ref["pressure_drop_fluidize_mean"], 100 * r))
    for k in ("lacey_fluidize_mean", "lacey_final"):
        check(abs(m[k] - ref[k]) < 0.03, "Feng reduced: %s %.4f vs reference %.4f (tol 0.03)" % (k, m[k], ref[k]))
    for k in ("mean_z_flotsam_final", "mean_z_jetsam_final"):
        r = m[k] / ref[k] - 1
        check(abs(r) < 0.1, "Feng reduced: %s %.5f m vs reference %.5f m (diff %.2f %%, tol 10 %%)"
              % (k, m[k], ref[k], 100 * r))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ccdm", required=True)
    ap.add_argument("--mpiexec", required=True)
    ap.add_argument("--test", required=True)
    ap.add_argument("--work")
    ap.add_argument("--keep", action="store_true")
    ap.add_argument("--write-reference", action="store_true", help="feng_regression: rewrite the reference")
    args = ap.parse_args()
    R = Runner(args)
    t0 = time.time()
    t = args.test
    if t == "terminal":
        test_terminal(R)
    elif t.startswith("packed_"):
        law = t[len("packed_"):].replace("_", "-")
        if law.startswith("di-felice-"):
            test_packed(R, "di-felice", law[len("di-felice-"):])
        else:
            test_packed(R, law)
    elif t == "fluidized":
        test_fluidized(R)
    elif t == "formulations":
        test_formulations(R)
    elif t == "fluidized_A":
        test_fluidized_A(R)
    elif t == "parallel":
        test_parallel(R)
    elif t == "feng_regression":
        test_feng_regression(R, args.write_reference)
    else:
        raise SystemExit("unknown test " + t)
    print("%s: %d failure(s), %.1f s wall" % (t, len(FAILURES), time.time() - t0))
    R.cleanup()
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
