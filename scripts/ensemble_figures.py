#!/usr/bin/python3
"""The paper's figures from a shearcell ensemble (notes/ensembles.md).

    /usr/bin/python3 scripts/ensemble_figures.py DIR [--cycles C ...] [--out FIGDIR]

DIR is an ensemble directory (`shearcell ensemble FILE --out DIR`): its
manifest.toml and one run directory per member. Members are grouped by
(L, A), read from each member's config.toml; the seeds of a group are its
ensemble. Writes to FIGDIR (default DIR/figures), at 150 dpi:

  phi_cycles.png       Fig. 1c: Voronoi phi against cycle (log axis), mean and
                       one standard deviation over the seeds per (L, A), the
                       onset marked on each curve;
  pdf_phi_local.png    Fig. 2: PDFs of phi_local at the chosen cycles, pooled
  pdf_q6.png           Fig. 3: over the seeds, with Gaussian fits (the pooled
                       mean and standard deviation);
  crystalline_phi.png  Fig. 4: crystalline fraction against phi per (L, A),
                       the onset marked;
  onset.md, onset.json the onset per member and phi_onset per (L, A) with its
                       spread over the seeds.

The onset (notes/analysis.md, "Onset of crystallization") is computed from
each member's per-cycle series, not by eye: with n(c) the largest
crystallite's share of the free grains and b its median over the first tenth
of the cycles (at least the first two rows), the growth is the first cycle at
which n >= max(0.10, 5 b); the onset is the last cycle before it with
n <= max(0.01, 2 b), and phi_onset the Voronoi phi of that cycle. A member
whose n never reaches the growth level has no onset ("not reached").
Members that did not end "done" are left out and listed.
"""
import argparse
import json
import math
import pathlib
import sys
import tomllib

import h5py
import numpy as np
import plot_style
from shearcell_io import bins_for

plt = plot_style.pyplot()

GROW, GROW_BASE, LOW, LOW_BASE = 0.10, 5.0, 0.01, 2.0


