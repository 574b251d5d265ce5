"""The one plotting style of shearcell's scripts: 150 dpi, legible fonts,
legends off the data, labelled ticks on log axes. Import it before pyplot:

    import plot_style                   # scripts/ on sys.path (the scripts' own folder is)
    plt = plot_style.pyplot()
    ...
    plot_style.log_ticks(ax.xaxis, values)
    plot_style.legend_outside(ax)
    plot_style.save(fig, path)
"""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as _plt  # noqa: E402
import matplotlib.ticker as _ticker  # noqa: E402
import numpy as _np  # noqa: E402

DPI = 150
_plt.rcParams.update({"font.size": 10, "axes.labelsize": 10, "legend.fontsize": 8, "savefig.dpi": DPI,
                      "axes.grid": True, "grid.alpha": 0.3})


def pyplot():
    return _plt


def log_ticks(axis, values):
    """Labelled ticks at 1, 2, 5 x 10^k over the values' range (a log axis over
    less than a decade otherwise shows one label, or 1.2 x 10^0)."""
    v = _np.asarray(values, dtype=float)
    v = v[_np.isfinite(v) & (v > 0)]
    if len(v) == 0:
        return
    lo, hi = v.min(), v.max()
    if hi / lo < 3:  # less than half a decade: evenly spaced ticks, enough digits to tell them apart
        axis.set_major_locator(_ticker.LinearLocator(5))
        digits = max(3, int(_np.ceil(-_np.log10((hi - lo) / hi))) + 2) if hi > lo else 3
        axis.set_major_formatter(_ticker.FuncFormatter(lambda x, _: f"{x:.{digits}g}"))
        axis.set_minor_formatter(_ticker.NullFormatter())
        return
    steps = (1, 2, 5) if hi / lo < 1e3 else (1,)  # over many decades, the powers of ten alone
    ticks = [b * 10.0 ** e for e in range(int(_np.floor(_np.log10(lo))) - 1, int(_np.ceil(_np.log10(hi))) + 1)
             for b in steps if lo / 1.001 <= b * 10.0 ** e <= hi * 1.001]
    if len(ticks) < 2:
        ticks = [lo, hi]
    axis.set_major_locator(_ticker.FixedLocator(ticks))
    axis.set_major_formatter(_ticker.LogFormatterSciNotation() if steps == (1,) or hi > 1e4 or lo < 1e-3
                             else _ticker.FuncFormatter(lambda x, _: f"{x:.3g}"))
    axis.set_minor_formatter(_ticker.NullFormatter())


def integer_ticks():
    """A locator for integer axes (cycles)."""
    return _ticker.MaxNLocator(integer=True)


# Markers that tell series apart without colour.
MARKERS = ("o", "s", "^", "v", "D", "<", ">", "p", "h", "*", "X", "P")


def legend_outside(ax, **kw):
    """The legend to the right of the axes, where it covers no data."""
    return ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False, **kw)


def save(fig, path):
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    _plt.close(fig)
    print(f"plot: {path}")
