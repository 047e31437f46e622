#!/usr/bin/python3
"""Extreme geometry.

(a) Size ratio 10 (size_ratio10.yaml: 0.5 mm with 5 mm beads) settling: exit 0, no particle
    lost or outside the box, kinetic energy never above the potential energy gravity can release
    (sum m g (z0 - r) over the initial snapshot), max_overlap_ratio below 0.1 and below the
    overlap that energy could make in the softest contact (a 5 mm bead landing on a pinned fine
    makes ~0.09 with E = 1e8 Pa: that is physical, not a blow-up).
(b) Initially overlapping particles from an insertion file (overlap.yaml/overlap.csv: 20 pairs
    of 1 mm beads overlapping by 2..15 % of the diameter): either pushed apart without blow-up,
    i.e. exit 0, kinetic energy in every step's row below the stored Hertz elastic energy plus
    the releasable potential energy, sum 2/5 K delta^(5/2) with K = 4/3 E* sqrt(R*) (PHYSICS.md
    1.2), no particle lost, the pairs separated after the first steps; or refused with a clear
    message (exit 2 or 3 naming the overlap).
"""
import os

import numpy as np

import stability_common as sc

args = sc.parse_args(lambda p: p.add_argument("--ranks", type=int, default=1))

# (a)
out = os.path.join(args.workdir, "ratio10")
rc, text, wall = sc.run(args, sc.case("size_ratio10.yaml"), out, args.ranks)
sc.check(sc.no_crash_text(text), "size ratio 10: no crash")
sc.require(rc == 0, f"size ratio 10: exit 0 (got {rc})", text)
snaps = sc.step_files(out, "particles")
bound, p0 = sc.potential_energy_bound(snaps[0])
ke, ov, n = (sc.column(out, c) for c in ("kinetic_energy", "max_overlap_ratio", "n_particles"))
print(f"  ratio 10: max KE {np.max(ke):.3e} J (bound {bound:.3e} J), max overlap ratio {np.max(ov):.3e}, "
      f"wall {wall:.1f} s")
sc.check(sorted(set(np.round(p0["diameter"], 6))) == [0.0005, 0.005], "both sizes present (0.5 and 5 mm)")
sc.check(np.all(n == 406), "406 particles in every row")
sc.check(np.all(np.isfinite(ke)) and np.max(ke) <= bound, "kinetic energy below the releasable potential energy")
# Overlap bound: even if the largest kinetic energy of the run went into one contact of the
# softest pair type (two 0.5 mm fines, K = 4/3 E* sqrt(R*)), 2/5 K delta^(5/2) <= KE_max.
es = sc.E / (2 * (1 - sc.NU**2))
k_soft = 4.0 / 3.0 * es * np.sqrt(0.0005 * 0.0005 / (2 * 0.001))
ov_bound = (2.5 * np.max(ke) / k_soft) ** 0.4 / 0.0005
print(f"  overlap bound from the energy: {ov_bound:.3f} of 0.5 mm; driver limit 0.1")
sc.check(np.max(ov) < min(ov_bound, 0.1), "max_overlap_ratio below the energy bound and the 0.1 limit")
pl = sc.read_particles(snaps[max(snaps)])
x, r = pl["position"], pl["diameter"][:, None] / 2
sc.check(len(x) == 406 and np.all(x - r >= -0.1 * r) and np.all(x + r <= np.array([0.02, 0.012, 0.04]) + 0.1 * r),
         "all particles inside the box at the end")

# (b)
out = os.path.join(args.workdir, "overlap")
rc, text, wall = sc.run(args, sc.case("overlap.yaml"), out, args.ranks)
print(text.strip()[-1000:])
sc.check(sc.no_crash_text(text), "overlap file: no crash")
if rc in (2, 3):
    sc.check("overlap" in text.lower(), f"refused (exit {rc}) with a message naming the overlap")
else:
    sc.require(rc == 0, f"overlap file: exit 0, 2 or 3 (got {rc})", text)
    snaps = sc.step_files(out, "particles")
    pot, p0 = sc.potential_energy_bound(snaps[0])
    x0 = p0["position"]
    ds = p0["diameter"]
    es = sc.E / (2 * (1 - sc.NU**2))
    elastic = 0.0
    npairs = 0
    for i in range(len(x0)):
        for j in range(i + 1, len(x0)):
            delta = (ds[i] + ds[j]) / 2 - np.linalg.norm(x0[i] - x0[j])
            if delta > 0:
                rs = ds[i] * ds[j] / (2 * (ds[i] + ds[j]))
                elastic += 0.4 * (4.0 / 3.0) * es * np.sqrt(rs) * delta**2.5
                npairs += 1
    ke, ov, n = (sc.column(out, c) for c in ("kinetic_energy", "max_overlap_ratio", "n_particles"))
    bound = elastic + pot
    print(f"  {npairs} overlapping pairs, initial max overlap ratio {ov[0]:.3f}; stored elastic energy "
          f"{elastic:.3e} J + potential {pot:.3e} J; max KE {np.max(ke):.3e} J; final KE {ke[-1]:.3e} J")
    sc.check(npairs == 20 and abs(ov[0] - 0.15) < 1e-6, "the file gives 20 overlapping pairs, the largest 15 %")
    sc.check(np.all(np.isfinite(ke)) and np.max(ke) <= bound, "kinetic energy never above the stored energy")
    sc.check(np.all(n == 40), "40 particles in every row")
    sc.check(np.max(ov[20:60]) < 0.02, "pairs pushed apart: max_overlap_ratio < 0.02 in steps 20..60")
    sc.check(ke[-1] < np.max(ke), "energy dissipated by the end")
    sc.check(sc.run_json(out)["status"] == "completed", "run.json status completed")
print(f"  wall {wall:.1f} s")
sc.finish(args)
