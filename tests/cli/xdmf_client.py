#!/usr/bin/python3
"""ParaView reads run.xdmf right: every frame, its points and its arrays.

    /usr/bin/python3 xdmf_client.py SHEARCELL WORKDIR

Runs a small shear cell with a frame (and its analysis) every cycle, then
opens DIR/run.xdmf with ParaView's own reader (pvpython, Debian's python3-paraview;
the test command installs it, and without it this exits 77, "skipped") in
the three ways a user does: a path with a directory from elsewhere, an
absolute path, and ./run.xdmf from inside DIR. Each time it asks ParaView for
every time step and checks what it returns against run.h5 (h5py): one time
step per distinct step (the final frame is the last cycle's state, so it is
left out), the frames' times, N points at the frames' positions, and the
arrays radius, role and the per-grain analysis (analysed, phi_local, q6,
crystalline, crystallite, structure) equal to analysis/ of the frame.

Not checked, because it cannot hold: `pvpython` opening a bare `run.xdmf`.
ParaView 5.11's reader (XdmfCoreReader) takes the whole name as the
directory when it has no '/', and looks for `run.xdmfrun.h5`; see
notes/output-format.md.
"""
import json
import os
import pathlib
import shutil
import subprocess
import sys

import h5py
import numpy as np

shearcell, work = sys.argv[1], pathlib.Path(sys.argv[2]).resolve()
if shutil.which("pvpython") is None:
    print("xdmf_client: pvpython not found (Debian's python3-paraview); skipped")
    sys.exit(77)
if work.exists():
    shutil.rmtree(work)
work.mkdir(parents=True)
cfg = work / "cell.toml"
cfg.write_text('[scene]\nkind = "cell"\n[scene.cell]\nedge = 5.0\nomega = 31.41592653589793\n'
               'steps_per_cycle = 4560\ncycles = 2\nframe_every = 1\n')
subprocess.run([shearcell, "run", str(cfg), "--out", str(work / "run")], check=True, stdout=subprocess.DEVNULL)

# Runs inside pvpython: every time step's points and arrays, as JSON.
FETCH = r"""
import json, sys
from paraview import servermanager as sm
from paraview.simple import OpenDataFile
from vtk.util.numpy_support import vtk_to_numpy
r = OpenDataFile(sys.argv[1])
r.UpdatePipelineInformation()
out = []
for t in list(r.TimestepValues):
    r.UpdatePipeline(t)
    d = sm.Fetch(r)
    pd = d.GetPointData()
    arrays = {pd.GetArrayName(i): vtk_to_numpy(pd.GetArray(i)).tolist() for i in range(pd.GetNumberOfArrays())}
    out.append({"time": t, "points": vtk_to_numpy(d.GetPoints().GetData()).tolist(), "arrays": arrays})
print("FRAMES " + json.dumps(out))
"""
script = work / "fetch.py"
script.write_text(FETCH)


def check(ok, what):
    if not ok:
        sys.exit(f"xdmf_client: {what}")


def paraview_frames(path, cwd):
    p = subprocess.run(["pvpython", str(script), str(path)], cwd=cwd, capture_output=True, text=True)
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith("FRAMES ")]
    check(p.returncode == 0 and lines, f"pvpython on {path} (cwd {cwd}) failed:\n{p.stdout[-2000:]}\n{p.stderr[-2000:]}")
    check("HDF5-DIAG" not in p.stderr, f"pvpython on {path}: HDF5 errors:\n{p.stderr[-2000:]}")
    return json.loads(lines[-1][len("FRAMES "):])


def same(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and np.array_equal(np.isnan(a), np.isnan(b)) and \
        np.array_equal(a[~np.isnan(a)], b[~np.isnan(b)])


with h5py.File(work / "run" / "run.h5", "r") as f:
    by_step = {}
    for name, fr in f["frames"].items():
        by_step.setdefault(int(fr.attrs["step"]), (name, fr))
    expected = [by_step[s] for s in sorted(by_step)]
    points = expected[0][1]["id"].shape[0]
    check(len(f["frames"]) == 4 and len(expected) == 3,
          f"expected frames cycle_0..2 and final (final at cycle_2's step), got {list(f['frames'])}")
    ways = [(work / "run" / "run.xdmf", work.parent), (os.path.relpath(work / "run" / "run.xdmf", work), work),
            ("./run.xdmf", work / "run")]
    for path, cwd in ways:
        frames = paraview_frames(path, cwd)
        check(len(frames) == len(expected), f"{path}: ParaView sees {len(frames)} time steps, expected {len(expected)}")
        for got, (name, fr) in zip(frames, expected):
            n = fr["id"].shape[0]
            check(abs(got["time"] - fr.attrs["time"]) <= 1e-12 * max(1.0, abs(fr.attrs["time"])),
                  f"{path}: frame {name} at time {got['time']}, run.h5 says {fr.attrs['time']}")
            check(np.array_equal(np.asarray(got["points"]), fr["position"][()]),
                  f"{path}: frame {name}: ParaView's {len(got['points'])} points differ from run.h5's {n} positions")
            arr = got["arrays"]
            for key in ("radius", "role", "id"):
                check(key in arr and same(arr[key], fr[key][()].ravel()), f"{path}: frame {name}: array {key}")
            an, ag = fr["analysis"], fr["analysis/all_grains"]
            rows = np.flatnonzero(np.asarray(arr["analysed"]) == 1)
            check(np.array_equal(fr["id"][()].ravel()[rows], an["id"][()].ravel()),
                  f"{path}: frame {name}: the analysed rows are not the analysis's grains")
            for key in ("phi_local", "q6", "crystalline", "crystallite", "structure"):
                check(key in arr and same(arr[key], ag[key][()].ravel()), f"{path}: frame {name}: array {key}")
                check(same(np.asarray(arr[key])[rows], an[key][()].ravel()),
                      f"{path}: frame {name}: {key} of the analysed rows differs from analysis/{key}")
            check(int(np.sum(arr["crystalline"])) == int(an.attrs["n_crystalline"]),
                  f"{path}: frame {name}: crystalline grains differ from n_crystalline")
print(f"xdmf_client: ParaView reads run.xdmf opened 3 ways: {len(expected)} time steps, "
      f"{points} points each, radius, role and the analysis arrays equal to run.h5")
