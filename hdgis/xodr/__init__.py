"""OpenDRIVE (.xodr) -> the six OGC layers of GDAL's XODR driver.

Contract: ../shared/specs/xodr-layers.md (layer names, order, fields, types).

Two engines produce the layers: ``"native"`` (this package: numpy + lxml, following
libOpenDRIVE's algorithms, the default) and ``"gdal"`` (GDAL's own XODR driver, where a
GDAL built with it is importable), used only when asked for: it can only give GDAL's
own output, so it needs ``compat="gdal"``. ``"auto"`` is the native engine (kept for old
scripts; it once switched to GDAL where GDAL was installed, changing the output).

The native engine has two modes:

* default: what a user should get — header ``<offset>`` applied, every geometry
  sampled to the chord tolerance ``epsilon``, "broken" marks without ``<line>``
  dashed (:data:`hdgis.xodr.marks.DEFAULT_BROKEN_PATTERN`, 3 m dash / 9 m gap),
  lateral ``<shape>`` applied, all signals kept;
* ``compat="gdal"``: libOpenDRIVE 0.6 / GDAL behaviour, to measure parity feature by
  feature (fixed 0.01 rad arc steps, spirals every 10·eps, offset ignored, shape
  ignored, broken marks without ``<line>`` solid, duplicate signal ids dropped).

``mesh`` says how the triangle meshes (Lane, RoadMark, RoadObject, RoadSignal) travel:
``"footprint"`` (the default outside compat mode) makes each feature one valid
MultiPolygon Z, the union of its triangles in plan with the mesh's heights, and adds a
``<Layer>Triangles`` layer per mesh layer holding the triangles unchanged (see
:data:`hdgis.layers.TRIANGLE_LAYERS`); ``"inline"`` (the default with ``compat="gdal"``)
is GDAL's layout: the triangles as the polygons of the feature's MultiPolygon Z, which
OGC Simple Features calls invalid (they share edges).

Example
-------
>>> from hdgis.xodr import read_xodr                    # doctest: +SKIP
>>> layers = read_xodr("map.xodr", epsilon=0.1)         # doctest: +SKIP
>>> list(layers)                                         # doctest: +SKIP
['ReferenceLine', 'LaneBorder', 'RoadMark', 'RoadObject', 'Lane', 'RoadSignal']
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

from hdgis.errors import InputError
from hdgis.layers import check_layer_names
from hdgis.xodr.build import FIELDS, LAYER_ORDER, MESH_MODES, LayerTable, build_tables, fields_of, to_frame
from hdgis.xodr.model import OpenDriveMap, parse_xodr

if TYPE_CHECKING:
    # geopandas/pandas/pyproj cost ~0.5 s to import: a conversion to GeoPackage needs
    # neither (see _gpkg), so they are imported only where GeoDataFrames are made
    import geopandas as gpd
    import pyproj

__all__ = ["read_xodr", "convert", "parse_xodr", "OpenDriveMap", "LAYER_ORDER", "FIELDS"]

_ENGINES = ("auto", "native", "gdal")


def _mesh_mode(mesh: str | None, compat: str | None, engine: str) -> str:
    """``mesh`` checked, None resolved: footprints unless GDAL's layout is asked for."""
    if mesh is None:
        return "inline" if compat == "gdal" or engine == "gdal" else "footprint"
    if mesh not in MESH_MODES:
        raise InputError(f"mesh must be one of {', '.join(MESH_MODES)}, got {mesh!r}")
    if mesh != "inline" and engine == "gdal":
        raise InputError("engine 'gdal' gives GDAL's layout only: mesh='inline'")
    return mesh


def _check_options(epsilon, layers, compat, engine) -> list[str] | None:
    try:
        eps = float(epsilon)
    except (TypeError, ValueError):
        raise InputError(f"epsilon must be a number > 0, got {epsilon!r}") from None
    if not math.isfinite(eps) or eps <= 0:
        raise InputError(f"epsilon must be a finite number > 0, got {epsilon!r}")
    if compat not in (None, "gdal"):
        raise InputError(f"compat must be None or 'gdal', got {compat!r}")
    if engine not in _ENGINES:
        raise InputError(f"engine must be one of {', '.join(_ENGINES)}, got {engine!r}")
    if layers is None:
        return None
    if isinstance(layers, str):
        layers = [layers]
    return check_layer_names(layers)


