"""QGIS styles for the six map layers, generated from the class catalog.

Every colour of a class comes from the catalog (``hdgis/data/classes.toml`` or
``--classes FILE``), so QGIS, the PNG renders and the reports agree. Which class each
feature gets is :mod:`hdgis.xodr.style_categories`; three things are built here from it:

* :func:`qml_for_layer` - one QGIS 3.22-valid ``.qml`` document per layer;
* :func:`write_style_files` - those documents as ``<folder>/<Layer>.qml``
  (``styles/`` of the repository holds the ones made from the shipped catalog);
* :func:`embed_styles` - each style stored as the layer's default style inside a
  GeoPackage, in the ``layer_styles`` table QGIS itself reads and writes, so that
  dragging the file into QGIS shows lanes, marks, objects and signals in the
  catalog's colours.

>>> 'value="parking"' in qml_for_layer("Lane")
True
"""

from __future__ import annotations

import datetime as _dt
import sqlite3
import sys
from collections.abc import Iterable
from pathlib import Path

from hdgis._xml import quoteattr
from hdgis.catalog import Catalog, load_catalog
from hdgis.errors import InputError, OutputError
from hdgis.xodr.style_categories import LAYER_GEOMETRY, Category, classification_expression, layer_categories

__all__ = ["STYLE_NAME", "STYLED_LAYERS", "Category", "layer_categories", "classification_expression",
           "qml_for_layer", "write_style_files", "embed_styles"]

#: ``styleName`` of the rows :func:`embed_styles` writes into ``layer_styles``.
STYLE_NAME = "hdgis"
#: The layers a style exists for, bottom to top as they are best drawn.
STYLED_LAYERS = ("Lane", "RoadMark", "LaneBorder", "ReferenceLine", "RoadObject", "RoadSignal")
#: QGIS version the documents are written for (read by every QGIS 3.x from 3.22 on).
QGIS_VERSION = "3.22.16-Białowieża"

# Line layers carry no class: fixed, documented looks.
_REFERENCE_LINE = {"color": "#c51b7d", "width_mm": 0.35, "dash": True}
_LANE_BORDER = {"color": "#323232", "alpha": 0.55, "width_mm": 0.12}
_SIGNAL_MARKER_MM = 2.4
_GEOMETRY_TYPE_CODE = {"marker": 0, "line": 1, "fill": 2}


# ---- QML writing -----------------------------------------------------------------------

def _rgba(color: str, alpha: float = 1.0) -> str:
    r, g, b = (int(color[i:i + 2], 16) for i in (1, 3, 5))
    return f"{r},{g},{b},{round(alpha * 255)}"


def _props(props: dict[str, str], indent: str) -> str:
    """Symbol-layer properties as the <Option> map QGIS >= 3.20 writes and reads.

    (QGIS 3.22 also writes a legacy <prop> copy for older versions; 3.22 itself
    reads the map alone, so the copy, which doubles the size, is left out.)
    """
    options = "".join(f'{indent}  <Option type="QString" name={quoteattr(k)} value={quoteattr(v)}/>\n'
                      for k, v in props.items())
    return f'{indent}<Option type="Map">\n{options}{indent}</Option>\n'


def _symbol_layer(cls: str, props: dict[str, str], indent: str, inner: str = "") -> str:
    return (f'{indent}<layer class="{cls}" enabled="1" locked="0" pass="0">\n'
            f"{_props(props, indent + '  ')}{inner}{indent}</layer>\n")


def _symbol(kind: str, name: str, layers: str, indent: str) -> str:
    return (f'{indent}<symbol type="{kind}" name={quoteattr(name)} alpha="1" '
            f'clip_to_extent="1" force_rhr="0">\n{layers}{indent}</symbol>\n')


def _mesh_fill(color: str, indent: str) -> str:
    # Each feature is a mesh of triangles: an outline in the fill colour, one pixel
    # wide (width 0 = hairline), closes the anti-aliasing seams between triangles
    # without drawing the triangulation.
    return _symbol_layer("SimpleFill", {
        "color": _rgba(color), "style": "solid", "outline_color": _rgba(color),
        "outline_style": "solid", "outline_width": "0", "outline_width_unit": "MM",
        "joinstyle": "miter", "offset": "0,0", "offset_unit": "MM",
        "border_width_map_unit_scale": "3x:0,0,0,0,0,0",
        "offset_map_unit_scale": "3x:0,0,0,0,0,0"}, indent)


