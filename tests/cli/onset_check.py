#!/usr/bin/python3
"""The onset of crystallization (notes/analysis.md) on series whose answer is known.

    /usr/bin/python3 onset_check.py SOURCE_DIR

scripts/ensemble_figures.py's onset() on synthetic per-cycle series: a
background of small crystallites (1 % of the free grains, with noise) and a
logistic rise of the largest crystallite centred at cycle 60 with a width of
4 cycles; the onset must be the last cycle before the rise leaves the
background (2 % here) and phi_onset that cycle's phi. A series that never
grows has none, and one whose background is already high (5 %) is judged
against five times it.
"""
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(sys.argv[1]) / "scripts"))
from ensemble_figures import onset  # noqa: E402

rng = np.random.default_rng(1)
cycles = np.arange(0, 200)
phi = 0.640 + 1e-4 * cycles
rise = 1 / (1 + np.exp(-(cycles - 60) / 4.0))
n = 0.01 + 0.002 * rng.standard_normal(len(cycles)).clip(-2, 2) + 0.9 * rise
got = onset(cycles, phi, n)
# The background is 0.01 (median b ~ 0.01): the growth level max(0.10, 5 b) is
# first passed near cycle 51, and the last cycle before it at or below
# max(0.01, 2 b) ~ 0.02 is where 0.9 rise(c) ~ 0.01: c ~ 60 - 4 ln 89 ~ 42.
assert got is not None, "no onset found in a series that crystallizes"
c_on, phi_on = got
assert 38 <= c_on <= 46, f"onset at cycle {c_on}, expected 42 +- 4"
assert phi_on == phi[c_on], "phi_onset is not the onset cycle's phi"
flat = 0.01 + 0.002 * rng.standard_normal(len(cycles)).clip(-2, 2)
assert onset(cycles, phi, flat) is None, "an onset found in a series that never grows"
high = 0.05 + 0.2 * (cycles > 120)  # background 5 %: growth at 0.25 (5 b), not at 0.10
assert onset(cycles, phi, high) == (120, phi[120]), f"onset {onset(cycles, phi, high)}, expected cycle 120"
print(f"onset_check: onset at cycle {c_on} (expected 42 +- 4), none without growth, background-scaled levels")
