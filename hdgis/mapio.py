"""Reading a map: an OpenDRIVE file (converted on the fly) or a GeoPackage, into the
layers of :mod:`hdgis.layers`.

Every stage that reads a map (synth, simulate, transfer, annotate) goes through
:func:`read_layers`. It is kept apart from the layer contract because it depends on
the OpenDRIVE engine, which itself depends on the contract. The stages work on the
triangles: a GeoPackage's footprint layers are joined with their triangle layers
(:data:`hdgis.layers.TRIANGLE_LAYERS`), and OpenDRIVE is converted with the triangles
inline (no footprints to dissolve and throw away).
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING

from hdgis.errors import InputError, refuse_special_file
from hdgis.layers import TRIANGLE_LAYERS, check_layer_names, with_triangles

if TYPE_CHECKING:  # geopandas costs ~0.5 s to import: only where frames are made
    import geopandas as gpd


def read_layers(path: str | Path, layers: Iterable[str] | None = None,
                **xodr_options) -> dict[str, gpd.GeoDataFrame]:
    """The map's layers, from an ``.xodr`` (converted on the fly) or a GeoPackage, each mesh
    layer one MultiPolygon Z of triangles per feature (:func:`hdgis.layers.triangles`).

    ``xodr_options`` (``epsilon``, ``compat``, ...) apply to OpenDRIVE input only.
    """
    path = Path(path)
    wanted = check_layer_names(layers)
    if not path.exists():
        raise InputError(f"{path}: no such file")
    refuse_special_file(path)
    if path.suffix.lower() not in (".xodr", ".gpkg"):
        raise InputError(f"{path}: expected a map: OpenDRIVE (.xodr) or GeoPackage (.gpkg)")
    if path.suffix.lower() == ".xodr":
        from hdgis.xodr import read_xodr

        return read_xodr(path, layers=wanted, **{"mesh": "inline", **xodr_options})
    import pyogrio

    try:
        present = {name for name, _ in pyogrio.list_layers(path)}
    except Exception as error:  # pyogrio raises its own DataSourceError family
        raise InputError(f"{path}: not a readable GeoPackage: {error}") from None
    out = {}
    for name in wanted:
        if name in present:
            out[name] = pyogrio.read_dataframe(path, layer=name)
            companion = TRIANGLE_LAYERS.get(name)
            if companion in present:  # footprints: the stages need the triangles
                out[name] = with_triangles(out[name], pyogrio.read_dataframe(path, layer=companion),
                                           f"{path}: {companion}")
    return out