def onset(cycles, phi, n):
    """(onset cycle, phi_onset) or None; see the module text."""
    k = max(2, len(n) // 10)
    b = float(np.median(n[:k]))
    grown = np.nonzero(n >= max(GROW, GROW_BASE * b))[0]
    if len(grown) == 0:
        return None
    g = grown[0]
    low = np.nonzero(n[:g] <= max(LOW, LOW_BASE * b))[0]
    i = low[-1] if len(low) else 0
    return int(cycles[i]), float(phi[i])


def read_member(d):
    cfg = tomllib.loads((d / "config.toml").read_text())
    cell = cfg["scene"]["cell"]
    with h5py.File(d / "run.h5", "r") as f:
        ts = f["timeseries"]
        cyc = ts["cycle"][()]
        # One row per cycle end: the last row of each cycle number.
        keep = np.r_[cyc[1:] != cyc[:-1], True]
        s = {k: ts[k][()][keep] for k in ("cycle", "phi", "crystalline_fraction", "largest_crystallite", "free_inside")}
        frames = {}
        for name, g in f["frames"].items():
            if name.startswith("cycle_") and "analysis" in g:
                a = g["analysis"]
                q6 = a["q6"][()]
                frames[int(name[6:])] = (a["phi_local"][()], q6[np.isfinite(q6)])
    s["share"] = s["largest_crystallite"] / np.maximum(s["free_inside"], 1)
    return {"L": float(cell["edge"]), "A": float(cell["amplitude"]), "seed": int(cell["seed"]), "series": s,
            "frames": frames, "name": d.name}


def label(L, A, seeds):
    return f"L = {L:g} d, A = {A:g} rad (seeds {', '.join(str(s) for s in sorted(seeds))})"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dir", type=pathlib.Path)
    ap.add_argument("--cycles", type=int, nargs="*", help="cycles of the PDFs (default: first, middle and last frame)")
    ap.add_argument("--out", type=pathlib.Path)
    args = ap.parse_args()
    manifest = tomllib.loads((args.dir / "manifest.toml").read_text())
    out = args.out or args.dir / "figures"
    out.mkdir(parents=True, exist_ok=True)
    members, skipped = [], []
    for m in manifest["member"]:
        if m["status"] == "done":
            members.append(read_member(args.dir / m["name"]))
        else:
            skipped.append(f"{m['name']} ({m['status']}{': ' + m['message'] if m['message'] else ''})")
    if not members:
        sys.exit(f"{args.dir}: no member is done")
    groups = {}
    for m in members:
        groups.setdefault((m["L"], m["A"]), []).append(m)
    keys = sorted(groups)
    colors = {k: plt.cm.viridis(i / max(1, len(keys) - 1)) for i, k in enumerate(keys)}

    # Onsets.
    rows, per_member = [], []
    for k in keys:
        found = []
        for m in groups[k]:
            s = m["series"]
            o = onset(s["cycle"], s["phi"], s["share"])
            per_member.append({"member": m["name"], "L": k[0], "A": k[1], "seed": m["seed"],
                               "onset_cycle": o[0] if o else None, "phi_onset": o[1] if o else None})
            if o:
                found.append(o)
        ph = [o[1] for o in found]
        rows.append({"L": k[0], "A": k[1], "seeds": sorted(m["seed"] for m in groups[k]), "reached": len(found),
                     "phi_onset_mean": float(np.mean(ph)) if ph else None,
                     "phi_onset_sd": float(np.std(ph, ddof=1)) if len(ph) > 1 else None,
                     "onset_cycle_mean": float(np.mean([o[0] for o in found])) if found else None})
    md = ["| L (d) | A (rad) | seeds | onset reached | phi_onset (mean +- sd over seeds) | onset cycle (mean) |",
          "|---|---|---|---|---|---|"]
    for r in rows:
        phi = "-" if r["phi_onset_mean"] is None else f"{r['phi_onset_mean']:.4f}" + (
            f" +- {r['phi_onset_sd']:.4f}" if r["phi_onset_sd"] is not None else " (one seed)")
        cyc = "-" if r["onset_cycle_mean"] is None else f"{r['onset_cycle_mean']:.1f}"
        md.append(f"| {r['L']:g} | {r['A']:g} | {', '.join(map(str, r['seeds']))} | {r['reached']} of {len(r['seeds'])} "
                  f"| {phi} | {cyc} |")
    text = "\n".join(md) + "\n"
    if skipped:
        text += "\nLeft out (not done): " + "; ".join(skipped) + "\n"
    (out / "onset.md").write_text(text)
    (out / "onset.json").write_text(json.dumps({"groups": rows, "members": per_member}, indent=1) + "\n")
    onsets = {(r["L"], r["A"]): r for r in rows}

    def mean_band(k, col):
        cyc = min((m["series"]["cycle"] for m in groups[k]), key=len)
        y = np.array([m["series"][col][:len(cyc)] for m in groups[k]])
        return cyc, y.mean(0), (y.std(0, ddof=1) if len(y) > 1 else np.zeros(len(cyc)))

    # Fig. 1c.
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for k in keys:
        cyc, mu, sd = mean_band(k, "phi")
        sel = cyc >= 1
        seeds = [m["seed"] for m in groups[k]]
        o = onsets[k]
        tag = (f"; onset in {o['reached']} of {len(seeds)}, " + r"$\phi_{\rm onset}$" + f" = {o['phi_onset_mean']:.4f}"
               if o["reached"] else "; onset not reached")
        ax.plot(cyc[sel], mu[sel], "-", color=colors[k], label=label(*k, seeds) + tag)
        ax.fill_between(cyc[sel], (mu - sd)[sel], (mu + sd)[sel], color=colors[k], alpha=0.25, lw=0)
        if o["onset_cycle_mean"] is not None and o["onset_cycle_mean"] >= 1:
            ax.plot([o["onset_cycle_mean"]], [o["phi_onset_mean"]], "v", color=colors[k], ms=8, mec="k")
    ax.set_xscale("log")
    plot_style.log_ticks(ax.xaxis, np.concatenate([m["series"]["cycle"] for m in members]))
    ax.set_xlabel("cycle $n$")
    ax.set_ylabel(r"Voronoi volume fraction $\phi$")
    ax.set_title(r"$\phi$ against cycle: mean $\pm$ 1 sd over seeds; $\blacktriangledown$ onset")
    plot_style.legend_outside(ax)
    plot_style.save(fig, out / "phi_cycles.png")

    # Figs. 2 and 3.
    frame_cycles = sorted(set.intersection(*(set(m["frames"]) for m in members)))
    chosen = args.cycles or sorted({frame_cycles[0], frame_cycles[len(frame_cycles) // 2], frame_cycles[-1]})
    for q, idx, sym, fname in (("phi_local", 0, r"$\phi_{\rm local}$", "pdf_phi_local"),
                               ("q6", 1, r"$q_6$", "pdf_q6")):
        fig, axes = plt.subplots(1, len(chosen), figsize=(4.0 * len(chosen), 3.6), squeeze=False, sharey=True)
        for ax, c in zip(axes[0], chosen):
            for k in keys:
                have = [m for m in groups[k] if c in m["frames"]]
                if not have:
                    continue
                v = np.concatenate([m["frames"][c][idx] for m in have])
                dens, edges = np.histogram(v, bins=bins_for(v), density=True)
                mid = 0.5 * (edges[1:] + edges[:-1])
                ax.plot(mid, dens, "o", ms=3, color=colors[k], label=label(*k, [m["seed"] for m in have]))
                mu, sd = v.mean(), v.std(ddof=1)
                x = np.linspace(edges[0], edges[-1], 200)
                ax.plot(x, np.exp(-0.5 * ((x - mu) / sd) ** 2) / (sd * math.sqrt(2 * math.pi)), "--", color=colors[k],
                        lw=1)
            ax.set_title(f"cycle {c}")
            ax.set_xlabel(sym)
        axes[0][0].set_ylabel(f"PDF of {sym}")
        plot_style.legend_outside(axes[0][-1], title="points: histogram; dashed: Gaussian fit")
        plot_style.save(fig, out / f"{fname}.png")

    # Fig. 4.
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for k in keys:
        cyc, phi, _ = mean_band(k, "phi")
        _, cf, _ = mean_band(k, "crystalline_fraction")
        o = onsets[k]
        tag = f"; onset in {o['reached']} of {len(groups[k])}" if o["reached"] else "; onset not reached"
        ax.plot(phi, cf, "o-", ms=3, color=colors[k], label=label(*k, [m["seed"] for m in groups[k]]) + tag)
        if o["phi_onset_mean"] is not None:
            ax.axvline(o["phi_onset_mean"], color=colors[k], ls=":", lw=1)
    ax.set_xlabel(r"Voronoi volume fraction $\phi$ (mean over seeds)")
    ax.set_ylabel("crystalline fraction (mean over seeds)")
    ax.set_title(r"crystalline fraction against $\phi$; dotted: $\phi_{\rm onset}$")
    plot_style.legend_outside(ax)
    plot_style.save(fig, out / "crystalline_phi.png")
    print(f"ensemble_figures: {len(members)} members in {len(keys)} groups; figures and onset table in {out}")
    print(text, end="")


if __name__ == "__main__":
    main()
