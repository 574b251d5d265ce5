#!/usr/bin/python3
"""The exports keep what the run file says, and ASE reads the XYZ one.

    /usr/bin/python3 export_clients.py SHEARCELL WORKDIR

Runs a small shear cell and exports its final frame with `shearcell convert`
to LAMMPS data and to extended XYZ. `shearcell analyze` on each export (the
roles from the LAMMPS types or the XYZ role column, the LAMMPS boundary from
its title: no --wall, no --periodic) gives the same phi, crystallinity and q6
as on run.h5, to 1e-12. Then ASE (python3-ase; the test command installs it,
and this exits 77, "skipped", without it) reads the XYZ file, and what it
sees is checked against run.h5: the grains, valid chemical symbols, positions
relative to the box corner, the cell and its periodicity, velocities, roles
and radii.
"""
import json
import pathlib
import subprocess
import sys

import h5py
import numpy as np

shearcell, work = sys.argv[1], pathlib.Path(sys.argv[2])
work.mkdir(parents=True, exist_ok=True)
cfg = work / "cell.toml"
cfg.write_text('[scene]\nkind = "cell"\n[scene.cell]\nedge = 5.0\nomega = 31.41592653589793\n'
               'steps_per_cycle = 4560\ncycles = 2\n')
subprocess.run([shearcell, "run", str(cfg), "--out", str(work / "run"), "--force"], check=True,
               stdout=subprocess.DEVNULL)
run, xyz, lmp = work / "run" / "run.h5", work / "final.xyz", work / "final.data"
subprocess.run([shearcell, "convert", str(run), str(xyz), "--force"], check=True, stdout=subprocess.DEVNULL)
told = subprocess.run([shearcell, "convert", str(run), str(lmp), "--force"], check=True, capture_output=True,
                      text=True).stdout


def check(ok, what):
    if not ok:
        sys.exit(f"export_clients: {what}")


def analysis(path, *extra):
    out = subprocess.run([shearcell, "analyze", str(path), "--json", *extra], check=True, capture_output=True,
                         text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


check("boundary f f p" in told, f"convert did not print the boundary line: {told}")
a = analysis(run)
for export in (lmp, xyz):
    b = analysis(export, "--diameter", "3e-3")
    for key in ("n_free", "phi_mean", "phi_weighted", "q6_mean", "crystalline_fraction"):
        check(abs(a[key] - b[key]) <= 1e-12 * max(1.0, abs(a[key])),
              f"analysis {key} of {export.name}: run.h5 {a[key]}, export {b[key]}")
print(f"export_clients: analysis of the LAMMPS and XYZ exports = run.h5's (phi {a['phi_mean']:.6f}, {a['n_free']} free)")

try:
    import ase.io
except ImportError:
    print("export_clients: python3-ase is not installed; the ASE part is skipped")
    sys.exit(77)

atoms = ase.io.read(xyz, format="extxyz")
with h5py.File(run, "r") as f:
    fr = f["frames/final"]
    order = np.argsort(fr["id"][()])
    x, v, role = fr["position"][()][order], fr["velocity"][()][order], fr["role"][()][order]
    lo, hi, periodic = fr.attrs["box_lo"], fr.attrs["box_hi"], fr.attrs["periodic"]
    radius = fr["radius"][()][order]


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

print(f"export_clients: ASE reads the XYZ export ({len(atoms)} grains)")
