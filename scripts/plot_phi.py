#!/usr/bin/python3
"""Plot phi against shear cycle for a shear-cell run (the paper's Fig. 1c).

    /usr/bin/python3 scripts/plot_phi.py RUN.h5 OUT.png

Top: the Voronoi volume fraction phi of the time series (the mean of
phi_local over free grains, the paper's definition; notes/output-format.md)
and phi_occupied (the free grains' volume over the region between the walls'
inner faces) beside it; a run with analysis.enabled = false has only the
latter. Bottom: the bottom wall's compaction, s - s(0) in grain diameters
(s is its coordinate along the sidewalls from the hinge; it grows as the
packing compacts). Uses scripts/shearcell_io.py and scripts/plot_style.py.
"""
import sys

import plot_style
import shearcell_io

plt = plot_style.pyplot()


def main(argv):
    if len(argv) != 3:
        raise SystemExit(__doc__)
    path, png = argv[1], argv[2]
    with shearcell_io.open_run(path) as run:
        if "cycle" not in run.columns:
            raise SystemExit(f"{path}: not a shear-cell run (no 'cycle' column)")
        cycle, s = run.series("cycle"), run.series("s")
        curves = [(name, run.series(name)) for name in ("phi", "phi_occupied") if name in run.columns]
        d = run.config["material"]["diameter"]
        title = f"{run.label()} ({run.status})"
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(6.5, 5.5))
    labels = {"phi": r"$\phi$: Voronoi (mean $\phi_{\rm local}$)", "phi_occupied": r"$\phi_{\rm occupied}$: occupied region"}
    for name, values in curves:
        top.plot(cycle, values, "o-", ms=4, label=labels[name])
    top.set_ylabel(r"volume fraction $\phi$")
    plot_style.legend_outside(top)
    top.set_title(title, fontsize="small")
    bottom.plot(cycle, (s - s[0]) / d, "o-", ms=4, color="tab:red")
    bottom.set_ylabel(r"compaction $(s - s_0)/d$")
    bottom.set_xlabel("cycle $n$")
    bottom.xaxis.set_major_locator(plot_style.integer_ticks())
    plot_style.save(fig, png)


if __name__ == "__main__":
    main(sys.argv)
