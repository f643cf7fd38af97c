"""Benchmark: OpenDRIVE -> GeoPackage with hdgis, against GDAL's XODR driver.

Converts every file of ../shared/data/xodr (beside the repository) with
:func:`hdgis.xodr.convert` -- the whole conversion, GeoPackage written, as the
reference timed the whole ``ogr2ogr -f GPKG out.gpkg MAP.xodr -oo EPSILON=0.1``
(../shared/reference/xodr/timings.tsv, measured on the same kind of 2-core
machine). Every run is a fresh subprocess, so the peak memory (the child's
``ru_maxrss``) is that of one file, and nothing is cached between runs.

Columns: ``convert s`` is the median wall time of the ``convert`` call in the
child; ``process s`` the median of the whole child (interpreter start and
imports included, closer to what a user waits for ``hdgis xodr2gpkg``);
``cpu s`` the median CPU time of the ``convert`` call (on a shared machine
the wall time includes waiting for a core; the CPU time does not);
``GDAL s`` the reference median; ``ratio`` = convert / GDAL (wall / wall).

Usage::

    .venv/bin/python bench/xodr_bench.py                 # all files, 3 runs each
    .venv/bin/python bench/xodr_bench.py --runs 5 --compat gdal --match esmini
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
DATA = SHARED / "data" / "xodr"
TIMINGS = SHARED / "reference" / "xodr" / "timings.tsv"

CHILD = r"""
import json, resource, sys, time
from hdgis.xodr import convert
options = json.loads(sys.argv[3])
start, cpu = time.perf_counter(), time.process_time()
convert(sys.argv[1], sys.argv[2], overwrite=True, **options)
wall, cpu = time.perf_counter() - start, time.process_time() - cpu
print(json.dumps({"wall": wall, "cpu": cpu}))
"""


def reference_timings(path: Path = TIMINGS) -> dict[str, float]:
    """File stem -> GDAL's median wall seconds (empty when the table is absent)."""
    if not path.exists():
        return {}
    out = {}
    for line in path.read_text().splitlines()[1:]:
        parts = line.split("\t")
        if len(parts) >= 3:
            out[parts[0]] = float(parts[2])
    return out


def run_child(source: Path, options: dict, folder: Path) -> dict:
    """One conversion in a fresh interpreter: convert wall, process wall, peak RSS (MB)."""
    target = folder / f"{source.stem}.gpkg"
    log = folder / "child.log"
    start = time.perf_counter()
    with open(log, "w+b") as sink:
        child = subprocess.Popen([sys.executable, "-c", CHILD, str(source), str(target),
                                  json.dumps(options)], cwd=REPO, stdout=sink, stderr=sink)
        _, status, usage = os.wait4(child.pid, 0)  # this child's own rusage, not all children's
        child.returncode = os.waitstatus_to_exitcode(status)
        process_wall = time.perf_counter() - start
        sink.seek(0)
        text = sink.read().decode(errors="replace")
    if child.returncode != 0:
        tail = " | ".join(line.strip() for line in text.strip().splitlines()[-2:])
        return {"error": f"exit {child.returncode}: {tail}"}
    result = json.loads(text.strip().splitlines()[-1])
    result["process"] = process_wall
    result["peak_mb"] = usage.ru_maxrss / 1024  # Linux reports KiB
    for leftover in folder.glob(f"{source.stem}.gpkg*"):
        leftover.unlink()
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3, help="runs per file (median reported)")
    parser.add_argument("--epsilon", type=float, default=0.1)
    parser.add_argument("--compat", choices=["gdal"], default=None,
                        help="convert with compat='gdal' (GDAL's sampling and quirks)")
    parser.add_argument("--engine", default="native")
    parser.add_argument("--match", default="", help="only files whose name contains this")
    parser.add_argument("--data", type=Path, default=DATA)
    arguments = parser.parse_args(argv)
    if not arguments.data.is_dir():
        print(f"{arguments.data} absent: nothing to benchmark")
        return 0
    files = sorted(p for p in arguments.data.glob("*.xodr") if arguments.match in p.name)
    gdal = reference_timings()
    options = {"epsilon": arguments.epsilon, "compat": arguments.compat, "engine": arguments.engine}
    print(f"hdgis convert vs GDAL ogr2ogr (EPSILON={arguments.epsilon}"
          f"{', compat=gdal' if arguments.compat else ''}), median of {arguments.runs} runs, "
          f"{os.cpu_count()} CPUs")
    width = max([len(p.stem) for p in files] + [24])
    header = f"{'file':<{width}} {'MB in':>6} {'convert s':>9} {'cpu s':>7} {'process s':>9} " \
             f"{'peak MB':>8} {'GDAL s':>7} {'ratio':>6}"
    print(header)
    print("-" * len(header))
    total_ours = total_cpu = total_gdal = matched_ours = 0.0
    failures = 0
    with tempfile.TemporaryDirectory(prefix="xodr_bench_") as tmp:
        folder = Path(tmp)
        for source in files:
            runs = [run_child(source, options, folder) for _ in range(max(1, arguments.runs))]
            errors = [r["error"] for r in runs if "error" in r]
            size = source.stat().st_size / 1e6
            if errors:
                failures += 1
                print(f"{source.stem:<{width}} {size:6.2f}  FAILED {errors[0][:200]}")
                continue
            ours = statistics.median(r["wall"] for r in runs)
            cpu = statistics.median(r["cpu"] for r in runs)
            process = statistics.median(r["process"] for r in runs)
            peak = max(r["peak_mb"] for r in runs)
            reference = gdal.get(source.stem)
            ratio = f"{ours / reference:6.2f}" if reference else f"{'-':>6}"
            shown = f"{reference:7.3f}" if reference else f"{'-':>7}"
            print(f"{source.stem:<{width}} {size:6.2f} {ours:9.3f} {cpu:7.3f} {process:9.3f} "
                  f"{peak:8.0f} {shown} {ratio}", flush=True)
            total_ours += ours
            total_cpu += cpu
            if reference:
                total_gdal += reference
                matched_ours += ours
    print("-" * len(header))
    ratio = f"{matched_ours / total_gdal:6.2f}" if total_gdal else f"{'-':>6}"  # same files only
    print(f"{'total (files converted)':<{width}} {'':>6} {total_ours:9.3f} {total_cpu:7.3f} "
          f"{'':>9} {'':>8} {total_gdal:7.3f} {ratio}")
    if failures:
        print(f"{failures} file(s) failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
