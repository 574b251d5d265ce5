#!/usr/bin/python3
"""Crystallinity and local volume fraction next to each wall of a shear-cell run
against the interior, frame by frame: do the walls nucleate the crystal?

    /usr/bin/python3 scripts/wall_layers.py RUN.h5 [--near 2] [--far 3] [--json OUT.json]

For every frame with an analysis (cycle_N, final, failed), the free grains are
split by their distance from the walls' inner faces at theta = 0 (frames are
taken at cycle ends): within --near d of the left, right, bottom or top wall,
and the interior, more than --far d from every wall. The faces: x = t and
x = L + 2d - t (sidewalls), y = t at the cut plus the bottom's travel (the mean
height of the bottom wall's grains, + t/2), y = 1.675 L - t (top). Prints, per
frame and region, the grains, the crystalline fraction (ten Wolde, the run's
thresholds) and the mean phi_local.
"""
import argparse
import json
import sys
import tomllib

import h5py
import numpy as np


def regions(frame, cfg):
    d = cfg["material"]["diameter"]
    cell = cfg["scene"]["cell"]
    L, t = cell["edge"] * d, cell["wall_thickness"] * d
    lx, ly = L + 2 * d, 1.675 * L
    x = frame["position"][:]
    role = frame["role"][:]
    ids = frame["id"][:]
    driven = role == 2
    side = driven & ((x[:, 0] < t) | (x[:, 0] >= lx - t))
    bottom = driven & ~side & (x[:, 1] < 0.5 * ly)
    y_bottom = x[bottom, 1].mean() + 0.5 * t
    a = frame["analysis"]
    aid = a["id"][:]
    pos = {i: k for k, i in enumerate(ids)}
    xa = x[[pos[i] for i in aid]]
    dist = {
        "left": xa[:, 0] - t,
        "right": lx - t - xa[:, 0],
        "bottom": xa[:, 1] - y_bottom,
        "top": ly - t - xa[:, 1],
    }
    near = {w: dist[w] < cfg_near * d for w in dist}
    interior = np.all([dist[w] > cfg_far * d for w in dist], axis=0)
    return a, near, interior


def summarize(a, mask):
    n = int(mask.sum())
    if n == 0:
        return {"n": 0, "crystalline": float("nan"), "phi_local": float("nan")}
    return {"n": n, "crystalline": float(a["crystalline"][:][mask].mean()),
            "phi_local": float(a["phi_local"][:][mask].mean())}


def main():
    global cfg_near, cfg_far
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run")
    p.add_argument("--near", type=float, default=2.0, help="d: a grain this close to a wall is next to it")
    p.add_argument("--far", type=float, default=3.0, help="d: interior grains are farther than this from every wall")
    p.add_argument("--json", help="write the table as JSON here")
    args = p.parse_args()
    cfg_near, cfg_far = args.near, args.far
    out = []
    with h5py.File(args.run, "r") as f:
        cfg = tomllib.loads(f["config"].asstr()[()])
        if cfg["scene"]["kind"] != "cell":
            sys.exit(f"{args.run}: not a cell run")
        frames = sorted(f["frames"].items(), key=lambda kv: kv[1].attrs["step"])
        print(f"# {args.run}: near = within {args.near} d of a wall's inner face, interior = more than {args.far} d from every wall")
        print(f"{'frame':>10} {'region':>8} {'grains':>7} {'crystalline':>12} {'phi_local':>10}")
        for name, fr in frames:
            if "analysis" not in fr:
                continue
            a, near, interior = regions(fr, cfg)
            row = {"frame": name, "step": int(fr.attrs["step"]), "time": float(fr.attrs["time"])}
            for w, m in list(near.items()) + [("interior", interior), ("all", np.ones_like(interior))]:
                row[w] = summarize(a, m)
                r = row[w]
                print(f"{name:>10} {w:>8} {r['n']:7d} {r['crystalline']:12.4f} {r['phi_local']:10.4f}")
            out.append(row)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1)


if __name__ == "__main__":
    main()