def _dot(color: str, indent: str) -> str:
    return _symbol_layer("SimpleMarker", {
        "name": "circle", "color": _rgba(color), "outline_color": "35,35,35,255",
        "outline_style": "solid", "outline_width": "0.3", "outline_width_unit": "MM",
        "size": str(_SIGNAL_MARKER_MM), "size_unit": "MM", "angle": "0",
        "scale_method": "diameter", "horizontal_anchor_point": "1",
        "vertical_anchor_point": "1", "joinstyle": "bevel", "cap_style": "square",
        "offset": "0,0", "offset_unit": "MM"}, indent)


def _centroid_marker(color: str, name: str, indent: str) -> str:
    # Signals are boxes 0.2 m thick, invisible at map scale: one dot per feature
    # (not per triangle: point_on_all_parts=0) marks where each one stands.
    sub = _symbol("marker", f"@{name}@1", _dot(color, indent + "    "), indent + "  ")
    return _symbol_layer("CentroidFill", {
        "point_on_all_parts": "0", "point_on_surface": "0", "clip_points": "0",
        "clip_on_current_part_only": "0"}, indent, sub)


def _line(color: str, width_mm: float, alpha: float, dashed: bool, indent: str) -> str:
    props = {"line_color": _rgba(color, alpha), "line_width": str(width_mm),
             "line_width_unit": "MM", "line_style": "solid", "capstyle": "round",
             "joinstyle": "round", "offset": "0", "offset_unit": "MM",
             "use_custom_dash": "1" if dashed else "0", "customdash": "4;2",
             "customdash_unit": "MM", "draw_inside_polygon": "0"}
    return _symbol_layer("SimpleLine", props, indent)


def _category_symbol(layer: str, kind: str, color: str, name: str, indent: str) -> str:
    if kind == "marker":  # RoadSignal dissolved to Point Z
        return _symbol("marker", name, _dot(color, indent + "  "), indent)
    layers = _mesh_fill(color, indent + "  ")
    if layer == "RoadSignal":
        layers += _centroid_marker(color, name, indent + "  ")
    return _symbol("fill", name, layers, indent)


def _renderer(layer: str, kind: str, catalog: Catalog) -> str:
    i = "  "
    if kind == "line":
        look = _REFERENCE_LINE if layer == "ReferenceLine" else _LANE_BORDER
        symbol = _symbol("line", "0", _line(look["color"], look["width_mm"], look.get("alpha", 1.0),
                                            look.get("dash", False), i * 4), i * 3)
        return (f'{i}<renderer-v2 type="singleSymbol" symbollevels="0" forceraster="0" '
                f'enableorderby="0" referencescale="-1">\n{i * 2}<symbols>\n{symbol}'
                f"{i * 2}</symbols>\n{i * 2}<rotation/>\n{i * 2}<sizescale/>\n{i}</renderer-v2>\n")
    categories = layer_categories(layer, catalog)
    rows, symbols = [], []
    for n, cat in enumerate(categories):
        label = cat.label if cat.label == cat.class_name or not cat.value \
            else f"{cat.label} ({cat.class_name})"
        if not cat.value:
            label = f"other ({cat.class_name})"
        rows.append(f'{i * 3}<category render="true" value={quoteattr(cat.value)} symbol="{n}" '
                    f"label={quoteattr(label)}/>\n")
        symbols.append(_category_symbol(layer, kind, cat.color, str(n), i * 3))
    attr = classification_expression(layer, catalog)
    return (f'{i}<renderer-v2 type="categorizedSymbol" attr={quoteattr(attr)} symbollevels="0" '
            f'forceraster="0" enableorderby="0" referencescale="-1">\n'
            f"{i * 2}<categories>\n{''.join(rows)}{i * 2}</categories>\n"
            f"{i * 2}<symbols>\n{''.join(symbols)}{i * 2}</symbols>\n"
            f"{i * 2}<rotation/>\n{i * 2}<sizescale/>\n{i}</renderer-v2>\n")


