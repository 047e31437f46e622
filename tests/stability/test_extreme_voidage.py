#!/usr/bin/python3
"""Extreme voidage with gas (extreme_voidage.yaml, 4 x 1 x 12 cells of 2.5 x 5 x 2.5 mm): a packed
corner (1 mm beads on an FCC lattice with 0.4 mm fines in its octahedral holes: the corner cell
at eps ~ 0.41), six beads exactly on cell faces, edges and a four-cell corner (hence on rank
boundaries, which run along cell faces), one bead alone in cell (3, 0, 9), all other cells empty.
On each of --ranks (1 2 4): exit 0, no crash, 223 particles in every row and inside the box at
the end, finite energy; the initial voidage field: every value in (0, 1], the corner cell below
0.45, eps = 1 exactly in every cell without particles, the lone bead's cell holding one particle;
and the initial voidage and particle count fields agree on all rank counts to 1e-12.

Then the dense corner (ε ≈ 0.3, the issue's packed corner): the same box and grid, the corner
block 5 x 5 x 5 mm filled with the same rock-salt arrangement at half the size (0.5 mm beads
on the FCC lattice touching the walls, 0.2 mm fines in the octahedral holes; the lattice is
written by this script), nothing else: the corner cell starts at ε ≈ 0.31 (a Monte Carlo
estimate of this block gave 0.312). On each rank count: exit 0, no crash, every particle kept
and inside the box, finite energy; the initial corner cell below 0.33 and every voidage in
(0, 1]; the same initial fields on all rank counts to 1e-12; and the gas went through the
packed corner: its pressure_drop is finite and positive in every row with the gas on."""
import os

import numpy as np

import stability_common as sc


def extra(p):
    p.add_argument("--ranks", type=int, nargs="+", default=[1, 2, 4])


args = sc.parse_args(extra)
case = sc.case("extreme_voidage.yaml")
hi = np.array([0.01, 0.005, 0.03])
first = {}
for ranks in args.ranks:
    out = os.path.join(args.workdir, f"np{ranks}")
    rc, text, wall = sc.run(args, case, out, ranks, timeout=240)
    sc.check(sc.no_crash_text(text), f"{ranks} rank(s): no crash")
    if not sc.check(rc == 0, f"{ranks} rank(s): exit 0 (got {rc})"):
        print(text[-2000:])
        continue
    n, ke = sc.column(out, "n_particles"), sc.column(out, "kinetic_energy")
    sc.check(np.all(n == 223) and np.all(np.isfinite(ke)), f"{ranks} rank(s): 223 particles, finite energy in every row")
    snaps = sc.step_files(out, "particles")
    p = sc.read_particles(snaps[max(snaps)])
    x, r = p["position"], p["diameter"][:, None] / 2
    sc.check(len(x) == 223 and np.all(x - r >= -0.1 * r) and np.all(x + r <= hi + 0.1 * r),
             f"{ranks} rank(s): all particles inside the box at the end")
    f0 = sc.read_fields(sc.step_files(out, "fields")[0])
    eps, cnt = f0["voidage"].reshape(12, 4), f0["particle_count"].reshape(12, 4)
    print(f"  {ranks} rank(s): eps min {eps.min():.4f} (corner {eps[0, 0]:.4f}), {int(np.sum(cnt == 0))} empty cells, "
          f"lone cell count {cnt[9, 3]:.3f}, wall {wall:.1f} s")
    sc.check(np.all(eps > 0) and np.all(eps <= 1), f"{ranks} rank(s): voidage in (0, 1]")
    sc.check(eps[0, 0] < 0.45, f"{ranks} rank(s): packed corner cell eps {eps[0, 0]:.4f} < 0.45")
    sc.check(np.sum(cnt == 0) >= 20 and np.all(eps[cnt == 0] == 1.0), f"{ranks} rank(s): empty cells at eps = 1")
    sc.check(abs(cnt[9, 3] - 1.0) < 1e-12 and eps[9, 3] < 1.0, f"{ranks} rank(s): the lone bead's cell holds 1 particle")
    if not first:
        first = {"eps": eps, "cnt": cnt, "ranks": ranks}
    else:
        d = max(np.max(np.abs(eps - first["eps"])), np.max(np.abs(cnt - first["cnt"])) / 40)
        sc.check(d < 1e-12, f"{ranks} rank(s): initial voidage and counts as on {first['ranks']} rank(s) (max diff {d:.2e})")


