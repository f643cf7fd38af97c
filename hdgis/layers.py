"""The six map layers as GeoDataFrames: the contract between the stages.

Every stage that reads a map (synth, simulate, transfer, mapbuild) takes either
an OpenDRIVE file or a GeoPackage of the layers of GDAL's XODR driver, through
:func:`read_layers`. Triangulated layers (Lane, RoadMark, RoadObject,
RoadSignal) hold one MultiPolygon Z per feature, each polygon one triangle;
:func:`triangles` turns such a layer into a vertex array in one vectorised pass.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from hdgis.errors import InputError

if TYPE_CHECKING:  # geopandas costs ~0.5 s to import: only where frames are made
    import geopandas as gpd

#: Dataset layer order of GDAL's XODR driver.
LAYER_ORDER = ("ReferenceLine", "LaneBorder", "RoadMark", "RoadObject", "Lane", "RoadSignal")
#: The layers made of triangles.
MESH_LAYERS = ("RoadMark", "RoadObject", "Lane", "RoadSignal")


def check_layer_names(layers: Iterable[str] | None) -> list[str]:
    """``layers`` as a list (all of :data:`LAYER_ORDER` for None), every name a known layer.

    The one check behind every ``layers=`` argument (:func:`read_layers`, both
    OpenDRIVE engines), so an unknown name is refused with the same message.

    >>> check_layer_names(["Lane", "RoadMark"])
    ['Lane', 'RoadMark']
    >>> check_layer_names(["Lanes"])  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    hdgis.errors.InputError: unknown layer(s) Lanes; layers are ReferenceLine, LaneBorder, ...
    """
    wanted = list(LAYER_ORDER if layers is None else layers)
    unknown = sorted(set(wanted) - set(LAYER_ORDER))
    if unknown:
        raise InputError(f"unknown layer(s) {', '.join(unknown)}; layers are {', '.join(LAYER_ORDER)}")
    return wanted


def read_layers(path: str | Path, layers: Iterable[str] | None = None,
                **xodr_options) -> dict[str, gpd.GeoDataFrame]:
    """The map's layers, from an ``.xodr`` (converted on the fly) or a GeoPackage.

    ``xodr_options`` (``epsilon``, ``compat``, ...) apply to OpenDRIVE input only.
    """
    path = Path(path)
    wanted = check_layer_names(layers)
    if not path.exists():
        raise InputError(f"{path}: no such file")
    if path.suffix.lower() not in (".xodr", ".gpkg"):
        raise InputError(f"{path}: expected a map: OpenDRIVE (.xodr) or GeoPackage (.gpkg)")
    if path.suffix.lower() == ".xodr":
        from hdgis.xodr import read_xodr

        return read_xodr(path, layers=wanted, **xodr_options)
    import pyogrio

    try:
        present = {name for name, _ in pyogrio.list_layers(path)}
    except Exception as error:  # pyogrio raises its own DataSourceError family
        raise InputError(f"{path}: not a readable GeoPackage: {error}") from None
    out = {}
    for name in wanted:
        if name in present:
            out[name] = pyogrio.read_dataframe(path, layer=name)
    return out


def triangles(layer: gpd.GeoDataFrame | gpd.GeoSeries) -> tuple[np.ndarray, np.ndarray]:
    """All triangles of a mesh layer: ``(vertices (M, 3, 3), feature row (M,))``.

    Polygons that are not triangles (4 ring vertices, closed) are dropped; a
    dissolved layer must be converted with ``dissolve_tin=False`` first.
    """
    import shapely

    geoms = np.asarray(layer.geometry.values if hasattr(layer, "geometry") else layer.values)
    parts, feature = shapely.get_parts(geoms, return_index=True)
    rings = shapely.get_exterior_ring(parts)
    counts = shapely.get_num_coordinates(rings)
    is_triangle = counts == 4
    coords = shapely.get_coordinates(rings[is_triangle], include_z=True)
    tri = coords.reshape(-1, 4, 3)[:, :3, :]
    return np.ascontiguousarray(tri), feature[is_triangle]
