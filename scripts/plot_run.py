#!/usr/bin/python3
"""Plot the energy ledger of a shearcell run file.

    /usr/bin/python3 scripts/plot_run.py RUN.h5 OUT.png

Top panel (log y): kinetic and spring energy, the energy removed by drag, and
the other ledger terms when they are not zero (gravitational energy released,
work by driven grains, loads and the moving fluid). Bottom panel (linear y): the
ledger residual, (E - E0) - (sources - sinks), which is zero for an exact
integration and O(dt^2) for ours. The file layout is in notes/output-format.md.
Uses scripts/shearcell_io.py and scripts/plot_style.py (numpy, matplotlib, h5py).
"""
import sys

import numpy as np
import plot_style
import shearcell_io

plt = plot_style.pyplot()


def read_timeseries(path):
    try:
        with shearcell_io.open_run(path) as run:
            return {n: run.series(n) for n in run.columns}, f"{run.label()} ({run.status})"
    except ValueError as e:
        raise SystemExit(str(e))


def main(argv):
    if len(argv) != 3:
        raise SystemExit(__doc__)
    path, png = argv[1], argv[2]
    s, title = read_timeseries(path)
    t = s["time"]
    if t.size == 0:
        raise SystemExit(f"{path}: the time series is empty")

    # Positive quantities for the log panel: (label, values).
    curves = [("kinetic", s["kinetic"]), ("spring", s["spring"]),
              ("drag dissipated", s["drag_dissipated"])]
    if np.any(s["gravity"] != s["gravity"][0]):
        curves.append(("gravity released", s["gravity"][0] - s["gravity"]))
    for name, label in (("work_driven", "work by driven grains"),
                        ("work_load", "work by loads"),
                        ("fluid_work", "work by the fluid")):
        if name in s and np.any(s[name] != 0.0):
            curves.append((label, s[name]))

    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(7.5, 6.5),
                                      gridspec_kw={"height_ratios": [3, 2]})
    for label, y in curves:
        y = np.where(y > 0.0, y, np.nan)  # log axis: leave out zeros and negatives
        top.plot(t, y, label=label)
    top.set_yscale("log")
    top.set_ylabel("energy $E$ (J)")
    plot_style.legend_outside(top)
    top.set_title(title, fontsize="small")

    scale = max(np.max(np.abs(s["kinetic"] + s["spring"])),
                np.max(np.abs(s["drag_dissipated"])), np.finfo(float).tiny)
    residual = s["ledger_residual"]
    bottom.plot(t, residual, color="black")
    bottom.axhline(0.0, color="grey", lw=0.5)
    bottom.set_ylabel("ledger residual (J)")
    bottom.set_xlabel("time $t$ (s)")
    bottom.set_title(f"max |residual| = {np.max(np.abs(residual)):.3g} J"
                     f" = {np.max(np.abs(residual)) / scale:.2%} of the largest"
                     " kinetic + spring or dissipated energy", fontsize="small")

    plot_style.save(fig, png)


if __name__ == "__main__":
    main(sys.argv)
