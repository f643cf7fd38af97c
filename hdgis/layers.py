"""The six map layers: the contract between the stages (a leaf module).

The layer names and their order, and what a layer's geometry means: triangulated
layers (Lane, RoadMark, RoadObject, RoadSignal) hold one MultiPolygon Z per feature,
each polygon one triangle; :func:`triangles` turns such a layer into a vertex array
in one vectorised pass. Reading a map (OpenDRIVE or GeoPackage) into these layers is
:func:`hdgis.mapio.read_layers`; the OpenDRIVE engine imports this contract, so this
module imports no stage.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING

from hdgis.errors import InputError

if TYPE_CHECKING:  # numpy and geopandas are imported where arrays and frames are made, so
    import geopandas as gpd  # that `hdgis CMD --help` (which needs the names) stays fast
    import numpy as np

#: Dataset layer order of GDAL's XODR driver.
LAYER_ORDER = ("ReferenceLine", "LaneBorder", "RoadMark", "RoadObject", "Lane", "RoadSignal")
#: The layers made of triangles.
MESH_LAYERS = ("RoadMark", "RoadObject", "Lane", "RoadSignal")


def check_layer_names(layers: Iterable[str] | None) -> list[str]:
    """``layers`` as a list (all of :data:`LAYER_ORDER` for None), every name a known layer.

    The one check behind every ``layers=`` argument (:func:`hdgis.mapio.read_layers`, both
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


def triangles(layer: gpd.GeoDataFrame | gpd.GeoSeries) -> tuple[np.ndarray, np.ndarray]:
    """All triangles of a mesh layer: ``(vertices (M, 3, 3), feature row (M,))``.

    Polygons that are not triangles (4 ring vertices, closed) are dropped; a
    dissolved layer must be converted with ``dissolve_tin=False`` first.
    """
    import numpy as np
    import shapely

    geoms = np.asarray(layer.geometry.values if hasattr(layer, "geometry") else layer.values)
    parts, feature = shapely.get_parts(geoms, return_index=True)
    rings = shapely.get_exterior_ring(parts)
    counts = shapely.get_num_coordinates(rings)
    is_triangle = counts == 4
    coords = shapely.get_coordinates(rings[is_triangle], include_z=True)
    tri = coords.reshape(-1, 4, 3)[:, :3, :]
    return np.ascontiguousarray(tri), feature[is_triangle]


def is_draped_surface(tri: np.ndarray, min_normal_z: float = 0.9, max_layers: float = 1.2) -> bool:
    """Whether an object's mesh (M, 3, 3) is one sheet lying on the road (a decal, a
    painted area draped over a slope) rather than a body: every face near horizontal
    (|n_z| >= ``min_normal_z``) and the faces' plan areas adding up to no more than
    ``max_layers`` times the area they cover (a box's top and bottom cover it twice).

    >>> import numpy as np
    >>> flat = np.array([[[0, 0, 0], [4, 0, 0.2], [4, 2, 0.2]], [[0, 0, 0], [4, 2, 0.2], [0, 2, 0]]], float)
    >>> is_draped_surface(flat), is_draped_surface(np.concatenate([flat, flat + [0, 0, 1]]))
    (True, False)
    """
    import numpy as np
    import shapely

    tri = np.asarray(tri, dtype=np.float64)
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(normal, axis=1)
    faces = length > 1e-12
    if not faces.any():
        return False
    if (np.abs(normal[faces, 2]) < min_normal_z * length[faces]).any():
        return False
    plan = np.abs(normal[faces, 2]).sum() / 2
    covered = shapely.union_all(shapely.make_valid(shapely.polygons(tri[faces][:, :, :2]))).area
    return bool(covered > 0 and plan <= max_layers * covered)


def level_faces(tri: np.ndarray, top: float | None = None) -> np.ndarray:
    """The near-horizontal faces (|n_z| >= 0.7) of a mesh (M, 3, 3), only those lying
    wholly below ``top`` when given: the footprint of a flat object drawn as a box.

    >>> import numpy as np
    >>> box = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 1], [1, 0, 1], [0, 1, 1]],
    ...                 [[0, 0, 0], [1, 0, 0], [1, 0, 1]]], float)
    >>> len(level_faces(box)), len(level_faces(box, top=0.5))
    (2, 1)
    """
    import numpy as np

    tri = np.asarray(tri, dtype=np.float64)
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    keep = np.abs(normal[:, 2]) >= 0.7 * np.linalg.norm(normal, axis=1)
    if top is not None:
        keep &= tri[..., 2].max(axis=1) <= top
    return tri[keep]


#: OpenDRIVE lane types that give a lane no purpose of its own ("none"; an empty type).
#: Junction exports overlay such filler lanes on the real ones; where they overlap, the
#: lane with a purpose is what the ground is.
FILLER_LANE_TYPES = ("none", "")


def is_filler_lane(types: np.ndarray) -> np.ndarray:
    """Mask of the Lane features whose type is a filler type (case-insensitive)."""
    import numpy as np

    lowered = np.char.lower(np.char.strip(np.asarray(types, dtype=str)))
    return np.isin(lowered, FILLER_LANE_TYPES)
