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
import numpy as np
import plot_style
import shearcell_io

plt = plot_style.pyplot()


def file_label(path, f):
    """Runs by L, A and seed (shearcell_io.Run.label); other files by name."""
    if f.attrs.get("format") == "shearcell-run":
        with shearcell_io.open_run(path) as run:
            return run.label()
    return path.stem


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
    """PDF per frame: from the per-grain values (phi_local, q6) with bins from
    their number and spread, else the stored histogram; dotted: the stored
    Gaussian fit."""
    have = [(lab, g) for lab, g in frames if key in g]
    if not have:
        missing.append(f"{path.name}: no {key} group in any frame")
        return
    per_grain = key.removeprefix("pdf_")
    fig, ax = plt.subplots(figsize=(6, 4))
    for lab, g in have:
        if per_grain in g:
            v = g[per_grain][()]
            v = v[np.isfinite(v)]
            density, edges = np.histogram(v, bins=shearcell_io.bins_for(v), density=True)
        else:
            density, edges = g[key]["density"][()], g[key]["bin_edges"][()]
        centres = 0.5 * (edges[1:] + edges[:-1])
        line, = ax.plot(centres, density, "o-", ms=3, label=str(lab))
        a, mu, s = (g[key].attrs.get(k, np.nan) for k in ("fit_amplitude", "fit_mean", "fit_sigma"))
        if np.isfinite([a, mu, s]).all() and s > 0:
            x = np.linspace(edges[0], edges[-1], 200)
            ax.plot(x, a * np.exp(-0.5 * ((x - mu) / s) ** 2), ls=":", color=line.get_color())
    ax.set_xlabel(xlabel)
    ax.set_ylabel(f"PDF of {xlabel}")
    plot_style.legend_outside(ax, title="dotted: Gaussian fit")
    plot_style.save(fig, path)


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
        labels = [file_label(path, f) for path, f in zip(args.files, handles)]
        frames = [fr for lab, f in zip(labels, handles) for fr in analysed_frames(f, f"{lab}: " if several else "")]
        series = [f["timeseries"] for f in handles if "timeseries" in f]

        # Fig. 1c: phi against cycle, one line per run file.
        fig, ax = plt.subplots(figsize=(6, 4))
        plotted, proxy = 0, False
        for lab, f in zip(labels, handles):
            ts = f["timeseries"] if "timeseries" in f else None
            cols = set(ts.keys()) if ts is not None else set()
            if ts is None or "cycle" not in cols or not ({"phi_mean", "phi"} & cols):
                continue
            # Run files: "phi" is the Voronoi phi when "phi_occupied" (the proxy)
            # sits beside it; in files from before the analysis, "phi" was the proxy.
            voronoi = "phi_mean" if "phi_mean" in cols else ("phi" if "phi_occupied" in cols else None)
            key = voronoi or "phi"
            proxy |= voronoi is None
            ax.plot(ts["cycle"][()], ts[key][()], "o-", ms=3, label=lab + ("" if voronoi else " (proxy)"))
            plotted += 1
        if plotted:
            ax.set_xlabel("cycle $n$")
            ax.set_ylabel(r"Voronoi volume fraction $\phi$")
            ax.xaxis.set_major_locator(plot_style.integer_ticks())
            plot_style.legend_outside(ax)
            plot_style.save(fig, out / "phi_vs_cycle.png")
            if proxy:
                missing.append("phi_vs_cycle.png: no Voronoi phi_mean column; plotted the proxy column phi "
                               "(grain volume over the region between the walls)")
        else:
            missing.append("phi_vs_cycle.png: no time series with cycle and phi columns")
        plt.close(fig)

        plot_pdf(frames, "pdf_phi_local", r"$\phi_{\rm local}$", out / "pdf_phi_local.png", missing)
        plot_pdf(frames, "pdf_q6", r"$q_6$", out / "pdf_q6.png", missing)

        # Fig. 4: crystalline percentage against phi: time series where they have
        # the columns, else one point per analysed frame.
        fig, ax = plt.subplots(figsize=(6, 4))
        drawn = 0
        for lab, f in zip(labels, handles):
            ts = f["timeseries"] if "timeseries" in f else None
            cols = set(ts.keys()) if ts is not None else set()
            ts_phi = "phi_mean" if "phi_mean" in cols else ("phi" if "phi_occupied" in cols else None)
            if ts_phi and "crystalline_fraction" in cols:
                ax.plot(ts[ts_phi][()], 100 * ts["crystalline_fraction"][()], "o", ms=4, label=lab)
                drawn += 1
        if not drawn:
            pts = [(g.attrs["phi_mean"], g.attrs["crystalline_fraction"]) for _, g in frames
                   if "phi_mean" in g.attrs and "crystalline_fraction" in g.attrs]
            if pts:
                ax.plot(*zip(*[(p, 100 * c) for p, c in pts]), "o", ms=4, label="analysed frames")
                drawn = 1
        if drawn:
            ax.set_xlabel(r"Voronoi volume fraction $\phi$")
            ax.set_ylabel("crystalline grains (%)")
            plot_style.legend_outside(ax)
            plot_style.save(fig, out / "crystalline_vs_phi.png")
        else:
            plt.close(fig)
            missing.append("crystalline_vs_phi.png: no phi_mean/crystalline_fraction in the time series or frames")
    finally:
        for f in handles:
            f.close()
    for m in missing:
        print(f"missing: {m}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
