"""How mesh layers travel, and who writes the GeoPackage: the figures behind both choices.

Run: .venv/bin/python bench/gpkg_bench.py [--only geometry|footprints|writer] [MAP.xodr ...]
(default: sample_data/town.xodr and three shared maps; best of 3 runs per timing cell)

Part 1 (geometry): invalid/empty features per layer (shapely ``is_valid``, GEOS' check that
QGIS' default "stop on invalid geometry" applies) in the default output and in GDAL's layout
(``--mesh inline``), the conversion time and file size of each; and what pyogrio makes of
the TIN Z / PolyhedralSurface Z alternative (written by Debian's ogr2ogr, where installed).
Part 1b (footprints): CPU time of the footprints alone and of the conversion in both layouts.
Part 2 (writer): hdgis' sqlite3 writer against pyogrio/GDAL on the same layers: import time,
write time, and whether the two files hold the same statements and rows.
"""
from __future__ import annotations

import shutil
import sqlite3
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared" / "data" / "xodr"
MAPS = [REPO / "sample_data" / "town.xodr"] + [SHARED / f"{m}.xodr" for m in (
    "commonroad-scenario-designer__FourWaySignal", "MarcelBruckner-OpenDRIVE__test_map_opendrive_1_6",
    "opendrive-test-files__Town03")]
REPEAT = 3


