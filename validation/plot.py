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
import re
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent / "scripts"))
import plot_style  # noqa: E402  (scripts/plot_style.py: the project's one style)

plt = plot_style.pyplot()


def clean(values):
    return [v if v is not None and math.isfinite(v) else float("nan") for v in values]


def colour(style):
    """The colour a style names: matplotlib's cycle "C<n>" or one of "bgrcmyk"; None: the next in the cycle."""
    m = re.search(r"C\d", style)
    if m:
        return m.group(0)
    letters = [c for c in style if c in "bgrcmyk"]
    return letters[0] if letters else None


def draw(plot, out):
    fig, ax = plt.subplots(figsize=(6.0, 4.2))
    xs, ys = [], []
    marked = 0  # series drawn with a marker so far: each its own
    for s in plot["series"]:
        x, y = clean(s["x"]), clean(s["y"])
        style = s.get("style", "o-")
        line = "".join(c for c in style if c in "-:.") or ""
        line = "-" if line == "." else line
        # An error bar (no label, two points at one x) in its series' colour, without markers.
        bar = not s["label"] and len(x) == 2 and x[0] == x[1]
        kw = {"color": colour(style)} if colour(style) else {}
        if bar:
            ax.plot(x, y, linestyle=line or "-", marker="none", lw=1.0, alpha=0.7, **kw)
        else:
            ax.plot(x, y, linestyle=line or "none", marker=plot_style.MARKERS[marked % len(plot_style.MARKERS)], ms=4,
                    label=s["label"], **kw)
            marked += 1
        xs += x
        ys += y
    if plot.get("xlog"):
        ax.set_xscale("log")
        plot_style.log_ticks(ax.xaxis, xs)
    if plot.get("ylog"):
        ax.set_yscale("log")
        plot_style.log_ticks(ax.yaxis, ys)
    ax.set_xlabel(plot["xlabel"])
    ax.set_ylabel(plot["ylabel"])
    ax.set_title(plot["title"], fontsize="small")
    if any(s["label"] for s in plot["series"]):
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
