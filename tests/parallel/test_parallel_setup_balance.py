#!/usr/bin/python3
"""The set-up's partition by estimated work (run.json load_balance.setup; issue 3).

A DEM-only run on several ranks first partitions its cells by the particles they hold; once
the first neighbour list exists it partitions them again by an estimate of each particle's
work (its listed pairs and contacts: src/sim/simulation.cpp, Driver::work_cell_weights) when
that is out of balance. The bed here is made for it: 1000 beads of 1 mm in a simple cubic
block at the floor of a 20 x 5 x 45 mm box, spaced 0.9995 mm (every bead touches its six
neighbours: ~5.5 units of work each), and 600 beads spaced 1.5 mm above it (no neighbour within
the cutoff: 1 unit each). A partition that balances the 1600 particles puts ~800 block beads
on one rank; the work estimate is then ~1.4x the mean there. On --ranks N (2 or 4) this checks:
  * load_balance.setup reports a repartition, the work imbalance (max / mean) was above 1.2
    before and is at most 1.1 after, and the particle imbalance rose (the ranks with the loose
    beads now hold more of them: the weights are not the particle counts);
  * the partition is deterministic: a second run on N ranks gives a byte-identical
    timeseries and the same load_balance.setup;
  * the physics is that of the 1-rank run (which reports no set-up balance: nothing to
    balance): after 200 steps of 5 us the same particle count, kinetic energy and mean height
    to 1e-6 relative (different partitions sum forces in different orders: round-off only);
  * the contact history moves with the particles: the 1-rank run's final checkpoint (> 1000
    tangential histories) continued as a new case (`insertion: checkpoint`) on 1 and N ranks,
    the N-rank run repartitioned at set-up, gives the same kinetic energy and mean height to
    1e-6 relative (with the history dropped in the move the kinetic energy differs by 1e-3);
  * the particle set is preserved: the last snapshot holds ids 0..1599 once each.
"""
import glob
import json
import os
import sys

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "stability"))
import stability_common as sc  # noqa: E402

N_BLOCK, N_LOOSE = 1000, 600

CASE = """name: setup-balance-bed
domain:
  lo: [0.0, 0.0, 0.0]
  hi: [0.02, 0.005, 0.045]
  gravity: [0.0, 0.0, -9.81]
materials:
  glass: {{density: 2500, youngs_modulus: 1.0e7, poisson_ratio: 0.3,
          sliding_friction: 0.3, rolling_friction: 0.0, damping: 0.2}}
species:
  - {{name: beads, diameter: 0.001, count: {n}, material: glass}}
insertion: {{method: file, file: {packing}}}
time:
  dt: 5.0e-6
phases:
  - {{name: settle, duration: 1.0e-3, gas: off}}
output:
  timeseries_every: 1.0e-4
  snapshot_every: 1.0e-3
  checkpoint_every: 0
  lacey: {{cells: [2, 1, 3], min_particles: 5}}
  profile: {{layers: 5}}
"""


def write_packing(path):
    rows = []
    s = 0.9995e-3
    for k in range(10):
        for j in range(5):
            for i in range(20):
                rows.append((0.5e-3 + i * s, 0.5e-3 + j * s, 0.5e-3 + k * s))
    for k in range(20):
        for j in range(3):
            for i in range(10):
                rows.append((1.0e-3 + i * 2.0e-3, 0.9e-3 + j * 1.6e-3, 15.0e-3 + k * 1.5e-3))
    assert len(rows) == N_BLOCK + N_LOOSE
    with open(path, "w") as f:
        f.write("species,x,y,z,vx,vy,vz,wx,wy,wz\n")
        for x, y, z in rows:
            f.write(f"beads,{x!r},{y!r},{z!r},0,0,0,0,0,0\n")


