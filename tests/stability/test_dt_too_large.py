#!/usr/bin/python3
"""DEM time step too large vs a stable one.

The elastic Hertz collision time of two 1 mm glass beads at 1 m/s, t_c = 2.87 (m*^2/(R* E*^2
v))^(1/5) (PHYSICS.md 1.4: 4.06e-5 s), is computed here from the case's material. A run with
time.dt = --factor * t_c must stop with exit code 3 within --max-steps steps, with a message
naming the step and suggesting a smaller time.dt; a run with dt = t_c/20 (the case's 2.5e-6 s
is below that) keeps max_overlap_ratio below 0.02 and its kinetic energy below the potential
energy gravity can release (sum m g (z0 - r) over the initial snapshot)."""
import os
import re

import numpy as np

import stability_common as sc


def extra(p):
    p.add_argument("--factor", type=float, default=1.5)
    p.add_argument("--max-steps", type=int, default=2000)


args = sc.parse_args(extra)
case = sc.case("dem_small.yaml")
tc = sc.hertz_collision_time(1e-3, 1e-3, 1.0)
print(f"  Hertz collision time (1 mm, 1 m/s): {tc:.4e} s; Rayleigh time {sc.rayleigh_time(1e-3):.4e} s")
dt_big = args.factor * tc
out = os.path.join(args.workdir, "big")
# Long enough that a run that does not stop would take ~20000 steps.
rc, text, wall = sc.run(args, case, out, 1, [f"time.dt={dt_big!r}", "phases.0.duration=1.2",
                                             "output.timeseries_every=0.01"])
print(text.strip()[-1200:])
sc.check(rc == 3, f"dt = {args.factor} t_c = {dt_big:.3e} s: exit code 3 (got {rc})")
sc.check(sc.no_crash_text(text), "no crash in the output")
m = re.search(r"numerical failure at step (\d+)", text)
sc.require(m is not None, "message names the step", text)
step = int(m.group(1))
sc.check(0 < step <= args.max_steps, f"stopped at step {step} <= {args.max_steps}")
sc.check("time.dt" in text and "smaller" in text, "message suggests a smaller time.dt")
sc.check(re.search(r"particle id \d+", text) is not None, "message names a particle")
sc.check(sc.run_json(out)["status"].startswith("failed"), "run.json status starts with 'failed'")

out = os.path.join(args.workdir, "small")
dt_small = tc / 20
rc, text, wall2 = sc.run(args, case, out, 1, [f"time.dt={dt_small!r}"])
sc.require(rc == 0, f"dt = t_c/20 = {dt_small:.3e} s: exit 0", text)
bound, _ = sc.potential_energy_bound(sc.step_files(out, "particles")[0])
ke = sc.column(out, "kinetic_energy")
ov = sc.column(out, "max_overlap_ratio")
n = sc.column(out, "n_particles")
print(f"  small dt: max KE {np.max(ke):.3e} J (bound {bound:.3e} J), max overlap ratio {np.max(ov):.3e}")
sc.check(np.all(np.isfinite(ke)) and np.max(ke) <= bound, "kinetic energy below the released potential energy")
sc.check(np.max(ov) < 0.02, "max_overlap_ratio < 0.02")
sc.check(np.all(n == 300), "no particle lost")
print(f"  wall: large dt {wall:.1f} s, small dt {wall2:.1f} s")
sc.finish(args)
