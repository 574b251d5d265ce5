#!/usr/bin/python3
"""Plot phi against shear cycle for a shear-cell run (the paper's Fig. 1c).

    /usr/bin/python3 scripts/plot_phi.py RUN.h5 OUT.png

phi is the Voronoi volume fraction of the time series (the mean of phi_local
over free grains, the paper's definition; notes/output-format.md), drawn with
phi_occupied (the free grains' volume over the region between the walls' inner
faces) beside it; a run with analysis.enabled = false has only the latter.
Also plots the bottom wall's coordinate s. Uses only numpy, matplotlib and h5py.
"""
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after choosing the backend)


def main(argv):
    if len(argv) != 3:
        raise SystemExit(__doc__)
    path, png = argv[1], argv[2]
    with h5py.File(path, "r") as f:
        ts = f["timeseries"]
        names = ts.attrs["columns"].split(",")
        if "cycle" not in names:
            raise SystemExit(f"{path}: not a shear-cell run (no 'cycle' column)")
        cycle, s = ts["cycle"][:], ts["s"][:]
        curves = [(name, ts[name][:]) for name in ("phi", "phi_occupied") if name in names]
        status = f.attrs["status"]
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(6.5, 5.5))
    labels = {"phi": "Voronoi (mean phi_local)", "phi_occupied": "occupied region"}
    for name, values in curves:
        top.plot(cycle, values, "o-", label=labels[name])
    top.set_ylabel("phi")
    top.legend(fontsize="small")
    top.set_title(f"{path}  ({status})", fontsize="small")
    top.grid(True, alpha=0.3)
    bottom.plot(cycle, 1e3 * s, "o-", color="tab:red")
    bottom.set_ylabel("bottom wall s (mm)")
    bottom.set_xlabel("cycle")
    bottom.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(png, dpi=120)
    print(f"plot: {png}")


if __name__ == "__main__":
    main(sys.argv)
