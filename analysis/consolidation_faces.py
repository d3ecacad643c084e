#!/usr/bin/env python3
"""The faces of a consolidation column's fluid grid against its grains, at the load step (the
first particles VTK frame): each face's line solid fraction (the chords of the disks it cuts,
over the width: the solid that crosses the face as the grains move) against the cells' solid
fraction (each disk's exact area between two faces). docs/studies/consolidation/README.md.

    /usr/bin/python3 analysis/consolidation_faces.py RUN [RUN ...]     (needs python3-vtk9)
"""
import argparse
import glob
import json
import math
import os
import re
import sys

import numpy as np


def disk_area_below(r, a):
    """Area of disks of radius r below the height a (measured from their centres)."""
    a = np.clip(a, -r, r)
    return r * r * (np.arcsin(a / r) + math.pi / 2) + a * np.sqrt(r * r - a * a)


def particles(path):
    try:
        import vtk
        from vtk.util.numpy_support import vtk_to_numpy
    except ImportError:
        sys.exit("consolidation_faces.py: needs VTK's Python module (Debian: python3-vtk9, in /usr/bin/python3)")
    rd = vtk.vtkXMLPolyDataReader()
    rd.SetFileName(path)
    rd.Update()
    pd = rd.GetOutput()
    radius = pd.GetPointData().GetArray("radius_m")
    if radius is None:
        sys.exit(f"consolidation_faces.py: {path} has no point array radius_m")
    return vtk_to_numpy(pd.GetPoints().GetData())[:, 1], vtk_to_numpy(radius)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", help="run folders of the consolidation_1d scene (with vtk/)")
    args = ap.parse_args()
    print("run,faces,face_line_solid_mean,face_line_solid_sd,cell_solid_mean,cell_solid_sd,ratio")
    for run in args.runs:
        s = json.load(open(os.path.join(run, "summary.json")))
        if s.get("scene") != "consolidation_1d":
            sys.exit(f"consolidation_faces.py: {run} is not a consolidation_1d run")
        cfg = open(os.path.join(run, "config.resolved.toml")).read()
        m = re.search(r"^cells\s*=\s*\[\s*\d+\s*,\s*(\d+)\s*\]", cfg, re.M)
        frames = sorted(glob.glob(os.path.join(run, "vtk", "particles_*.vtp")))
        if not m or not frames:
            sys.exit(f"consolidation_faces.py: {run}: no fluid.cells in config.resolved.toml or no particles VTK")
        H, W, top = s["column_height_m"], s["column_width_m"], s["grid_height_m"]
        dy = top / int(m.group(1))
        y, r = particles(frames[0])
        rows = int(math.ceil(H / dy))  # the fluid rows below the column top
        faces = np.arange(1, rows) * dy
        line = np.array([np.sum(2 * np.sqrt(np.clip(r * r - (yf - y) ** 2, 0, None))) / W for yf in faces])
        cell = np.array([np.sum(disk_area_below(r, (j + 1) * dy - y) - disk_area_below(r, j * dy - y)) / (W * dy)
                         for j in range(rows - 1)])
        print(f"{run},{len(faces)},{line.mean():.4f},{line.std():.4f},{cell.mean():.4f},{cell.std():.4f},"
              f"{line.mean() / cell.mean():.3f}")


if __name__ == "__main__":
    main()
