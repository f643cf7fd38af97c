"""Parity of the native engine (compat='gdal', eps 0.1) with GDAL's reference GPKGs, and timings.

Run: .venv/bin/python bench/xodr_parity.py [name-substring ...]
Prints per file and layer: counts (ours, reference), attributes equal, max Hausdorff
(m), worst feature, features over 0.05 m; then our wall time vs the reference median.
"""
from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path

import pyogrio

from hdgis.xodr import LAYER_ORDER, read_xodr
from hdgis.xodr.parity import compare_layer

SHARED = Path(__file__).resolve().parents[1].parent / "shared"


def main(filters):
    timings = {}
    for line in (SHARED / "reference/xodr/timings.tsv").read_text().splitlines()[1:]:
        parts = line.split("\t")
        timings[parts[0]] = float(parts[2])
    for xodr in sorted((SHARED / "data/xodr").glob("*.xodr")):
        if filters and not any(f in xodr.stem for f in filters):
            continue
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ours = read_xodr(xodr, epsilon=0.1, compat="gdal", engine="native")
        dt = time.perf_counter() - t0
        print(f"== {xodr.stem}: {dt:.2f} s (reference {timings.get(xodr.stem, float('nan')):.2f} s)")
        ref_path = SHARED / "reference/xodr" / (xodr.stem + ".gpkg")
        for name in LAYER_ORDER:
            ref = pyogrio.read_dataframe(ref_path, layer=name)
            print("   " + compare_layer(ours[name], ref, name).row())


if __name__ == "__main__":
    main(sys.argv[1:])
