#!/usr/bin/python3
"""Jitter and bond-count threshold study of `shearcell analyze` (notes/analysis.md).

Writes jittered FCC/HCP crystals as extended XYZ files and a random dense packing
(a `shearcell run` of configs/examples/box.toml), analyses each with
`shearcell analyze --json` and prints markdown tables.

    /usr/bin/python3 scripts/analysis_study.py BUILD/shearcell [WORKDIR]
"""
import json
import pathlib
import subprocess
import sys

import h5py
import numpy as np

D = 3e-3  # grain diameter, m


def fcc(n):
    a = np.sqrt(2.0) * D
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    cells = np.array([[i, j, k] for i in range(n) for j in range(n) for k in range(n)])
    x = ((cells[:, None, :] + basis[None, :, :]).reshape(-1, 3) + 0.01) * a
    return x, np.full(3, n * a)


def hcp(nx, ny, nz):
    cell = np.array([D, np.sqrt(3.0) * D, np.sqrt(8.0 / 3.0) * D])
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 5 / 6, 0.5], [0, 1 / 3, 0.5]])
    cells = np.array([[i, j, k] for i in range(nx) for j in range(ny) for k in range(nz)])
    x = ((cells[:, None, :] + basis[None, :, :]).reshape(-1, 3) + 0.01) * cell
    return x, cell * np.array([nx, ny, nz])


def bcc(n):
    a = 2.0 / np.sqrt(3.0) * D
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0.5]])
    cells = np.array([[i, j, k] for i in range(n) for j in range(n) for k in range(n)])
    x = ((cells[:, None, :] + basis[None, :, :]).reshape(-1, 3) + 0.01) * a
    return x, np.full(3, n * a)


def write_xyz(path, x, box):
    with open(path, "w") as f:
        f.write(f"{len(x)}\n")
        f.write(f'Lattice="{box[0]!r} 0 0 0 {box[1]!r} 0 0 0 {box[2]!r}" Origin="0 0 0" pbc="T T T" '
                "Properties=species:S:1:pos:R:3\n")
        for r in x:
            f.write(f"G {r[0]!r} {r[1]!r} {r[2]!r}\n")


def analyze(exe, path, *args):
    out = subprocess.run([exe, "analyze", str(path), "--json", *args], check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main():
    exe = sys.argv[1]
    work = pathlib.Path(sys.argv[2] if len(sys.argv) > 2 else "analysis_study")
    work.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(3)
    dia = ["--diameter", repr(D)]

    # Per-grain q6 deviation from the perfect lattice, voronoi-weighted (analyze --out).
    print("| lattice | jitter (d) | max abs dq6 | max/jitter | rms dq6 | mean q6 shift | crystalline % | label kept % |")
    print("|---|---|---|---|---|---|---|---|")
    for name, (x0, box), label in (("FCC 256", fcc(4), "fcc_fraction"), ("HCP 144", hcp(4, 3, 3), "hcp_fraction"),
                                   ("BCC 250", bcc(5), "bcc_fraction")):
        q0 = None
        for eps in (0.0, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 3e-2, 0.1):
            x = np.mod(x0 + eps * D * rng.uniform(-1, 1, x0.shape), box)
            path = work / f"j_{name.split()[0].lower()}_{eps:g}.xyz"
            h5 = path.with_suffix(".h5")
            write_xyz(path, x, box)
            r = analyze(exe, path, *dia, "--out", str(h5), "--force")
            with h5py.File(h5, "r") as f:
                q6 = f["analysis/q6"][()]
            if q0 is None:
                q0 = q6
                continue
            dq = q6 - q0
            print(f"| {name} | {eps:g} | {np.abs(dq).max():.2e} | {np.abs(dq).max() / eps:.2f} | "
                  f"{np.sqrt(np.mean(dq ** 2)):.2e} | {dq.mean():.2e} | {100 * r['crystalline_fraction']:.1f} | "
                  f"{100 * r[label]:.1f} |")
    print()

    print("| crystal | jitter (d) | q6 weighted | q6 unweighted Voronoi | cryst. % (6 / 7 / 8 bonds) | fcc % | hcp % |")
    print("|---|---|---|---|---|---|---|")
    for name, (x0, box) in (("FCC 256", fcc(4)), ("HCP 144", hcp(4, 3, 3))):
        for eps in (0.0, 1e-6, 1e-4, 1e-3, 1e-2, 3e-2, 5e-2, 0.1, 0.15, 0.2):
            x = np.mod(x0 + eps * D * rng.uniform(-1, 1, x0.shape), box)
            path = work / f"{name.split()[0].lower()}_{eps:g}.xyz"
            write_xyz(path, x, box)
            runs = {b: analyze(exe, path, *dia, "--min-bonds", str(b)) for b in (6, 7, 8)}
            unw = analyze(exe, path, *dia, "--neighbors", "voronoi")
            cr = " / ".join(f"{100 * runs[b]['crystalline_fraction']:.1f}" for b in (6, 7, 8))
            print(f"| {name} | {eps:g} | {runs[7]['q6_mean']:.4f} | {unw['q6_mean']:.4f} | {cr} | "
                  f"{100 * runs[7]['fcc_fraction']:.1f} | {100 * runs[7]['hcp_fraction']:.1f} |")
    # Random dense packing: FIRE at phi = 0.64 (one step of the box scene, drag off).
    run = work / "random"
    subprocess.run([exe, "run", "configs/examples/box.toml", "--out", str(run), "--force",
                    "--set", "scene.box.grains=4000", "--set", "scene.box.volume_fraction=0.64",
                    "--set", "scene.box.initial_speed=0", "--set", "time.steps=1"],
                   check=True, capture_output=True)
    print()
    print("| random packing, 4000 grains | neighbours | phi | q6 | cryst. % (6 / 7 / 8 bonds) | largest (6 / 7 / 8) |")
    print("|---|---|---|---|---|---|")
    for nb in ("voronoi-weighted", "voronoi", "nearest:12"):
        runs = {b: analyze(exe, run / "run.h5", "--neighbors", nb, "--min-bonds", str(b)) for b in (6, 7, 8)}
        cr = " / ".join(f"{100 * runs[b]['crystalline_fraction']:.2f}" for b in (6, 7, 8))
        lg = " / ".join(str(runs[b]["largest_crystallite"]) for b in (6, 7, 8))
        print(f"| | {nb} | {runs[7]['phi_mean']:.4f} | {runs[7]['q6_mean']:.4f} | {cr} | {lg} |")


if __name__ == "__main__":
    main()
