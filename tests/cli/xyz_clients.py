#!/usr/bin/python3
"""ASE reads shearcell's extended XYZ export, and the export keeps the analysis.

    /usr/bin/python3 xyz_clients.py SHEARCELL WORKDIR

Runs a small shear cell, exports its final frame with `shearcell convert`,
reads the file with ASE (python3-ase; the test command installs it, and this
exits 77, "skipped", without it) and checks what ASE sees against run.h5: the
grains, valid chemical symbols, positions relative to the box corner, the cell
and its periodicity, velocities, roles and radii. Then `shearcell analyze` on
the export (roles from its role column, no --wall) gives the same phi,
crystallinity and q6 as on run.h5, to 1e-12.
"""
import json
import pathlib
import subprocess
import sys

import h5py
import numpy as np

try:
    import ase.io
except ImportError:
    print("xyz_clients: python3-ase is not installed; skipped")
    sys.exit(77)

shearcell, work = sys.argv[1], pathlib.Path(sys.argv[2])
work.mkdir(parents=True, exist_ok=True)
cfg = work / "cell.toml"
cfg.write_text('[scene]\nkind = "cell"\n[scene.cell]\nedge = 5.0\nomega = 31.41592653589793\n'
               'steps_per_cycle = 4560\ncycles = 2\n')
subprocess.run([shearcell, "run", str(cfg), "--out", str(work / "run"), "--force"], check=True,
               stdout=subprocess.DEVNULL)
run, xyz = work / "run" / "run.h5", work / "final.xyz"
subprocess.run([shearcell, "convert", str(run), str(xyz), "--force"], check=True, stdout=subprocess.DEVNULL)

atoms = ase.io.read(xyz, format="extxyz")
with h5py.File(run, "r") as f:
    fr = f["frames/final"]
    order = np.argsort(fr["id"][()])
    x, v, role = fr["position"][()][order], fr["velocity"][()][order], fr["role"][()][order]
    lo, hi, periodic = fr.attrs["box_lo"], fr.attrs["box_hi"], fr.attrs["periodic"]
    radius = fr["radius"][()][order]


def check(ok, what):
    if not ok:
        sys.exit(f"xyz_clients: {what}")


check(len(atoms) == len(x), f"ASE read {len(atoms)} grains, run.h5 has {len(x)}")
symbols = {"C": 0, "Si": 1, "O": 2}
check(set(atoms.get_chemical_symbols()) <= set(symbols), f"symbols {set(atoms.get_chemical_symbols())}")
check(np.array_equal([symbols[s] for s in atoms.get_chemical_symbols()], role), "symbols do not follow the roles")
check(np.array_equal(atoms.arrays["role"], np.array(["free", "fixed", "driven"])[role]), "role column")
check(np.allclose(atoms.get_positions(), x - lo, rtol=0, atol=1e-15), "positions are not x - box_lo")
check(np.allclose(atoms.cell.array, np.diag(hi - lo), rtol=1e-15, atol=0), f"cell {atoms.cell.array}")
check(list(atoms.pbc) == [bool(p) for p in periodic], f"pbc {atoms.pbc}")
check(np.array_equal(atoms.arrays["velo"], v), "velocities (velo)")
check(np.array_equal(atoms.arrays["radius"], radius), "radius")
check((atoms.get_positions() >= -1e-15).all() and (atoms.get_positions() <= (hi - lo) + 1e-15).all(),
      "grains outside ASE's cell")


def analysis(path, *extra):
    out = subprocess.run([shearcell, "analyze", str(path), "--json", *extra], check=True, capture_output=True,
                         text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


a, b = analysis(run), analysis(xyz, "--diameter", "3e-3")
for key in ("n_free", "phi_mean", "phi_weighted", "q6_mean", "crystalline_fraction"):
    check(abs(a[key] - b[key]) <= 1e-12 * max(1.0, abs(a[key])), f"analysis {key}: run.h5 {a[key]}, export {b[key]}")
print(f"xyz_clients: ASE reads the export ({len(atoms)} grains); analysis of the export = run.h5's "
      f"(phi {b['phi_mean']:.6f}, {b['n_free']} free)")
