"""hdgis' own GeoPackage writer against GDAL's: the validator, and a copy GDAL writes.

Debian's validate_gpkg.py (GDAL 3.6) predates GeoPackage 1.4's R-tree trigger layout: it
asks for the ``_update1`` and ``_update3`` triggers that 1.4 replaced by ``_update6`` and
``_update7`` (GDAL 3.13's own reference file fails it the same way), so those two are
checked another way: each layer has the 1.4 set, and every table, index and trigger is the
one GDAL itself (pyogrio's) writes, statement for statement, with the same rows.
"""

from __future__ import annotations

import re
import sqlite3
import struct
import subprocess

import numpy as np
import pyogrio
import pytest
import shapely
from click.testing import CliRunner

from hdgis.cli.main import cli
from test_qgis import SYSTEM_PYTHON, VALIDATOR, qgis_env

from conftest import IN_CI, SAMPLE_DATA

#: GeoPackage 1.4's R-tree triggers (the validator knows 1.3's, with _update1 and _update3).
RTREE_TRIGGERS_14 = ("insert", "update2", "update4", "update5", "update6", "update7", "delete")


@pytest.fixture(scope="module")
def town_gpkg(tmp_path_factory):
    out = tmp_path_factory.mktemp("gpkg") / "town.gpkg"
    result = CliRunner().invoke(cli, ["xodr2gpkg", str(SAMPLE_DATA / "town.xodr"), "-o", str(out)])
    assert result.exit_code == 0, result.output
    return out


def _objects(path) -> dict[tuple[str, str], str]:
    with sqlite3.connect(path) as db:
        rows = db.execute("SELECT type, name, sql FROM sqlite_master WHERE name NOT LIKE 'sqlite_%' "
                          "AND tbl_name NOT IN ('layer_styles') AND name NOT LIKE 'gpkg_tile_matrix%' "
                          "AND name NOT LIKE '%feature_count_layer_styles'").fetchall()
    return {(kind, name): re.sub(r"\s+", " ", sql or "").strip() for kind, name, sql in rows}


def test_debians_validator_finds_only_the_triggers_geopackage_14_replaced(town_gpkg):
    if not VALIDATOR.is_file():
        if IN_CI:
            pytest.fail(f"CI=true: {VALIDATOR} is absent (Debian's python3-gdal, installed with QGIS)")
        pytest.skip(f"{VALIDATOR} is absent")
    done = subprocess.run([SYSTEM_PYTHON, str(VALIDATOR), "-k", str(town_gpkg)], capture_output=True,
                          text=True, env=qgis_env(), timeout=300)
    failures = [line for line in done.stdout.splitlines() if line.startswith("Req")]
    layers = [name for name, _ in pyogrio.list_layers(town_gpkg) if name != "layer_styles"]
    expected = sorted(f"Req 75: rtree_{layer}_geom_update{n} trigger missing" for layer in layers for n in (1, 3))
    assert sorted(failures) == expected, done.stdout[-3000:] + done.stderr[-2000:]
    triggers = {name for kind, name in _objects(town_gpkg) if kind == "trigger"}
    for layer in layers:
        assert {f"rtree_{layer}_geom_{t}" for t in RTREE_TRIGGERS_14} <= triggers, layer


def test_tables_triggers_and_rows_are_what_gdal_writes(town_gpkg, tmp_path):
    copy = tmp_path / "gdal.gpkg"
    layers = [name for name, _ in pyogrio.list_layers(town_gpkg) if name != "layer_styles"]
    for i, layer in enumerate(layers):
        pyogrio.write_dataframe(pyogrio.read_dataframe(town_gpkg, layer=layer), copy, layer=layer, append=i > 0)
    ours, gdal = _objects(town_gpkg), _objects(copy)
    assert ours == gdal and len(ours) > 50  # every CREATE TABLE / INDEX / TRIGGER statement
    with sqlite3.connect(town_gpkg) as a, sqlite3.connect(copy) as b:
        for query in ("PRAGMA application_id", "PRAGMA user_version",
                      "SELECT * FROM gpkg_spatial_ref_sys ORDER BY srs_id",
                      "SELECT * FROM gpkg_geometry_columns ORDER BY table_name",
                      "SELECT * FROM gpkg_extensions WHERE table_name != 'layer_styles' ORDER BY 1, 2, 3",
                      # everything but last_change, the time of writing
                      "SELECT table_name, data_type, identifier, description, min_x, min_y, max_x, max_y, "
                      "srs_id FROM gpkg_contents WHERE table_name != 'layer_styles' ORDER BY table_name",
                      *(f'SELECT * FROM "{layer}" ORDER BY fid' for layer in layers),
                      *(f'SELECT * FROM "rtree_{layer}_geom" ORDER BY id' for layer in layers)):
            assert a.execute(query).fetchall() == b.execute(query).fetchall(), query


#: Envelope indicator (flags bits 1-3) -> envelope length in doubles (GeoPackage 1.4, 2.1.3.1.1).
_ENVELOPE_DOUBLES = {0: 0, 1: 4, 2: 6, 3: 6, 4: 8}


def test_every_geometry_blob_has_a_conforming_header_and_its_own_envelope(town_gpkg):
    """Checked without GDAL: magic, version 0, the column's srs_id, the empty flag, and an
    XYZ envelope that is the min/max of the geometry's own coordinates (points: none)."""
    with sqlite3.connect(town_gpkg) as db:
        columns = db.execute("SELECT table_name, geometry_type_name, srs_id, z, m FROM gpkg_geometry_columns").fetchall()
        assert len(columns) == 10
        for table, kind, srs_id, has_z, has_m in columns:
            assert (has_z, has_m) == (1, 0), table
            blobs = [blob for (blob,) in db.execute(f'SELECT geom FROM "{table}" ORDER BY fid')]
            assert blobs, table
            for blob in blobs:
                magic, version, flags, srs = struct.unpack_from("<2sBBi", blob)
                assert (magic, version, srs, flags & 0x21) == (b"GP", 0, srs_id, 0x01), table  # LE, standard
                doubles = _ENVELOPE_DOUBLES[(flags >> 1) & 7]
                geometry = shapely.from_wkb(blob[8 + 8 * doubles:])
                assert geometry.geom_type.upper() == kind and geometry.has_z, table
                if flags & 0x10:
                    assert geometry.is_empty, table
                    continue
                assert doubles == 6, table  # GDAL's choice for Z geometries: the XYZ envelope
                xyz = shapely.get_coordinates(geometry, include_z=True)
                expected = np.column_stack([xyz.min(axis=0), xyz.max(axis=0)]).ravel()  # minx maxx miny ...
                assert np.array_equal(struct.unpack_from("<6d", blob, 8), expected), table