def main():
    args = sc.parse_args(lambda p: p.add_argument("--ranks", type=int, default=2))
    n = args.ranks
    packing = os.path.join(args.workdir, "packing.csv")
    write_packing(packing)
    case = os.path.join(args.workdir, "setup_balance.yaml")
    with open(case, "w") as f:
        f.write(CASE.format(n=N_BLOCK + N_LOOSE, packing=packing))

    outs = {}
    for tag, ranks in (("np1", 1), (f"np{n}", n), (f"np{n}b", n)):
        out = os.path.join(args.workdir, tag)
        rc, text, _ = sc.run(args, case, out, ranks=ranks, timeout=300)
        sc.require(rc == 0 and sc.no_crash_text(text), f"{tag}: run completes (exit {rc})", text)
        outs[tag] = out

    lb1 = sc.run_json(outs["np1"])["load_balance"]
    sc.check("setup" not in lb1, f"1 rank: no set-up balance reported ({lb1.get('setup')})")
    lb = sc.run_json(outs[f"np{n}"])["load_balance"]
    st = lb.get("setup")
    print(f"{n} ranks: load_balance.setup = {json.dumps(st)}", flush=True)
    sc.require(st is not None, f"{n} ranks: run.json load_balance.setup is reported")
    sc.check(st["repartitioned"] is True, f"{n} ranks: the set-up repartitioned by work")
    sc.check(st["work_imbalance_before"] > 1.2,
             f"{n} ranks: work imbalance before {st['work_imbalance_before']:.3f} > 1.2 (the bed is made for it)")
    sc.check(st["work_imbalance_after"] <= 1.1, f"{n} ranks: work imbalance after {st['work_imbalance_after']:.3f} <= 1.1")
    sc.check(st["particle_imbalance_after"] > st["particle_imbalance_before"],
             f"{n} ranks: particle imbalance {st['particle_imbalance_before']:.3f} -> "
             f"{st['particle_imbalance_after']:.3f} rose (work, not particle counts)")
    sc.check(lb["repartitions"] == 0 and lb["events"] == [],
             f"{n} ranks: the set-up partition is not counted as a run-time repartition ({lb['repartitions']})")

    # deterministic
    with open(os.path.join(outs[f"np{n}"], "timeseries.csv")) as a, open(os.path.join(outs[f"np{n}b"], "timeseries.csv")) as b:
        sc.check(a.read() == b.read(), f"{n} ranks: two runs give byte-identical timeseries")
    stb = sc.run_json(outs[f"np{n}b"])["load_balance"].get("setup")
    sc.check(stb == st, f"{n} ranks: two runs report the same set-up balance")

    # the same physics as on one rank
    for name in ("n_particles", "kinetic_energy", "mean_z_beads", "max_overlap_ratio"):
        a, b = sc.column(outs["np1"], name), sc.column(outs[f"np{n}"], name)
        sc.require(len(a) == len(b) and len(a) >= 10, f"{name}: {len(a)} and {len(b)} timeseries rows")
        rel = np.max(np.abs(a - b) / np.maximum(np.abs(a), 1e-300))
        sc.check(rel <= 1e-6, f"{name}: {n} ranks vs 1 rank, largest relative difference {rel:.2e} <= 1e-6")
    ke = sc.column(outs["np1"], "kinetic_energy")
    sc.check(np.all(np.isfinite(ke)) and ke[-1] > 0, f"the bed moves (kinetic energy {ke[-1]:.3e} J at the end)")

    # the contact history moves with the particles at the set-up repartition: the 1-rank run's
    # final state (with its tangential history) continued as a new case on 1 and N ranks
    ck = sorted(glob.glob(os.path.join(outs["np1"], "checkpoint_*.h5")))
    sc.require(len(ck) >= 1, "the 1-rank run wrote its final checkpoint")
    with h5py.File(ck[-1], "r") as h:
        n_hist = int(h["history/id_lo"].shape[0])
    sc.check(n_hist > 1000, f"the 1-rank final state holds {n_hist} contact histories (> 1000)")
    case2 = os.path.join(args.workdir, "setup_balance_ckpt.yaml")
    with open(case) as f, open(case2, "w") as g:
        g.write(f.read().replace(f"insertion: {{method: file, file: {packing}}}",
                                 f"insertion: {{method: checkpoint, file: {ck[-1]}}}"))
    for tag, ranks in (("c1", 1), (f"c{n}", n)):
        rc, text, _ = sc.run(args, case2, os.path.join(args.workdir, tag), ranks=ranks, timeout=300)
        sc.require(rc == 0 and sc.no_crash_text(text), f"{tag}: run from the checkpoint completes (exit {rc})", text)
    st2 = sc.run_json(os.path.join(args.workdir, f"c{n}"))["load_balance"].get("setup")
    sc.check(st2 is not None and st2["repartitioned"] is True,
             f"{n} ranks from the checkpoint: the set-up repartitioned by work ({st2})")
    for name in ("kinetic_energy", "mean_z_beads"):
        a, b = sc.column(os.path.join(args.workdir, "c1"), name), sc.column(os.path.join(args.workdir, f"c{n}"), name)
        rel = np.max(np.abs(a - b) / np.maximum(np.abs(a), 1e-300))
        sc.check(len(a) == len(b) and rel <= 1e-6,
                 f"from the checkpoint, {name}: {n} ranks vs 1 rank, largest relative difference {rel:.2e} <= 1e-6")

    snap = sc.last_file(outs[f"np{n}"], "particles")
    with h5py.File(snap, "r") as h:
        ids = np.sort(np.asarray(h["id"]))
    sc.check(np.array_equal(ids, np.arange(N_BLOCK + N_LOOSE)), f"{n} ranks: the last snapshot holds ids 0..1599 once each")
    sc.finish(args)


if __name__ == "__main__":
    main()
