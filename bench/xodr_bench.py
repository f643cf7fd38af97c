"""Benchmark: ``hdgis xodr2gpkg`` against GDAL's XODR driver, whole processes.

Times what a user runs, the way ../shared/reference/xodr/timings.tsv timed
GDAL: the whole process, interpreter start, imports and the GeoPackage written,

    hdgis xodr2gpkg MAP.xodr -o OUT.gpkg --epsilon 0.1 --overwrite
    ogr2ogr -f GPKG OUT.gpkg MAP.xodr -oo EPSILON=0.1

for every file of ../shared/data/xodr. GDAL is timed live, in the same way and
interleaved run by run, where an ``ogr2ogr`` with the XODR driver is installed;
otherwise its stored medians (measured on the same kind of 2-core machine) are
used and the header says so. hdgis runs as ``python -c "...cli()"`` in this
checkout, exactly what the ``hdgis`` entry point does.

Columns: ``median s`` / ``best s`` of the whole process; ``cpu s`` its median
user + system CPU (on a shared machine the wall time includes waiting for a
core; the CPU time does not); ``peak MB`` its max RSS; ``GDAL s`` GDAL's median;
``ratio`` = median / GDAL median. Goals (issue 17): ratio <= 1.0 on every file,
<= 0.6 in total. The load average is printed before and after.

Usage::

    .venv/bin/python bench/xodr_bench.py                 # all files, 3 runs each
    .venv/bin/python bench/xodr_bench.py --runs 5 --compat gdal --match esmini
    .venv/bin/python bench/xodr_bench.py --checkout ../main    # another checkout's hdgis
"""

from __future__ import annotations

import argparse
import os
import shutil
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

HDGIS = "import sys; from hdgis.cli.main import cli; sys.exit(cli())"
PER_FILE_GOAL, TOTAL_GOAL = 1.0, 0.6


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


def gdal_live() -> bool:
    """Whether an ``ogr2ogr`` with the XODR driver is on PATH."""
    if shutil.which("ogrinfo") is None or shutil.which("ogr2ogr") is None:
        return False
    listed = subprocess.run(["ogrinfo", "--formats"], capture_output=True, text=True).stdout
    return any(line.strip().startswith("XODR") for line in listed.splitlines())


def timed_process(command: list[str], target: Path, checkout: Path = REPO) -> dict:
    """One whole process: wall, CPU (user + system) and peak RSS (MB) of that child alone."""
    start = time.perf_counter()
    with tempfile.TemporaryFile() as sink:
        child = subprocess.Popen(command, cwd=checkout, env={**os.environ, "PYTHONPATH": str(checkout)},
                                 stdout=sink, stderr=sink)
        _, status, usage = os.wait4(child.pid, 0)  # this child's own rusage, not all children's
        wall = time.perf_counter() - start
        code = os.waitstatus_to_exitcode(status)
        sink.seek(0)
        text = sink.read().decode(errors="replace")
    for leftover in target.parent.glob(f"{target.name}*"):
        leftover.unlink()
    if code != 0:
        tail = " | ".join(line.strip() for line in text.strip().splitlines()[-2:])
        return {"error": f"exit {code}: {tail}"}
    return {"wall": wall, "cpu": usage.ru_utime + usage.ru_stime, "peak_mb": usage.ru_maxrss / 1024}


def hdgis_command(source: Path, target: Path, arguments: argparse.Namespace) -> list[str]:
    command = [sys.executable, "-c", HDGIS, "xodr2gpkg", str(source), "-o", str(target),
               "--epsilon", str(arguments.epsilon), "--engine", arguments.engine, "--overwrite"]
    return command + (["--compat", arguments.compat] if arguments.compat else [])


def gdal_command(source: Path, target: Path, arguments: argparse.Namespace) -> list[str]:
    return ["ogr2ogr", "-f", "GPKG", str(target), str(source), "-oo", f"EPSILON={arguments.epsilon}"]