def qml_for_layer(layer_name: str, catalog: Catalog | None = None,
                  geometry: str | None = None) -> str:
    """The QGIS style (``.qml`` document) of one of the six layers.

    Parameters
    ----------
    layer_name
        ``ReferenceLine``, ``LaneBorder``, ``Lane``, ``RoadMark``, ``RoadObject``
        or ``RoadSignal``.
    catalog
        The class catalog the colours come from (default: the shipped one).
    geometry
        ``"fill"``, ``"line"`` or ``"marker"``: the symbol kind of the layer's
        geometry; default: the layer's own (fill for the mesh layers, line for
        ReferenceLine/LaneBorder). RoadSignal dissolved to Point Z takes
        ``"marker"`` (:func:`embed_styles` picks it from the stored geometry type).

    >>> qml = qml_for_layer("Lane")
    >>> 'type="categorizedSymbol"' in qml and 'value="parking"' in qml
    True
    """
    if layer_name not in LAYER_GEOMETRY:
        raise InputError(f"no style for layer {layer_name!r}; layers are "
                         f"{', '.join(STYLED_LAYERS)}")
    catalog = catalog or load_catalog()
    kind = geometry or LAYER_GEOMETRY[layer_name]
    if kind not in _GEOMETRY_TYPE_CODE or (kind == "line") != (LAYER_GEOMETRY[layer_name] == "line"):
        raise InputError(f"layer {layer_name!r} cannot be styled as {kind!r} geometry")
    return ("<!DOCTYPE qgis PUBLIC 'http://mrcc.com/qgis.dtd' 'SYSTEM'>\n"
            f'<qgis version="{QGIS_VERSION}" styleCategories="Symbology">\n'
            f"  <!-- hdgis style for {layer_name}, colours from {catalog.source} -->\n"
            f"{_renderer(layer_name, kind, catalog)}"
            "  <blendMode>0</blendMode>\n  <featureBlendMode>0</featureBlendMode>\n"
            "  <layerOpacity>1</layerOpacity>\n"
            f"  <layerGeometryType>{_GEOMETRY_TYPE_CODE[kind]}</layerGeometryType>\n"
            "</qgis>\n")


def write_style_files(folder: str | Path, catalog: Catalog | None = None,
                      layers: Iterable[str] = STYLED_LAYERS) -> list[Path]:
    """Write ``<folder>/<Layer>.qml`` for each layer (replacing older ones); the paths."""
    from hdgis._atomic import atomic_output

    folder = Path(folder)
    if not folder.is_dir():
        raise OutputError(f"{folder}: not a folder")
    catalog = catalog or load_catalog()
    written = []
    for layer in layers:
        target = folder / f"{layer}.qml"
        with atomic_output(target, overwrite=True) as tmp:
            tmp.write_text(qml_for_layer(layer, catalog), encoding="utf-8")
        written.append(target)
    return written


# ---- GeoPackage embedding ------------------------------------------------------------------

# The table exactly as QGIS (QgsOgrUtils::saveStyle) creates it in a GeoPackage.
_LAYER_STYLES_DDL = (
    'CREATE TABLE "layer_styles" ('
    '"id" INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL, "f_table_catalog" TEXT(256), '
    '"f_table_schema" TEXT(256), "f_table_name" TEXT(256), "f_geometry_column" TEXT(256), '
    '"styleName" TEXT(30), "styleQML" TEXT, "styleSLD" TEXT, "useAsDefault" BOOLEAN, '
    '"description" TEXT, "owner" TEXT(30), "ui" TEXT(30), '
    "\"update_time\" DATETIME DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ','now')))")


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%S.%f")[:-3] + "Z"


