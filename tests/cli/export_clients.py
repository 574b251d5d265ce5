#!/usr/bin/python3
"""The exports keep what the run file says, and ASE reads the XYZ one.

    /usr/bin/python3 export_clients.py SHEARCELL WORKDIR

Runs a small shear cell and exports its final frame with `shearcell convert`
to LAMMPS data and to extended XYZ. `shearcell analyze` on each export (the
roles from the LAMMPS types or the XYZ role column, the LAMMPS boundary from
its title: no --wall, no --periodic) gives the same phi, crystallinity and q6
as on run.h5, to 1e-12. Then two real clients (the test command installs
them; without one this exits 77, "skipped", after the other's checks):

- LAMMPS (Debian's `lmp`) reads the data file with the boundary `convert`
  prints, and with pair gran/hooke (k_n = k, no damping, no friction: eq. 1)
  and the wall-wall types excluded, its sum of the pair forces over all
  contacts (compute pair/local force, run 0) equals the sum of shearcell's
  contact forces of that frame (output.contacts) to 1e-10. LAMMPS's granular
  pair styles tally no energy, so the energy is checked with the same spring
  as a tabulated potential (pair_style table spline, E = k (d - r)^2 / 2): its
  pair energy equals shearcell's spring energy of the frame to 1e-10.
- ASE (python3-ase) reads the XYZ file, and what it sees is checked against
  run.h5: the grains, valid chemical symbols, positions relative to the box
  corner, the cell and its periodicity, velocities, roles and radii.
"""
import json
import pathlib
import re
import shutil
import subprocess
import sys

import h5py
import numpy as np

shearcell, work = sys.argv[1], pathlib.Path(sys.argv[2])
work.mkdir(parents=True, exist_ok=True)
cfg = work / "cell.toml"
cfg.write_text('[scene]\nkind = "cell"\n[scene.cell]\nedge = 5.0\nomega = 31.41592653589793\n'
               'steps_per_cycle = 4560\ncycles = 2\n[output]\ncontacts = true\n')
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

def lammps(script):
    """LAMMPS's output of work/SCRIPT, refusing any warning."""
    log = subprocess.run(["lmp", "-in", str(work / script), "-log", "none", "-echo", "none"], check=True,
                         capture_output=True, text=True, cwd=work).stdout
    check("WARNING" not in log, f"LAMMPS warned: {[l for l in log.splitlines() if 'WARNING' in l]}")
    return log


missing = []
boundary = re.search(r"`(boundary [fp] [fp] [fp])`", told).group(1)
if shutil.which("lmp"):
    (work / "in.check").write_text(
        f"units si\natom_style sphere\n{boundary}\nread_data {lmp}\n"
        "pair_style gran/hooke 654 0 0 0 0 0\npair_coeff * *\ncomm_modify vel yes\nneighbor 0.0003 bin\n"
        "neigh_modify exclude type 2 2 exclude type 3 3 exclude type 2 3\n"
        "compute p all pair/local dist force\ncompute s all reduce sum c_p[2]\n"
        "thermo_style custom step c_s\nthermo_modify format float %.17g\nrun 0\n")
    log = lammps("in.check")
    lmp_sum = float(re.search(r"^\s*Step c_s\s*\n\s*0\s+(\S+)", log, re.M).group(1))
    with h5py.File(run, "r") as f:
        ours = f["frames/final/contacts/normal_force"][()].sum()
    check(abs(lmp_sum - ours) <= 1e-10 * ours, f"LAMMPS pair forces sum to {lmp_sum} N, shearcell's to {ours} N")
    print(f"export_clients: LAMMPS reads the data file; its pair forces sum to shearcell's ({ours:.12g} N, "
          f"relative difference {abs(lmp_sum - ours) / ours:.1e})")
    # The energy: gran/hooke tallies none, so the same spring, E = k (d - r)^2 / 2
    # for r < d, as a tabulated pair potential (pair_style table, spline: a
    # clamped cubic spline of a quadratic, so the table adds only rounding).
    k, d, r_lo, n = 654.0, 3e-3, 1.5e-3, 2001
    rows = []
    for i in range(n):
        r = r_lo + (d - r_lo) * i / (n - 1)
        rows.append(f"{i + 1} {r:.17g} {0.5 * k * (d - r) ** 2:.17g} {k * (d - r):.17g}")
    (work / "spring.table").write_text(f"SPRING\nN {n} R {r_lo:.17g} {d:.17g} FPRIME {-k:.17g} {-k:.17g}\n\n"
                                       + "\n".join(rows) + "\n")
    (work / "in.energy").write_text(
        f"units si\natom_style sphere\n{boundary}\nread_data {lmp}\n"
        f"pair_style table spline 100000\npair_coeff * * spring.table SPRING {d}\nneighbor 0.0003 bin\n"
        "neigh_modify exclude type 2 2 exclude type 3 3 exclude type 2 3\n"
        "fix still all nve/sphere\nthermo_style custom step pe\nthermo_modify format float %.17g norm no\nrun 0\n")
    log = lammps("in.energy")
    lmp_pe = float(re.search(r"^\s*Step PotEng\s*\n\s*0\s+(\S+)", log, re.M).group(1))
    with h5py.File(run, "r") as f:
        spring = float((f["frames/final/contacts/normal_force"][()] ** 2).sum() / (2.0 * k))
    check(abs(lmp_pe - spring) <= 1e-10 * spring,
          f"LAMMPS pair energy {lmp_pe} J, shearcell's spring energy {spring} J")
    print(f"export_clients: LAMMPS's pair energy of the same spring equals shearcell's spring energy "
          f"({spring:.12g} J, relative difference {abs(lmp_pe - spring) / spring:.1e})")
else:
    missing.append("LAMMPS (lmp)")

try:
    import ase.io
except ImportError:
    print(f"export_clients: python3-ase is not installed; the ASE part is skipped")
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
if missing:
    print(f"export_clients: not installed, skipped: {', '.join(missing)}")
    sys.exit(77)
