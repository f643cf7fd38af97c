"""Native executor vs real PDAL 2.10.2: closeness and wall time of each reference pipeline.

Runs ../shared/reference/pdal/{decimate,icp,join}.json through
``hdgis.pdal.run_pipeline(engine="native")`` (inputs from that folder, outputs
to a temporary folder), each a fresh subprocess timed around the whole
pipeline (imports excluded, like the reference's ``pdal pipeline`` wall time
which includes PDAL's start-up), and compares with PDAL's outputs.

Usage::

    .venv/bin/python bench/pdal_reference.py [--runs 3] [--pipelines icp]

``cpu s`` is the median CPU time of the pipeline (all threads): on a shared machine
the wall time includes waiting for a core, the CPU time does not.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

REF = Path(__file__).resolve().parents[1].parent / "shared" / "reference" / "pdal"

CHILD = r"""
import json, sys, time
from hdgis.pdal import run_pipeline
ref, name, out = sys.argv[1], sys.argv[2], sys.argv[3]
overrides = {
    "decimate": {"readers.las.filename": f"{ref}/scene_fixed.las", "writers.las.filename": out},
    "icp": {"stage.fixed.filename": f"{ref}/scene_fixed.las", "stage.moving.filename": f"{ref}/scene_moving.las",
            "writers.las.filename": out},
    "join": {"readers.las.filename": f"{ref}/scene_fixed.las",
             "filters.neighborclassifier.candidate": f"{ref}/scene_candidates.las", "writers.las.filename": out},
}[name]
start, cpu = time.perf_counter(), time.process_time()
result = run_pipeline(f"{ref}/{name}.json", overrides, engine="native", overwrite=True)
wall, cpu = time.perf_counter() - start, time.process_time() - cpu
print(json.dumps({"wall": wall, "cpu": cpu, "metadata": result.metadata}, default=str))
"""


def _run(name: str, out: Path) -> dict:
    done = subprocess.run([sys.executable, "-c", CHILD, str(REF), name, str(out)],
                          capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    import laspy
    import numpy as np

    from hdgis.pdal import parse_matrix

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--pipelines", default="decimate,icp,join", help="comma-separated subset")
    args = parser.parse_args()
    reference = {line.split("\t")[0]: float(line.split("\t")[1])
                 for line in (REF / "timings.tsv").read_text().splitlines()[1:] if line.strip()}
    with tempfile.TemporaryDirectory() as tmp:
        rows = []
        wanted = args.pipelines.split(",")
        for name, pdal_out in (("decimate", "decimated.las"), ("icp", "moved.las"), ("join", "joined.las")):
            if name not in wanted:
                continue
            out = Path(tmp) / f"{name}.las"
            runs = [_run(name, out) for _ in range(args.runs)]
            wall = statistics.median(r["wall"] for r in runs)
            cpu = statistics.median(r["cpu"] for r in runs)
            ours, pdal = laspy.read(out), laspy.read(REF / pdal_out)
            a = np.column_stack([ours.X, ours.Y, ours.Z])
            b = np.column_stack([pdal.X, pdal.Y, pdal.Z])
            same_points = a.shape == b.shape and bool(np.all(a == b))
            detail = f"points {len(a)} vs PDAL {len(b)}, identical coordinates and order: {same_points}"
            if name == "icp":
                mine = runs[-1]["metadata"]["filters.icp"]
                theirs = json.loads((REF / "icp.metadata.json").read_text())["stages"]["filters.icp"]
                c, r = parse_matrix(mine["composed"]), parse_matrix(theirs["composed"])
                rel = c[:3, :3].T @ r[:3, :3]
                angle = np.degrees(np.arccos(np.clip((np.trace(rel) - 1) / 2, -1, 1)))
                moving = laspy.read(REF / "scene_moving.las")
                xyz = np.column_stack([moving.x, moving.y, moving.z])
                shift = np.abs((xyz @ c[:3, :3].T + c[:3, 3]) - (xyz @ r[:3, :3].T + r[:3, 3])).max()
                detail += (f"; composed: rotation {angle:.2e} deg apart, max |R diff| "
                           f"{np.abs(c[:3, :3] - r[:3, :3]).max():.1e}, translation column "
                           f"{np.abs(c[:3, 3] - r[:3, 3]).max():.1e} m apart, moving points moved "
                           f"{shift:.1e} m apart; fitness {mine['fitness']:.10g} vs {theirs['fitness']}")
            if name == "join":
                mismatch = int((np.asarray(ours.classification) != np.asarray(pdal.classification)).sum())
                detail += f"; labels differing: {mismatch} of {len(b)}"
            rows.append((name, wall, cpu, reference.get(name, float("nan")), detail))
    load = " ".join(f"{v:.2f}" for v in os.getloadavg())
    print(f"{'pipeline':10s} {'native s':>9s} {'cpu s':>6s} {'PDAL s':>8s} {'ratio':>6s}  (load average {load})")
    for name, wall, cpu, ref_wall, detail in rows:
        print(f"{name:10s} {wall:9.2f} {cpu:6.2f} {ref_wall:8.2f} {wall / ref_wall:6.2f}  {detail}")


if __name__ == "__main__":
    main()