def _load() -> str:
    return "load average " + " ".join(f"{v:.2f}" for v in os.getloadavg())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3, help="runs per file (median reported)")
    parser.add_argument("--epsilon", type=float, default=0.1)
    parser.add_argument("--compat", choices=["gdal"], default=None,
                        help="convert with compat='gdal' (GDAL's sampling and quirks)")
    parser.add_argument("--engine", default="native")
    parser.add_argument("--match", default="", help="only files whose name contains this")
    parser.add_argument("--data", type=Path, default=DATA)
    parser.add_argument("--checkout", type=Path, default=REPO,
                        help="the hdgis checkout to time (default this one; another for a before/after pair)")
    arguments = parser.parse_args(argv)
    if not arguments.data.is_dir():
        print(f"{arguments.data} absent: nothing to benchmark")
        return 0
    files = sorted(p for p in arguments.data.glob("*.xodr") if arguments.match in p.name)
    live = gdal_live()
    stored = {} if live else reference_timings()
    runs = max(1, arguments.runs)
    print(f"hdgis xodr2gpkg vs GDAL ogr2ogr, whole processes (EPSILON={arguments.epsilon}"
          f"{', compat=gdal' if arguments.compat else ''}), {runs} runs each, {os.cpu_count()} CPUs, "
          f"{_load()}")
    print(f"hdgis: {arguments.checkout.resolve()}")
    print("GDAL: timed live, interleaved with hdgis" if live else
          f"GDAL: no ogr2ogr with the XODR driver here; stored medians from {TIMINGS}")
    width = max([len(p.stem) for p in files] + [24])
    header = f"{'file':<{width}} {'MB in':>6} {'median s':>8} {'best s':>7} {'cpu s':>6} " \
             f"{'peak MB':>7} {'GDAL s':>7} {'ratio':>6}"
    print(header)
    print("-" * len(header))
    total_ours = total_cpu = total_gdal = matched_ours = 0.0
    failures, worst = 0, 0.0
    with tempfile.TemporaryDirectory(prefix="xodr_bench_") as tmp:
        folder = Path(tmp)
        for source in files:
            target = folder / f"{source.stem}.gpkg"
            ours, theirs = [], []
            for _ in range(runs):
                ours.append(timed_process(hdgis_command(source, target, arguments), target, arguments.checkout))
                if live:
                    theirs.append(timed_process(gdal_command(source, target, arguments), target))
            errors = [r["error"] for r in ours if "error" in r]
            size = source.stat().st_size / 1e6
            if errors:
                failures += 1
                print(f"{source.stem:<{width}} {size:6.2f}  FAILED {errors[0][:200]}")
                continue
            median = statistics.median(r["wall"] for r in ours)
            best = min(r["wall"] for r in ours)
            cpu = statistics.median(r["cpu"] for r in ours)
            peak = max(r["peak_mb"] for r in ours)
            good = [r["wall"] for r in theirs if "error" not in r]
            reference = statistics.median(good) if good else stored.get(source.stem)
            ratio = f"{median / reference:6.2f}" if reference else f"{'-':>6}"
            shown = f"{reference:7.3f}" if reference else f"{'-':>7}"
            print(f"{source.stem:<{width}} {size:6.2f} {median:8.3f} {best:7.3f} {cpu:6.3f} "
                  f"{peak:7.0f} {shown} {ratio}", flush=True)
            total_ours += median
            total_cpu += cpu
            if reference:
                total_gdal += reference
                matched_ours += median
                worst = max(worst, median / reference)
    print("-" * len(header))
    ratio = f"{matched_ours / total_gdal:6.2f}" if total_gdal else f"{'-':>6}"  # same files only
    print(f"{'total (files converted)':<{width}} {'':>6} {total_ours:8.3f} {'':>7} {total_cpu:6.2f} "
          f"{'':>7} {total_gdal:7.3f} {ratio}")
    if total_gdal:
        total = matched_ours / total_gdal
        print(f"goals: every file <= {PER_FILE_GOAL:.1f} x GDAL: worst {worst:.2f} x "
              f"({'met' if worst <= PER_FILE_GOAL else 'MISSED'}); total <= {TOTAL_GOAL:.1f} x: {total:.2f} x "
              f"({'met' if total <= TOTAL_GOAL else 'MISSED'}); {_load()}")
    if failures:
        print(f"{failures} file(s) failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
