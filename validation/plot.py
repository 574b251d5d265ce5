#!/usr/bin/python3
"""Draw the validation report's figures from the studies' JSON files.

    /usr/bin/python3 validation/plot.py DIR

Each DIR/NAME.json written by `shearcell validate` lists its plots as data
({file, title, xlabel, ylabel, xlog, ylog, series: [{label, x, y, style}]});
this script draws every one into DIR/file, so each figure in DIR/report.md is
the data of the run that wrote the JSON. Needs numpy and matplotlib (Debian's
python3-matplotlib: run with /usr/bin/python3).
"""
import json
import math
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent / "scripts"))
import plot_style  # noqa: E402  (scripts/plot_style.py: the project's one style)

plt = plot_style.pyplot()
# A stopped run is recorded with a sentinel this large (extreme study); it is
# no measurement, so it is not drawn.
SENTINEL = 1e11


def clean(values):
    return [v if v is not None and math.isfinite(v) and abs(v) < SENTINEL else float("nan") for v in values]


def draw(plot, out):
    fig, ax = plt.subplots(figsize=(6.0, 4.2))
    xs, ys, stopped = [], [], []
    for i, s in enumerate(plot["series"]):
        x, y = clean(s["x"]), clean(s["y"])
        stopped += [xv for xv, yv in zip(s["x"], s["y"]) if yv is not None and abs(yv) >= SENTINEL]
        style = s.get("style", "o-")
        line = "".join(c for c in style if c in "-:.") or ""
        line = "-" if line == "." else line
        ax.plot(x, y, linestyle=line or "none", marker=plot_style.MARKERS[i % len(plot_style.MARKERS)], ms=4,
                label=s["label"])
        xs += x
        ys += y
    if stopped:  # at the top of the axis, as what they are
        top = max((v for v in ys if math.isfinite(v)), default=1.0)
        ax.plot(stopped, [top] * len(stopped), "x", color="tab:red", ms=8, mew=2, label="stopped (no value)")
    if plot.get("xlog"):
        ax.set_xscale("log")
        plot_style.log_ticks(ax.xaxis, xs)
    if plot.get("ylog"):
        ax.set_yscale("log")
        plot_style.log_ticks(ax.yaxis, ys)
    ax.set_xlabel(plot["xlabel"])
    ax.set_ylabel(plot["ylabel"])
    ax.set_title(plot["title"], fontsize="small")
    if stopped or any(s["label"] for s in plot["series"]):
        plot_style.legend_outside(ax)
    fig.savefig(out / plot["file"], dpi=plot_style.DPI, bbox_inches="tight")
    plt.close(fig)


def main(argv):
    if len(argv) != 2:
        raise SystemExit(__doc__)
    out = pathlib.Path(argv[1])
    n = 0
    for path in sorted(out.glob("*.json")):
        with open(path) as f:
            study = json.load(f)
        for plot in study.get("plots", []):
            draw(plot, out)
            n += 1
    print(f"plot: {n} figures in {out}")


if __name__ == "__main__":
    main(sys.argv)
