#!/usr/bin/python3
"""Check ccdm XDMF index files: valid XML, a temporal collection with increasing times, and
every HDF5 path and dimension they name exists in the HDF5 files with that shape, number
type and precision; the time of each grid equals the `time` attribute of its file.
Usage: check_xdmf.py FILE.xdmf [FILE.xdmf ...]   (exit 0 when all are fine)"""
import os
import sys
import xml.etree.ElementTree as ET

import h5py
import numpy as np


def fail(msg):
    print("check_xdmf: FAIL:", msg)
    sys.exit(1)


def check(path):
    root = ET.parse(path).getroot()  # raises on invalid XML
    if root.tag != "Xdmf":
        fail(f"{path}: root is {root.tag}")
    coll = root.find("Domain/Grid")
    if coll is None or coll.get("GridType") != "Collection" or coll.get("CollectionType") != "Temporal":
        fail(f"{path}: no temporal collection")
    grids = coll.findall("Grid")
    if not grids:
        fail(f"{path}: no snapshots")
    base = os.path.dirname(os.path.abspath(path))
    last_t = None
    n_items = 0
    for g in grids:
        t = float(g.find("Time").get("Value"))
        if last_t is not None and not t > last_t:
            fail(f"{path}: times not increasing ({last_t} then {t})")
        last_t = t
        topo = g.find("Topology")
        kind = topo.get("TopologyType")
        files = set()
        for item in g.iter("DataItem"):
            if item.get("Format") != "HDF":
                continue
            n_items += 1
            fname, dset = item.text.strip().split(":", 1)
            h5path = os.path.join(base, fname)
            if not os.path.exists(h5path):
                fail(f"{path}: {fname} does not exist")
            files.add(h5path)
            dims = tuple(int(x) for x in item.get("Dimensions").split())
            with h5py.File(h5path, "r") as f:
                if dset not in f:
                    fail(f"{path}: {fname}:{dset} does not exist")
                d = f[dset]
                if d.shape != dims:
                    fail(f"{path}: {fname}:{dset} has shape {d.shape}, the XDMF says {dims}")
                is_int = d.dtype.kind in "iu"
                if (item.get("NumberType") == "Int") != is_int:
                    fail(f"{path}: {fname}:{dset} number type {d.dtype} vs {item.get('NumberType')}")
                if int(item.get("Precision")) != d.dtype.itemsize:
                    fail(f"{path}: {fname}:{dset} precision {d.dtype.itemsize} vs {item.get('Precision')}")
        if len(files) != 1:
            fail(f"{path}: a snapshot grid should point into exactly one file, got {files}")
        with h5py.File(files.pop(), "r") as f:
            ftime = float(np.ravel(f.attrs["time"])[0])
            if ftime != t:
                fail(f"{path}: Time {t} != file time {ftime}")
            if kind == "Polyvertex":
                n = int(topo.get("NumberOfElements"))
                if f["position"].shape != (n, 3):
                    fail(f"{path}: Polyvertex of {n} but position is {f['position'].shape}")
            elif kind == "3DCoRectMesh":
                nodes = tuple(int(x) for x in topo.get("Dimensions").split())
                cells = tuple(int(c) for c in f.attrs["cells"])  # nx, ny, nz
                if nodes != (cells[2] + 1, cells[1] + 1, cells[0] + 1):
                    fail(f"{path}: mesh nodes {nodes} vs cells {cells}")
                geo = g.find("Geometry")
                if geo.get("GeometryType") != "ORIGIN_DXDYDZ":
                    fail(f"{path}: geometry {geo.get('GeometryType')}")
                o, h = [[float(x) for x in it.text.split()] for it in geo.findall("DataItem")]
                if o != list(f.attrs["origin"][::-1]) or h != list(f.attrs["spacing"][::-1]):
                    fail(f"{path}: origin/spacing differ from the file's attributes")
                for a in g.findall("Attribute"):
                    if a.get("Center") != "Cell":
                        fail(f"{path}: field attribute {a.get('Name')} not cell-centred")
            else:
                fail(f"{path}: unexpected topology {kind}")
    print(f"check_xdmf: {path}: {len(grids)} snapshots, {n_items} HDF5 items OK")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        fail("no files given")
    for p in sys.argv[1:]:
        check(p)
