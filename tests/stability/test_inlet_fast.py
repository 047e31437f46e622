#!/usr/bin/python3
"""Inlet velocity 10 x U_mf on a small bed (gas_small.yaml in a 15 mm tall box so the beads reach
the top wall). U_mf from Wen & Yu (1966): Re_mf = sqrt(33.7^2 + 0.0408 Ar) - 33.7 with
Ar = d^3 rho_g (rho_p - rho_g) g / mu^2 (gas defaults of SPEC.md: 1.205 kg/m3, 1.8e-5 Pa s).
Expected: no particle escapes (n_particles constant in every row, every particle of every
snapshot inside the box), the gas really lifts the bed (fz_fluid_over_weight > 1 in some row,
mean height rises), and the run completes, or exits 3 with a message naming the cell."""
import os

import numpy as np

import stability_common as sc


def extra(p):
    p.add_argument("--ranks", type=int, default=1)
    p.add_argument("--factor", type=float, default=10.0)


args = sc.parse_args(extra)
d, rho_g, mu = 1e-3, 1.205, 1.8e-5
ar = d**3 * rho_g * (sc.RHO - rho_g) * sc.G / mu**2
re_mf = np.sqrt(33.7**2 + 0.0408 * ar) - 33.7
umf = re_mf * mu / (rho_g * d)
u = args.factor * umf
print(f"  Ar = {ar:.4g}, Re_mf = {re_mf:.4g}, U_mf = {umf:.4g} m/s; inlet {u:.4g} m/s")
lo, hi = np.array([0.0, 0.0, 0.0]), np.array([0.01, 0.005, 0.015])
out = os.path.join(args.workdir, "run")
sets = ["domain.hi=[0.01, 0.005, 0.015]", "gas.cells=[4, 1, 6]", "phases.0.duration=0.01",
        "phases.1.duration=0.04", f"phases.1.inlet_velocity={u!r}", "output.snapshot_every=0.005"]
rc, text, wall = sc.run(args, sc.case("gas_small.yaml"), out, args.ranks, sets)
print(text.strip()[-1500:])
sc.check(sc.no_crash_text(text), "no crash in the output")
sc.require(rc in (0, 3), f"exit code 0 or 3 (got {rc})", text)
if rc == 3:
    sc.check("cell" in text, "exit 3: the message names the cell")
    sc.check(sc.run_json(out)["status"].startswith("failed"), "run.json status starts with 'failed'")
else:
    sc.check(sc.run_json(out)["status"] == "completed", "run.json status completed")
n = sc.column(out, "n_particles")
sc.check(len(n) > 2 and np.all(n == 300), f"n_particles = 300 in all {len(n)} rows")
snaps = sc.step_files(out, "particles")
inside = True
for s, f in sorted(snaps.items()):
    p = sc.read_particles(f)
    r = p["diameter"][:, None] / 2
    x = p["position"]
    ok = len(x) == 300 and np.all(np.isfinite(x)) and np.all(x >= lo - 1e-12) and np.all(x <= hi + 1e-12)
    if not ok:
        inside = False
        print(f"  step {s}: {len(x)} particles, min {x.min(axis=0)}, max {x.max(axis=0)}")
    sc.check(np.all(x - r >= lo - 0.1 * r) and np.all(x + r <= hi + 0.1 * r) or not ok,
             f"step {s}: no particle more than 0.1 r through a wall")
sc.check(inside and len(snaps) >= 3, f"all 300 particles inside the box in {len(snaps)} snapshots")
head, rows = sc.timeseries(out)
ph = [r[head.index("phase")] for r in rows]
fz = sc.column(out, "fz_fluid_over_weight_beads")
mz = sc.column(out, "mean_z_beads")
fl = np.array([p == "fluidize" for p in ph])
sc.check(np.nanmax(fz[fl]) > 1.0, f"gas lifts the bed: max fz_fluid/weight {np.nanmax(fz[fl]):.3g} > 1")
z0 = mz[np.argmax(fl)]
print(f"  mean height {z0 * 1e3:.2f} mm at the start of the fluidization, up to {np.max(mz[fl]) * 1e3:.2f} mm")
sc.check(np.max(mz[fl]) > z0 + 0.5e-3, "mean height rises by more than 0.5 mm")
ztop = max(np.max(sc.read_particles(f)["position"][:, 2]) for f in snaps.values())
sc.check(ztop > hi[2] - 1.5e-3, f"particles reach the top wall (highest centre {ztop * 1e3:.2f} mm of {hi[2] * 1e3:g})")
print(f"  wall {wall:.1f} s")
sc.finish(args)
