#!/usr/bin/python3
"""Test of tools/plot_run.py: builds a small run folder in the SPEC layout (timeseries.csv with
empty cells, two profile CSVs, two particle snapshots, run.json), runs the tool and checks
that every PNG is written, is a real image, and index.html links only existing files.
Also checks that the flow-pattern slice keeps only particles with 1.5 <= y <= 2.5 mm
(by plotting a snapshot where all particles are outside the slice, then one inside)."""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
TOOL = os.path.join(HERE, "..", "tools", "plot_run.py")


def fail(msg):
    print("test_plot_run: FAIL:", msg)
    sys.exit(1)


def make_run(d):
    rng = np.random.default_rng(1)
    with open(os.path.join(d, "timeseries.csv"), "w") as f:
        f.write("time,step,phase,n_particles,kinetic_energy,max_overlap_ratio,pressure_drop,lacey_index,"
                "mean_z_flotsam,fz_fluid_over_weight_flotsam,mean_z_jetsam,fz_fluid_over_weight_jetsam\n")
        for k in range(200):
            t = 0.01 * k
            phase = "settle" if t < 0.6 else "fluidize"
            dp = "" if phase == "settle" else f"{1084 + 50 * np.sin(t * 20):.6g}"
            fw = "" if phase == "settle" else "1.1"
            f.write(f"{t},{400 * k},{phase},300,{1e-3 * np.exp(-t) + 1e-9},0.001,{dp},{0.9 - 0.1 * t},"
                    f"{0.03},{fw},{0.02},{'' if fw == '' else 0.8}\n")
    for ph in ("fluidize", "freeze"):
        with open(os.path.join(d, f"profile_{ph}.csv"), "w") as f:
            f.write("z_lo,z_hi,count_flotsam,mass_fraction_flotsam,count_jetsam,mass_fraction_jetsam\n")
            for l in range(10):
                f.write(f"{0.007 * l},{0.007 * (l + 1)},{10 * l},{l / 10},{5},{1 - l / 10}\n")
    for step, t in ((0, 0.0), (800, 2.0)):
        n = 300
        x = np.column_stack([rng.uniform(0, 0.065, n), rng.uniform(0, 0.0081, n), rng.uniform(0, 0.26, n)])
        with h5py.File(os.path.join(d, f"particles_{step:06d}.h5"), "w") as h:
            h.attrs["time"] = t
            h.attrs["step"] = np.int64(step)
            h["id"] = np.arange(n, dtype=np.int64)
            h["species"] = (np.arange(n) % 2).astype(np.int32)
            h["diameter"] = np.where(np.arange(n) % 2 == 0, 0.001, 0.002)
            h["position"] = x
            for k in ("velocity", "angular_velocity", "fluid_force"):
                h[k] = np.zeros((n, 3))
    with open(os.path.join(d, "run.json"), "w") as f:
        json.dump({"status": "completed", "ranks": 2, "steps": 800, "case":
                   "name: t\ndomain:\n  lo: [0.0, 0.0, 0.0]\n  hi: [0.065, 0.0081, 0.26]\n"}, f)


def main():
    d = tempfile.mkdtemp(prefix="ccdm_plot_run_")
    try:
        make_run(d)
        r = subprocess.run(["/usr/bin/python3", TOOL, d, "--times", "0", "2", "--combined"], capture_output=True,
                           text=True, timeout=240)
        print(r.stdout, r.stderr)
        if r.returncode != 0:
            fail(f"exit code {r.returncode}")
        out = os.path.join(d, "plots")
        expect = ["pressure_drop.png", "lacey_index.png", "force_over_weight.png", "kinetic_energy.png",
                  "mean_z.png", "profile.png", "flow_pattern.png", "summary.png", "index.html"]
        for e in expect:
            if not os.path.exists(os.path.join(out, e)):
                fail(f"{e} missing")
        for e in expect:
            if e.endswith(".png"):
                im = plt.imread(os.path.join(out, e))
                if im.ndim != 3 or im.shape[0] < 100 or im.shape[1] < 100:
                    fail(f"{e}: not a proper image {im.shape}")
                if np.ptp(im[..., :3]) == 0:
                    fail(f"{e}: blank image")
        with open(os.path.join(out, "index.html")) as f:
            page = f.read()
        links = re.findall(r"src='([^']+)'", page)
        if len(links) < 7:
            fail(f"index.html links {len(links)} images")
        for l in links:
            if not os.path.exists(os.path.join(out, l)):
                fail(f"index.html links missing {l}")
        # slice: a snapshot with all particles outside [1.5, 2.5] mm gives a picture with no red/blue
        d2 = tempfile.mkdtemp(prefix="ccdm_plot_run_slice_", dir=d)
        with h5py.File(os.path.join(d2, "particles_000000.h5"), "w") as h:
            h.attrs["time"] = [0.0]
            h.attrs["step"] = np.array([0], dtype=np.int64)
            h["species"] = np.array([0, 0], np.int32)
            h["diameter"] = np.array([0.01, 0.01])
            h["position"] = np.array([[0.03, 0.001, 0.1], [0.03, 0.0049, 0.2]])
        shutil.copy(os.path.join(d, "run.json"), d2)  # the domain box: a 10 mm circle covers many pixels
        sys.path.insert(0, os.path.join(HERE, "..", "tools"))
        import plot_run  # noqa: E402
        p = plot_run.flow_pattern_plot(d2, [0.0], (0.0015, 0.0025), ["flotsam"], os.path.join(d2, "fp.png"))
        im = plt.imread(p)[..., :3]
        red_outside = int(((im[..., 0] > 0.7) & (im[..., 1] < 0.3) & (im[..., 2] < 0.3)).sum())  # legend only
        with h5py.File(os.path.join(d2, "particles_000000.h5"), "r+") as h:
            h["position"][0, 1] = 0.002  # now one particle is inside
        p = plot_run.flow_pattern_plot(d2, [0.0], (0.0015, 0.0025), ["flotsam"], os.path.join(d2, "fp.png"))
        im = plt.imread(p)[..., :3]
        red_inside = int(((im[..., 0] > 0.7) & (im[..., 1] < 0.3) & (im[..., 2] < 0.3)).sum())
        # a 10 mm circle in a 65 mm wide panel at 150 dpi is > 1000 pixels; the legend marker ~ 50
        if not red_outside < 300 or not red_inside > red_outside + 1000:
            fail(f"thickness slice: red pixels {red_outside} (all outside) vs {red_inside} (one inside)")
        print("test_plot_run: OK")
    finally:
        shutil.rmtree(d, ignore_errors=True)


if __name__ == "__main__":
    main()