def read_xodr(path: str | Path, *, epsilon: float = 0.1, layers: list[str] | None = None,
              dissolve_tin: bool = False, compat: str | None = None,
              apply_offset: bool | None = None, crs: "str | pyproj.CRS | None" = None,
              engine: str = "native", mesh: str | None = None) -> dict[str, "gpd.GeoDataFrame"]:
    """The map's layers as GeoDataFrames, in GDAL's layer order.

    Parameters
    ----------
    path : OpenDRIVE file.
    epsilon : linear-approximation tolerance in metres (> 0). GDAL's default is 1.0;
        ours is 0.1.
    layers : subset of :data:`LAYER_ORDER` (default: all six).
    dissolve_tin : Lane and RoadMark as one Polygon Z per feature, RoadSignal as Point Z.
    compat : ``"gdal"`` to reproduce GDAL/libOpenDRIVE 0.6 (see the module docstring).
    apply_offset : apply the header ``<offset>``; ``None`` means yes unless ``compat="gdal"``.
    crs : CRS to set instead of the one from ``<geoReference>``.
    engine : ``"native"`` (also ``"auto"``) or ``"gdal"`` (GDAL's XODR driver; needs
        ``compat="gdal"``, the only output it can give).
    mesh : ``"footprint"`` or ``"inline"`` (see the module docstring); ``None``: footprint,
        except with ``compat="gdal"``.

    Returns
    -------
    dict of layer name -> GeoDataFrame (empty layers included; with ``mesh="footprint"``
    the triangle layers of the mesh layers asked for follow the six).
    """
    tables = _read_tables(path, epsilon=epsilon, layers=layers, dissolve_tin=dissolve_tin, compat=compat,
                          apply_offset=apply_offset, crs=crs, engine=engine, mesh=mesh)
    # GDAL's engine gives GeoDataFrames already
    return {name: to_frame(t) if isinstance(t, LayerTable) else t for name, t in tables.items()}


def _read_tables(path: str | Path, *, epsilon: float, layers: list[str] | None, dissolve_tin: bool,
                 compat: str | None, apply_offset: bool | None, crs: "str | pyproj.CRS | None",
                 engine: str, mesh: str | None = None) -> dict:
    """Native :class:`LayerTable` per layer, or GeoDataFrames where GDAL's engine ran."""
    wanted = _check_options(epsilon, layers, compat, engine)
    mesh = _mesh_mode(mesh, compat, engine)
    # GDAL only when asked: it cannot give the native defaults, so picking it because it
    # happens to be installed would change the output
    if engine == "gdal":
        from hdgis.xodr import gdal_engine

        if not gdal_engine.gdal_available():
            raise InputError("engine 'gdal' requested but no GDAL with the XODR driver is importable")
        return gdal_engine.read_with_gdal(path, epsilon=epsilon, layers=wanted,
                                          dissolve_tin=dissolve_tin, compat=compat,
                                          apply_offset=apply_offset, crs=crs)
    gdal_mode = compat == "gdal"
    if apply_offset is None:
        apply_offset = not gdal_mode
    odr = parse_xodr(path, keep_duplicate_signals=not gdal_mode)
    return build_tables(odr, eps=float(epsilon), compat=gdal_mode, layers=wanted,
                        dissolve_tin=dissolve_tin, apply_offset=apply_offset, crs=crs, mesh=mesh)


