#!/usr/bin/python3
"""PNGs of the paper's structure figures from a run file or an `analyze --out` file.

    /usr/bin/python3 scripts/plot_analysis.py FILE.h5 [FILE.h5 ...] [--out DIR]

With several files (a run file, or many `analyze --out` files of its frames),
the PDFs overlay every analysed frame and Fig. 4 has one point per frame.

  phi_vs_cycle.png         Fig. 1c: phi against cycle (time series)
  pdf_phi_local.png        Fig. 2:  PDFs of phi_local, one curve per analysed frame
  pdf_q6.png               Fig. 3:  PDFs of q6
  crystalline_vs_phi.png   Fig. 4:  crystalline percentage against phi

Analysis results are looked for in /timeseries (columns phi_mean,
crystalline_fraction, ...), in /frames/<name>/analysis (run files) and in
/analysis (files of `shearcell analyze --out`); see notes/output-format.md. A
figure whose data is missing is skipped with a line saying what is missing
(a run made before the analysis was wired in has frames but no analysis: run
`shearcell analyze RUN.h5 --frame NAME --out F.h5` on its frames).
"""
import argparse
import pathlib
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def analysed_frames(f, prefix=""):
    """(label, group) for each analysis group in the file, in frame order."""
    out = []
    if "analysis" in f:
        out.append((prefix + str(f.attrs.get("frame", "analysis")), f["analysis"]))
    if "frames" in f:
        def order(name):
            return (0, int(name[6:])) if name.startswith("cycle_") and name[6:].isdigit() else (1, name)
        for name in sorted(f["frames"], key=order):
            if "analysis" in f["frames"][name]:
                out.append((prefix + name, f["frames"][name]["analysis"]))
    return out


def plot_pdf(frames, key, xlabel, path, missing):
    have = [(lab, g[key]) for lab, g in frames if key in g]
    if not have:
        missing.append(f"{path.name}: no {key} group in any frame")
        return
    fig, ax = plt.subplots(figsize=(5, 4))
    for lab, g in have:
        edges = g["bin_edges"][()]
        centres = 0.5 * (edges[1:] + edges[:-1])
        line, = ax.plot(centres, g["density"][()], label=str(lab))
        a, mu, s = (g.attrs.get(k, np.nan) for k in ("fit_amplitude", "fit_mean", "fit_sigma"))
        if np.isfinite([a, mu, s]).all() and s > 0:
            ax.plot(centres, a * np.exp(-0.5 * ((centres - mu) / s) ** 2), ls=":", color=line.get_color())
    ax.set_xlabel(xlabel)
    ax.set_ylabel("PDF")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)
    print(f"wrote {path}")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("files", type=pathlib.Path, nargs="+")
    p.add_argument("--out", type=pathlib.Path, help="output folder (default: beside the first file)")
    args = p.parse_args()
    out = args.out or args.files[0].parent
    out.mkdir(parents=True, exist_ok=True)
    missing = []
    handles = [h5py.File(path, "r") for path in args.files]
    try:
        several = len(handles) > 1
        frames = [fr for path, f in zip(args.files, handles)
                  for fr in analysed_frames(f, f"{path.stem}:" if several else "")]
        series = [f["timeseries"] for f in handles if "timeseries" in f]

        # Fig. 1c: phi against cycle, one line per run file.
        fig, ax = plt.subplots(figsize=(5, 4))
        plotted, proxy = 0, False
        for path, f in zip(args.files, handles):
            ts = f["timeseries"] if "timeseries" in f else None
            cols = set(ts.keys()) if ts is not None else set()
            if ts is None or "cycle" not in cols or not ({"phi_mean", "phi"} & cols):
                continue
            # Run files: "phi" is the Voronoi phi when "phi_occupied" (the proxy)
            # sits beside it; in files from before the analysis, "phi" was the proxy.
            voronoi = "phi_mean" if "phi_mean" in cols else ("phi" if "phi_occupied" in cols else None)
            key = voronoi or "phi"
            proxy |= voronoi is None
            ax.plot(ts["cycle"][()], ts[key][()], "o-", ms=3, label=path.stem + ("" if voronoi else " (proxy)"))
            plotted += 1
        if plotted:
            ax.set_xlabel("cycle")
            ax.set_ylabel(r"$\phi$")
            ax.legend(fontsize=7)
            fig.tight_layout()
            fig.savefig(out / "phi_vs_cycle.png", dpi=150)
            print(f"wrote {out / 'phi_vs_cycle.png'}")
            if proxy:
                missing.append("phi_vs_cycle.png: no Voronoi phi_mean column; plotted the proxy column phi "
                               "(grain volume over the region between the walls)")
        else:
            missing.append("phi_vs_cycle.png: no time series with cycle and phi columns")
        plt.close(fig)

        plot_pdf(frames, "pdf_phi_local", r"$\phi_{local}$", out / "pdf_phi_local.png", missing)
        plot_pdf(frames, "pdf_q6", r"$q_6$", out / "pdf_q6.png", missing)

        # Fig. 4: crystalline percentage against phi: time series where they have
        # the columns, else one point per analysed frame.
        phi, cryst = [], []
        for ts in series:
            ts_phi = "phi_mean" if "phi_mean" in ts.keys() else ("phi" if "phi_occupied" in ts.keys() else None)
            if ts_phi and "crystalline_fraction" in ts.keys():
                phi += list(ts[ts_phi][()])
                cryst += list(ts["crystalline_fraction"][()])
        if not phi:
            for _, g in frames:
                if "phi_mean" in g.attrs and "crystalline_fraction" in g.attrs:
                    phi.append(g.attrs["phi_mean"])
                    cryst.append(g.attrs["crystalline_fraction"])
        if phi:
            fig, ax = plt.subplots(figsize=(5, 4))
            ax.plot(phi, 100 * np.asarray(cryst), "o", ms=4)
            ax.set_xlabel(r"$\phi$")
            ax.set_ylabel("crystalline grains (%)")
            fig.tight_layout()
            fig.savefig(out / "crystalline_vs_phi.png", dpi=150)
            plt.close(fig)
            print(f"wrote {out / 'crystalline_vs_phi.png'}")
        else:
            missing.append("crystalline_vs_phi.png: no phi_mean/crystalline_fraction in the time series or frames")
    finally:
        for f in handles:
            f.close()
    for m in missing:
        print(f"missing: {m}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
