"""Read shearcell run files (notes/output-format.md) with h5py and numpy only.

    import sys; sys.path.insert(0, "scripts")   # or copy this file beside yours
    import shearcell_io

    run = shearcell_io.open_run("out/demo/run.h5")
    run.status, run.config["scene"]["cell"]["amplitude"], run.label()
    run.columns                     # time-series names in row order
    run.series("phi"), run.units["phi"]
    run.frames                      # frame names in step order: cycle_0, cycle_1, ..., final
    fr = run.frame("final")         # dict: position (N, 3) m, velocity, role, id, type, image,
                                    # radius (if written), box_lo, box_hi, periodic, step, time,
                                    # and analysis (dict of the per-grain arrays) if analysed
    run.close()                     # or: with shearcell_io.open_run(path) as run: ...

Every array is a numpy array; grains are in id order, as in the file.
"""
import tomllib

import h5py
import numpy as np

ROLES = ("free", "fixed", "driven")  # the role codes 0, 1, 2


class Run:
    def __init__(self, path):
        self.path = str(path)
        self._f = h5py.File(path, "r")
        if self._f.attrs.get("format") != "shearcell-run":
            self._f.close()
            raise ValueError(f"{path}: not a shearcell run file (no format = shearcell-run)")
        self.status = self._f.attrs["status"]
        self.config = tomllib.loads(self._f["config"].asstr()[()])
        ts = self._f["timeseries"]
        self.columns = ts.attrs["columns"].split(",") if ts.attrs["columns"] else []
        self.units = {c: ts[c].attrs["unit"] for c in self.columns}
        names = list(self._f["frames"]) if "frames" in self._f else []
        self.frames = sorted(names, key=lambda n: (self._f["frames"][n].attrs["step"], n == "final"))

    def series(self, name):
        """One time-series column (float64, one value per row)."""
        if name not in self.columns:
            raise KeyError(f"{self.path}: no time-series column {name!r} (columns: {', '.join(self.columns)})")
        return self._f["timeseries"][name][()]

    def frame(self, name):
        """A frame as a dict (see the module text)."""
        if name not in self.frames:
            raise KeyError(f"{self.path}: no frame {name!r} (frames: {', '.join(self.frames)})")
        g = self._f["frames"][name]
        out = {k: g[k][()] for k in g if isinstance(g[k], h5py.Dataset)}
        out.update({k: g.attrs[k] for k in g.attrs})
        if "analysis" in g:
            a = g["analysis"]
            out["analysis"] = {k: a[k][()] for k in a if isinstance(a[k], h5py.Dataset)}
            out["analysis"].update({k: a.attrs[k] for k in a.attrs})
        return out

    def cell(self, key, default=None):
        """A scene.cell key of the resolved config (edge, amplitude, seed, ...)."""
        return self.config.get("scene", {}).get("cell", {}).get(key, default)

    def label(self):
        """'L = 13 d, A = 0.05 rad, seed 1' for a cell run, else the scene kind and the file."""
        if self.config.get("scene", {}).get("kind") == "cell":
            return f"L = {self.cell('edge'):g} d, A = {self.cell('amplitude'):g} rad, seed {self.cell('seed')}"
        return f"{self.config.get('scene', {}).get('kind', '?')} run {self.path}"

    def close(self):
        self._f.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def open_run(path):
    return Run(path)


def bins_for(values, lo=8, hi=80):
    """Histogram bins from the number of values and their spread (Freedman-Diaconis)."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if len(v) < 2:
        return lo
    iqr = np.subtract(*np.percentile(v, [75, 25]))
    if iqr <= 0:
        return lo
    width = 2 * iqr / len(v) ** (1 / 3)
    return int(np.clip(np.ceil((v.max() - v.min()) / width), lo, hi))