def rock_salt(d, block=0.005):
    """Spheres of diameter d on the FCC lattice (cube edge sqrt(2) d) touching the walls of a
    block x block x block corner, and fines of 0.4 d (the octahedral hole takes 0.414 d) in
    its octahedral holes."""
    a, r, rf = np.sqrt(2) * d, d / 2, 0.2 * d
    beads, fines = [], []
    n = int(block / a) + 2
    for i in range(n):
        for j in range(n):
            for k in range(n):
                base = np.array([i, j, k]) * a + r
                for off in ((0, 0, 0), (0.5, 0.5, 0), (0.5, 0, 0.5), (0, 0.5, 0.5)):
                    q = base + np.array(off) * a
                    if np.all(q + r <= block + 1e-12):
                        beads.append(q)
                for off in ((0.5, 0, 0), (0, 0.5, 0), (0, 0, 0.5), (0.5, 0.5, 0.5)):
                    q = base + np.array(off) * a
                    if np.all(q + rf <= block + 1e-12):
                        fines.append(q)
    return np.array(beads), np.array(fines)


beads, fines = rock_salt(0.0005)
ntot = len(beads) + len(fines)
csv_path = os.path.join(args.workdir, "dense_corner.csv")
with open(csv_path, "w") as f:
    f.write("species,x,y,z\n")
    for name, pts in (("beads", beads), ("fines", fines)):
        for q in pts:
            f.write(name + "," + ",".join(repr(float(v)) for v in q) + "\n")
dense_sets = ["species.0.diameter=0.0005", "species.1.diameter=0.0002",
              "insertion={method: file, file: " + csv_path + "}"]
first = {}
for ranks in args.ranks:
    out = os.path.join(args.workdir, f"dense_np{ranks}")
    rc, text, wall = sc.run(args, case, out, ranks, sets=dense_sets, timeout=300)
    sc.check(sc.no_crash_text(text), f"dense corner, {ranks} rank(s): no crash")
    if not sc.check(rc == 0, f"dense corner, {ranks} rank(s): exit 0 (got {rc})"):
        print(text[-2000:])
        continue
    n, ke, dp = sc.column(out, "n_particles"), sc.column(out, "kinetic_energy"), sc.column(out, "pressure_drop")
    sc.check(np.all(n == ntot) and np.all(np.isfinite(ke)),
             f"dense corner, {ranks} rank(s): {ntot} particles, finite energy in every row")
    sc.check(np.all(np.isfinite(dp[1:])) and np.all(dp[1:] > 0),
             f"dense corner, {ranks} rank(s): pressure_drop finite and positive (last {dp[-1]:.1f} Pa)")
    snaps = sc.step_files(out, "particles")
    p = sc.read_particles(snaps[max(snaps)])
    x, r = p["position"], p["diameter"][:, None] / 2
    sc.check(len(x) == ntot and np.all(x - r >= -0.1 * r) and np.all(x + r <= hi + 0.1 * r),
             f"dense corner, {ranks} rank(s): all particles inside the box at the end")
    f0 = sc.read_fields(sc.step_files(out, "fields")[0])
    eps, cnt = f0["voidage"].reshape(12, 4), f0["particle_count"].reshape(12, 4)
    print(f"  dense corner, {ranks} rank(s): corner cell eps {eps[0, 0]:.4f}, eps min {eps.min():.4f}, wall {wall:.1f} s")
    sc.check(np.all(eps > 0) and np.all(eps <= 1), f"dense corner, {ranks} rank(s): voidage in (0, 1]")
    sc.check(eps[0, 0] < 0.33, f"dense corner, {ranks} rank(s): packed corner cell eps {eps[0, 0]:.4f} < 0.33")
    if not first:
        first = {"eps": eps, "cnt": cnt, "ranks": ranks}
    else:
        d = max(np.max(np.abs(eps - first["eps"])), np.max(np.abs(cnt - first["cnt"])) / 400)
        sc.check(d < 1e-12, f"dense corner, {ranks} rank(s): initial fields as on {first['ranks']} rank(s) (max diff {d:.2e})")
sc.finish(args)
