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
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def draw(plot, out):
    fig, ax = plt.subplots(figsize=(5.6, 4.0))
    for s in plot["series"]:
        x = [v if v is not None else float("nan") for v in s["x"]]
        y = [v if v is not None else float("nan") for v in s["y"]]
        ax.plot(x, y, s.get("style", "o-"), label=s["label"], ms=4)
    if plot.get("xlog"):
        ax.set_xscale("log")
    if plot.get("ylog"):
        ax.set_yscale("log")
    ax.set_xlabel(plot["xlabel"])
    ax.set_ylabel(plot["ylabel"])
    ax.set_title(plot["title"], fontsize="small")
    ax.grid(True, which="both", alpha=0.3)
    if any(s["label"] for s in plot["series"]):
        ax.legend(fontsize="x-small")
    fig.tight_layout()
    fig.savefig(out / plot["file"], dpi=90)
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
