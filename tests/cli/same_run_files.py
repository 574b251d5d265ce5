#!/usr/bin/python3
"""Compare two shearcell run files bit for bit.

    /usr/bin/python3 same_run_files.py A.h5 B.h5 [--skip /PATH]...

Every group, dataset and attribute must be in both and equal to the bit
(NaN equal to NaN), except what records how the run was made rather than what
it computed: the root attributes `created` (a timestamp), `threads`, `threads_adaptive` and
`resumed_from` (only in a resumed run: the checkpoint it started from), and
the time-series column `grain_steps_per_s` (the measured throughput), and the
objects named by --skip (two runs of different configs: --skip /config).
Exits 1 naming the first difference.
"""
import sys

import h5py
import numpy as np

SKIP_ATTRS = {"/": {"created", "threads", "threads_adaptive", "resumed_from"}}
SKIP_OBJECTS = {"/timeseries/grain_steps_per_s"}


def same(a, b):
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape or a.dtype != b.dtype:
        return False
    if a.dtype.kind == "f":
        return a.tobytes() == b.tobytes()
    return np.array_equal(a, b)


def compare(fa, fb):
    names = []
    fa.visit(names.append)
    other = []
    fb.visit(other.append)
    if sorted(names) != sorted(other):
        return f"objects differ: {sorted(set(names) ^ set(other))[:5]}"
    for name in ["/"] + ["/" + n for n in names]:
        if name in SKIP_OBJECTS:
            continue
        oa, ob = fa[name], fb[name]
        skip = SKIP_ATTRS.get(name, set())
        if set(oa.attrs) - skip != set(ob.attrs) - skip:
            return f"{name}: attributes differ"
        for k in oa.attrs:
            if k not in skip and not same(oa.attrs[k], ob.attrs[k]):
                return f"{name}: attribute {k} differs"
        if isinstance(oa, h5py.Dataset) and not same(oa[()], ob[()]):
            return f"{name}: data differ"
    return None


args = sys.argv[1:]
while "--skip" in args:
    at = args.index("--skip")
    SKIP_OBJECTS.add(args[at + 1])
    del args[at:at + 2]
sys.argv[1:] = args
with h5py.File(sys.argv[1], "r") as fa, h5py.File(sys.argv[2], "r") as fb:
    why = compare(fa, fb)
if why:
    sys.exit(f"{sys.argv[1]} vs {sys.argv[2]}: {why}")
