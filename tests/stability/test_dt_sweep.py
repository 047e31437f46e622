#!/usr/bin/python3
"""DEM step sweep from 1/50 to 1.5 x the Hertz collision time t_c of two 1 mm glass beads at
1 m/s (t_c = 2.87 (m*^2/(R* E*^2 v))^(1/5), PHYSICS.md 1.4: 4.06e-5 s), on dt_sweep.yaml: 10
beads that collide within their first steps (4 onto the floor at 1 m/s, 3 head-on pairs closing
at 1 m/s).

Stable steps (--stable factors, at or below t_c/5): exit 0, 10 particles in every row, kinetic
energy never above the initial one plus the potential energy gravity can release
(sum m g (z0 - r)), at the end below the initial one (damping), and max_overlap_ratio below the
undamped elastic Hertz maximum of a 1 m/s floor impact, (15 m v^2 / (16 E* sqrt(r)))^(2/5) / d.

Unstable steps (--unstable factors, t_c/2 and above): exit 3 at the first health check (step
10, --max-step), with a message that names the step, a particle id and a safe step
"time.dt <= X s" with X smaller than the step that failed; run.json status "failed...". The
safe step of the largest factor, run again, completes (exit 0) within the same bounds.
"""
import os
import re

import numpy as np

import stability_common as sc


def extra(p):
    p.add_argument("--ranks", type=int, default=1)
    p.add_argument("--stable", type=float, nargs="+", default=[0.02, 0.05, 0.1, 0.2])
    p.add_argument("--unstable", type=float, nargs="+", default=[0.5, 1.0, 1.5])
    p.add_argument("--max-step", type=int, default=10)


args = sc.parse_args(extra)
case = sc.case("dt_sweep.yaml")
d = 1e-3
tc = sc.hertz_collision_time(d, d, 1.0)
m = sc.RHO * np.pi / 6 * d**3
es = sc.E / (2 * (1 - sc.NU**2))  # bead-floor (glass wall) E*
ov_elastic = (15 * m * 1.0**2 / (16 * es * np.sqrt(d / 2))) ** 0.4 / d
print(f"  t_c = {tc:.4e} s; elastic floor-impact overlap at 1 m/s: {ov_elastic:.4f} d")


def run_point(label, dt):
    out = os.path.join(args.workdir, label)
    dur = max(20 * tc, 200 * dt)  # at least 20 collision times, at least 200 steps
    sets = [f"time.dt={dt!r}", f"phases.0.duration={dur!r}", f"output.timeseries_every={dt!r}"]
    rc, text, wall = sc.run(args, case, out, args.ranks, sets, timeout=120)
    return out, rc, text


def check_stable(label, out, rc, text):
    sc.check(sc.no_crash_text(text), f"{label}: no crash")
    if not sc.check(rc == 0, f"{label}: exit 0 (got {rc})"):
        print(text.strip()[-1500:])
        return
    ke, ov, n = (sc.column(out, c) for c in ("kinetic_energy", "max_overlap_ratio", "n_particles"))
    # the initial state is in the first row (time 0): its KE plus gravity's work bound the run
    p0 = np.loadtxt(sc.case("dt_sweep.csv"), delimiter=",", skiprows=1, usecols=(1, 2, 3))
    bound = ke[0] + float(np.sum(m * sc.G * (p0[:, 2] - d / 2)))
    print(f"  {label}: {len(ke)} rows, KE0 {ke[0]:.4e} J, max KE {np.max(ke):.4e} J (bound {bound:.4e}), "
          f"end KE {ke[-1]:.4e} J, max overlap {np.max(ov):.4f} d")
    sc.check(np.all(n == 10), f"{label}: 10 particles in every row")
    sc.check(np.all(np.isfinite(ke)) and np.max(ke) <= bound, f"{label}: kinetic energy bounded")
    sc.check(ke[-1] < ke[0], f"{label}: energy dissipated by the end")
    sc.check(np.max(ov) < ov_elastic, f"{label}: max overlap {np.max(ov):.4f} below the elastic {ov_elastic:.4f}")


for f in args.stable:
    label = f"stable_{f:g}tc"
    out, rc, text = run_point(label, f * tc)
    check_stable(label, out, rc, text)

safe_of_last = None
for f in args.unstable:
    label = f"unstable_{f:g}tc"
    dt = f * tc
    out, rc, text = run_point(label, dt)
    print("   ", (text.strip().splitlines() or [""])[0][:600])
    sc.check(sc.no_crash_text(text), f"{label}: no crash")
    sc.check(rc == 3, f"{label}: exit 3 (got {rc})")
    ms = re.search(r"numerical failure at step (\d+)", text)
    if not sc.check(ms is not None, f"{label}: message names the step"):
        continue
    sc.check(int(ms.group(1)) <= args.max_step, f"{label}: stopped at step {ms.group(1)} <= {args.max_step}")
    sc.check(re.search(r"particle id \d+", text) is not None, f"{label}: message names a particle")
    mx = re.search(r"time\.dt <= ([0-9.eE+-]+) s", text)
    if sc.check(mx is not None, f"{label}: message gives a safe step 'time.dt <= X s'"):
        safe = float(mx.group(1))
        sc.check(0 < safe < dt, f"{label}: safe step {safe:.3g} s < the failed {dt:.3g} s")
        safe_of_last = safe
    sc.check(sc.run_json(out)["status"].startswith("failed"), f"{label}: run.json status 'failed...'")

sc.require(safe_of_last is not None, "a safe step was suggested")
out, rc, text = run_point("suggested_safe_step", safe_of_last)
check_stable(f"the suggested safe step {safe_of_last:.3g} s", out, rc, text)
sc.finish(args)