def best_once(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def best(fn) -> float:
    out = float("inf")
    for _ in range(REPEAT):  # the machine is shared: the best run is the least disturbed
        t0 = time.perf_counter()
        fn()
        out = min(out, time.perf_counter() - t0)
    return out


def validity(path: Path) -> tuple[int, int, int]:
    """(features, invalid, empty) over every feature table of a GeoPackage."""
    import pyogrio
    import shapely

    n = bad = empty = 0
    for name, _ in pyogrio.list_layers(path):
        if name == "layer_styles":
            continue
        g = np.asarray(pyogrio.read_dataframe(path, layer=name).geometry.values)
        n, bad, empty = n + len(g), bad + int((~shapely.is_valid(g)).sum()), empty + int(shapely.is_empty(g).sum())
    return n, bad, empty


def part_geometry(maps: list[Path], tmp: Path) -> None:
    from hdgis.xodr import convert

    print("map | mesh | features | invalid | empty | convert s (best of 3) | CPU s (best of 3) | MB")
    for xodr in maps:
        for mesh in ("footprint", "inline"):
            out = tmp / f"{mesh}.gpkg"
            seconds, cpu = float("inf"), float("inf")
            for _ in range(REPEAT):  # CPU time too: on a shared machine it varies less than wall time
                t0, c0 = time.perf_counter(), time.process_time()
                convert(xodr, out, overwrite=True, mesh=mesh, styles=False)
                seconds, cpu = min(seconds, time.perf_counter() - t0), min(cpu, time.process_time() - c0)
            n, bad, empty = validity(out)
            print(f"{xodr.stem[:40]} | {mesh} | {n} | {bad} | {empty} | {seconds:.2f} | {cpu:.2f} | "
                  f"{out.stat().st_size / 1e6:.2f}")
    ogr2ogr = shutil.which("ogr2ogr")
    if ogr2ogr is None:
        print("TIN Z / PolyhedralSurface Z: ogr2ogr absent, not tried")
        return
    import pyogrio

    ring = "((0 0 0,1 0 0,0 1 1,0 0 0)),((1 0 0,1 1 1,0 1 1,1 0 0))"
    for kind, nlt in (("TIN Z", "TINZ"), ("POLYHEDRALSURFACE Z", "POLYHEDRALSURFACEZ")):
        csv, gpkg = tmp / f"{nlt}.csv", tmp / f"{nlt}.gpkg"
        csv.write_text(f'WKT,id\n"{kind} ({ring})",1\n')
        done = subprocess.run([ogr2ogr, "-f", "GPKG", str(gpkg), str(csv), "-nlt", nlt], capture_output=True,
                              text=True)
        try:
            pyogrio.read_dataframe(gpkg)
            result = "read"
        except pyogrio.errors.GeometryError as error:
            result = f"pyogrio: {error}"
        print(f"{kind} via ogr2ogr ({done.stderr.strip() or 'no message'}): {result}")


def part_footprints(maps: list[Path], tmp: Path) -> None:
    """CPU seconds of the footprints alone (hdgis.xodr.footprint.footprints, every mesh layer)
    and of the whole conversion in both layouts: on a shared machine CPU time varies far
    less than wall time, and the footprints' share is what the default costs."""
    import hdgis.xodr.footprint as module
    from hdgis.xodr import convert

    spent = []
    original = module.footprints

    def timed(*args, **kwargs):
        c0 = time.process_time()
        try:
            return original(*args, **kwargs)
        finally:
            spent.append(time.process_time() - c0)

    module.footprints = timed  # build.py imports it at call time
    print("map | footprints CPU s | convert CPU s, default / inline (best of 3 each)")
    try:
        for xodr in maps:
            best_fp = {"footprint": float("inf"), "inline": float("inf")}
            best_cpu = dict(best_fp)
            for _ in range(REPEAT):
                for mesh in ("footprint", "inline"):  # interleaved: a change of load hits both
                    spent.clear()
                    c0 = time.process_time()
                    convert(xodr, tmp / "fp.gpkg", overwrite=True, mesh=mesh, styles=False)
                    best_cpu[mesh] = min(best_cpu[mesh], time.process_time() - c0)
                    best_fp[mesh] = min(best_fp[mesh], sum(spent))
            print(f"{xodr.stem[:40]} | {best_fp['footprint']:.3f} | {best_cpu['footprint']:.2f} / "
                  f"{best_cpu['inline']:.2f}")
    finally:
        module.footprints = original


def import_seconds(statement: str) -> float:
    def run():
        subprocess.run([sys.executable, "-c", statement], check=True)
    return best(run) - best(lambda: subprocess.run([sys.executable, "-c", "pass"], check=True))



def statements(path: Path) -> dict:
    """Every CREATE statement but GDAL's tile-matrix tables (GeoPackage asks for them only
    where tiles are stored: hdgis writes none)."""
    with sqlite3.connect(path) as db:
        rows = db.execute("SELECT type, name, sql FROM sqlite_master WHERE name NOT LIKE 'sqlite_%' "
                          "AND name NOT LIKE 'gpkg_tile_matrix%'").fetchall()
    return {(kind, name): " ".join((sql or "").split()) for kind, name, sql in rows}


def tile_matrix_objects(path: Path) -> int:
    with sqlite3.connect(path) as db:
        return db.execute("SELECT count(*) FROM sqlite_master WHERE name LIKE 'gpkg_tile_matrix%'").fetchone()[0]


def rows(path: Path, layers: list[str]) -> list:
    with sqlite3.connect(path) as db:
        out = [db.execute(q).fetchall() for q in (
            "PRAGMA application_id", "PRAGMA user_version", "SELECT * FROM gpkg_spatial_ref_sys ORDER BY srs_id",
            "SELECT * FROM gpkg_geometry_columns ORDER BY 1", "SELECT * FROM gpkg_extensions ORDER BY 1, 2, 3",
            "SELECT table_name, data_type, identifier, description, min_x, min_y, max_x, max_y, srs_id "
            "FROM gpkg_contents ORDER BY 1")]
        for layer in layers:
            out.append(db.execute(f'SELECT * FROM "{layer}" ORDER BY fid').fetchall())
            out.append(db.execute(f'SELECT * FROM "rtree_{layer}_geom" ORDER BY id').fetchall())
    return out


def part_writer(maps: list[Path], tmp: Path) -> None:
    from hdgis.xodr import _read_tables, _READ_DEFAULTS, _write_frames, _write_tables
    from hdgis.xodr.build import to_frame

    print(f"import: pyogrio (+geopandas, pandas) {import_seconds('import pyogrio, geopandas'):.2f} s, "
          f"the own writer's sqlite3 + numpy {import_seconds('import sqlite3, numpy'):.2f} s (best of 3)")
    print("map | own writer s | to_frame + pyogrio s (best of 3, interleaved) | statements equal | rows equal")
    for xodr in maps:
        tables = _read_tables(xodr, **_READ_DEFAULTS)
        own, gdal = tmp / "own.gpkg", tmp / "gdal.gpkg"

        def write_own():
            own.unlink(missing_ok=True)
            _write_tables(own, tables, False)

        def write_gdal():
            gdal.unlink(missing_ok=True)
            _write_frames(gdal, {name: to_frame(t) for name, t in tables.items()}, False)

        t_own = t_gdal = float("inf")
        for _ in range(REPEAT):  # interleaved, so that a change of load hits both alike
            t_own, t_gdal = min(t_own, best_once(write_own)), min(t_gdal, best_once(write_gdal))
        same = statements(own) == statements(gdal)
        print(f"{xodr.stem[:40]} | {t_own:.3f} | {t_gdal:.3f} | {same} ({len(statements(own))}; GDAL adds "
              f"{tile_matrix_objects(gdal)} tile-matrix objects) | {rows(own, list(tables)) == rows(gdal, list(tables))}")


def main(argv: list[str]) -> None:
    only = None
    if argv[:1] == ["--only"]:
        only, argv = argv[1], argv[2:]
    maps = [Path(a) for a in argv] or [m for m in MAPS if m.is_file()]
    warnings.simplefilter("ignore")
    with tempfile.TemporaryDirectory() as tmp:
        if only in (None, "geometry"):
            part_geometry(maps, Path(tmp))
        if only in (None, "footprints"):
            part_footprints(maps, Path(tmp))
        if only in (None, "writer"):
            part_writer(maps, Path(tmp))


if __name__ == "__main__":
    main(sys.argv[1:])