def convert(path: str | Path, output: str | Path, *, overwrite: bool = False,
            styles: bool = True, **options) -> Path:
    """Write the layers of ``path`` to the GeoPackage ``output`` (atomically); returns ``output``.

    ``options`` are those of :func:`read_xodr`. Empty layers are written too, each
    with its CRS, in GDAL's layer order. With ``styles``, QGIS styles are embedded
    when :mod:`hdgis.xodr.styles` is available.

    The native engine's layers are written by :mod:`hdgis.xodr._gpkg` (sqlite3 and
    numpy) without ever becoming GeoDataFrames; GDAL's engine's with pyogrio.
    """
    from hdgis._atomic import atomic_output, check_output

    output = check_output(output, overwrite)
    tables = _read_tables(path, **{**_READ_DEFAULTS, **options})
    dissolve = options.get("dissolve_tin", False)
    with atomic_output(output, overwrite) as tmp:
        if all(isinstance(t, LayerTable) for t in tables.values()):
            _write_tables(tmp, tables, dissolve)
        else:
            _write_frames(tmp, tables, dissolve)
        _fsync(tmp)
        if styles:
            try:
                from hdgis.xodr.styles import embed_styles
            except ImportError:
                embed_styles = None
            if embed_styles is not None:
                embed_styles(tmp)
    return Path(output)


_READ_DEFAULTS = {"epsilon": 0.1, "layers": None, "dissolve_tin": False, "compat": None,
                  "apply_offset": None, "crs": None, "engine": "native", "mesh": None}


def _write_tables(tmp: Path, tables: dict[str, LayerTable], dissolve: bool) -> None:
    """Native layers straight into a GeoPackage: WKB built with numpy, one sqlite3 transaction."""
    from hdgis.xodr import _gpkg

    crs = next((t.crs for t in tables.values()), None)
    srs = _gpkg_srs(crs)
    out = []
    for name, table in tables.items():
        geometry_type = _geometry_type(name, dissolve).split()[0].upper()
        if table.lines is not None:
            blobs, bounds = _gpkg.line_blobs(table.lines, srs.srs_id)
        elif table.mesh is not None:
            blobs, bounds = _gpkg.mesh_blobs(*table.mesh, srs.srs_id, rings=geometry_type == "MULTILINESTRING")
        else:
            blobs, bounds = _gpkg.shapely_blobs(table.geoms, srs.srs_id, geometry_type)
        out.append(_gpkg.GpkgLayer(name, geometry_type, fields_of(name), table.rows, blobs, bounds))
    _gpkg.write_gpkg(tmp, out, srs)


def _gpkg_srs(crs: "pyproj.CRS | None"):
    """The ``gpkg_spatial_ref_sys`` row GDAL wrote for ``crs`` (EPSG when it has a code)."""
    from hdgis.xodr import _gpkg

    if crs is None:
        return _gpkg.UNDEFINED_SRS
    code = crs.to_epsg()
    if code is not None:
        import pyproj

        epsg = pyproj.CRS.from_epsg(code)
        return _gpkg.GpkgSrs(code, epsg.name, "EPSG", code, epsg.to_wkt("WKT1_GDAL"))
    return _gpkg.GpkgSrs(100000, crs.name, "NONE", 100000, crs.to_wkt("WKT1_GDAL"))


def _write_frames(tmp: Path, layers: dict, dissolve: bool) -> None:
    """GeoDataFrames (GDAL's engine) through pyogrio."""
    import pyogrio

    # SQLite syncs to disk at every layer creation otherwise (~0.1 s each); the file is a
    # temporary one, synced once before it replaces the target
    previous = pyogrio.get_gdal_config_option("OGR_SQLITE_SYNCHRONOUS")
    pyogrio.set_gdal_config_options({"OGR_SQLITE_SYNCHRONOUS": "OFF"})
    try:
        for name, gdf in layers.items():
            pyogrio.write_dataframe(gdf, tmp, layer=name, driver="GPKG",
                                    geometry_type=_geometry_type(name, dissolve), promote_to_multi=False)
    finally:
        pyogrio.set_gdal_config_options({"OGR_SQLITE_SYNCHRONOUS": previous})


def _fsync(path: Path) -> None:
    import os

    with open(path, "rb+") as handle:
        os.fsync(handle.fileno())


def _geometry_type(layer: str, dissolve: bool) -> str:
    if layer.endswith("Triangles"):
        return "MultiLineString Z"
    if layer in ("ReferenceLine", "LaneBorder"):
        return "LineString Z"
    if dissolve and layer in ("Lane", "RoadMark"):
        return "Polygon Z"
    if dissolve and layer == "RoadSignal":
        return "Point Z"
    return "MultiPolygon Z"
