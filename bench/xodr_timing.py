"""Wall time of hdgis' native engine per file (default mode and compat='gdal'), vs GDAL's reference.

Run: .venv/bin/python bench/xodr_timing.py [--convert]   (best of 3 runs per cell)
With --convert the GeoPackage is written too (what the reference timings measure).
"""
from __future__ import annotations

import sys
import tempfile
import time
import warnings
from pathlib import Path

from hdgis.xodr import convert, read_xodr

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
REPEAT = 3


def main(write: bool) -> None:
    ref = {}
    for line in (SHARED / "reference/xodr/timings.tsv").read_text().splitlines()[1:]:
        parts = line.split("\t")
        ref[parts[0]] = float(parts[2])
    print(f"{'file':72s} {'default':>8s} {'compat':>8s} {'GDAL':>7s}")
    with tempfile.TemporaryDirectory() as tmp:
        for xodr in sorted((SHARED / "data/xodr").glob("*.xodr")):
            times = []
            for compat in (None, "gdal"):
                best = float("inf")
                for _ in range(REPEAT):  # best of REPEAT: the machine is shared
                    t0 = time.perf_counter()
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        if write:
                            convert(xodr, Path(tmp) / "out.gpkg", overwrite=True, compat=compat,
                                    engine="native", styles=False)
                        else:
                            read_xodr(xodr, compat=compat, engine="native")
                    best = min(best, time.perf_counter() - t0)
                times.append(best)
            print(f"{xodr.stem:72s} {times[0]:8.2f} {times[1]:8.2f} {ref.get(xodr.stem, float('nan')):7.2f}")


if __name__ == "__main__":
    main("--convert" in sys.argv)