def embed_styles(gpkg_path: str | Path, catalog: Catalog | None = None) -> list[str]:
    """Store each map layer's style as its default style inside a GeoPackage.

    Writes one row per layer present (of the six) into the ``layer_styles`` table
    the way QGIS does, creating and registering the table (``gpkg_contents``
    ``attributes``, plus GDAL's ``gpkg_ogr_contents`` when the file has one) when
    missing. An earlier hdgis style of a layer is replaced; other styles stay, no
    longer the default. All in one transaction: the file is left as it was on error.

    Returns the names of the layers styled.
    """
    path = Path(gpkg_path)
    if not path.is_file():
        raise InputError(f"{path}: no such GeoPackage")
    catalog = catalog or load_catalog()
    try:
        connection = sqlite3.connect(path)
    except sqlite3.Error as error:
        raise InputError(f"{path}: cannot open as a GeoPackage: {error}") from None
    try:
        with connection:  # one transaction: committed on success, rolled back on error
            try:
                rows = connection.execute(
                    "SELECT c.table_name, g.column_name, g.geometry_type_name FROM gpkg_contents c "
                    "JOIN gpkg_geometry_columns g ON g.table_name = c.table_name "
                    "WHERE c.data_type = 'features'").fetchall()
            except sqlite3.DatabaseError as error:
                raise InputError(f"{path}: not a GeoPackage (no gpkg_contents/"
                                 f"gpkg_geometry_columns: {error})") from None
            geometry_column = {name: column for name, column, _ in rows}
            kinds = {name: "marker" if "POINT" in str(type_name).upper() else None
                     for name, _, type_name in rows}
            present = [name for name in STYLED_LAYERS if name in geometry_column]
            if present:
                _ensure_layer_styles(connection)
            now = _now()
            for layer in present:
                connection.execute("UPDATE layer_styles SET useAsDefault = 0 "
                                   "WHERE f_table_name = ?", (layer,))
                connection.execute("DELETE FROM layer_styles WHERE f_table_name = ? "
                                   "AND styleName = ?", (layer, STYLE_NAME))
                connection.execute(
                    "INSERT INTO layer_styles (f_table_catalog, f_table_schema, f_table_name, "
                    "f_geometry_column, styleName, styleQML, styleSLD, useAsDefault, "
                    "description, owner, ui, update_time) VALUES (?,?,?,?,?,?,?,?,?,?,?,?)",
                    ("", "", layer, geometry_column[layer], STYLE_NAME,
                     qml_for_layer(layer, catalog, _symbol_kind(layer, kinds[layer])), "", 1,
                     f"hdgis style, colours from the class catalog {catalog.source}",
                     "", None, now))
            if present:
                connection.execute("UPDATE gpkg_contents SET last_change = ? "
                                   "WHERE table_name = 'layer_styles'", (now,))
    except sqlite3.Error as error:
        raise OutputError(f"{path}: cannot store the layer styles: {error}") from None
    finally:
        connection.close()
    return present


def _symbol_kind(layer: str, stored: str | None) -> str | None:
    """Marker symbols for a point layer that the style draws as meshes (RoadSignal)."""
    return stored if stored and LAYER_GEOMETRY[layer] == "fill" else None


def _ensure_layer_styles(connection: sqlite3.Connection) -> None:
    tables = {name for (name,) in connection.execute(
        "SELECT name FROM sqlite_master WHERE type = 'table'")}
    if "layer_styles" not in tables:
        connection.execute(_LAYER_STYLES_DDL)
    registered = connection.execute(
        "SELECT 1 FROM gpkg_contents WHERE table_name = 'layer_styles'").fetchone()
    if not registered:
        # A GeoPackage must list every user table in gpkg_contents (requirement 14)
        connection.execute(
            "INSERT INTO gpkg_contents (table_name, data_type, identifier, description, "
            "last_change) VALUES ('layer_styles', 'attributes', 'layer_styles', '', ?)",
            (_now(),))
    if "gpkg_ogr_contents" in tables and not connection.execute(
            "SELECT 1 FROM gpkg_ogr_contents WHERE table_name = 'layer_styles'").fetchone():
        # NULL count: GDAL counts the rows itself instead of trusting a stale number
        connection.execute("INSERT INTO gpkg_ogr_contents (table_name, feature_count) "
                           "VALUES ('layer_styles', NULL)")


def _main(argv: list[str]) -> int:
    """``python -m hdgis.xodr.styles FOLDER [CATALOG.toml]``: regenerate the .qml files."""
    if not argv or len(argv) > 2:
        print("usage: python -m hdgis.xodr.styles FOLDER [CATALOG.toml]", file=sys.stderr)
        return 2
    catalog = load_catalog(argv[1] if len(argv) > 1 else None)
    for written in write_style_files(argv[0], catalog):
        print(written)
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
