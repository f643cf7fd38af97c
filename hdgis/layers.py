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
#: In a GeoPackage written by default, a mesh layer holds each feature's valid footprint and
#: its triangles travel here: one MultiLineString Z of closed 4-point rings per feature that
#: has any (the only core GeoPackage type valid for a triangle of any tilt), ``FeatureID``
#: the feature's fid in the main layer.
TRIANGLE_LAYERS = {name: f"{name}Triangles" for name in MESH_LAYERS}
TRIANGLE_FIELDS = {"FeatureID": "int32"}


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

    Polygons (or rings) that are not triangles (4 ring vertices, closed) are dropped; a
    dissolved layer must be converted with ``dissolve_tin=False`` first, a footprint layer
    joined with its triangles (:func:`with_triangles`).
    """
    import numpy as np
    import shapely

    geoms = np.asarray(layer.geometry.values if hasattr(layer, "geometry") else layer.values)
    parts, feature = shapely.get_parts(geoms, return_index=True)
    polygon = shapely.get_type_id(parts) == 3
    rings = parts.copy()
    rings[polygon] = shapely.get_exterior_ring(parts[polygon])
    counts = shapely.get_num_coordinates(rings)
    is_triangle = counts == 4
    coords = shapely.get_coordinates(rings[is_triangle], include_z=True)
    tri = coords.reshape(-1, 4, 3)[:, :3, :]
    return np.ascontiguousarray(tri), feature[is_triangle]


def with_triangles(layer: gpd.GeoDataFrame, companion: gpd.GeoDataFrame,
                   name: str = "triangle layer") -> gpd.GeoDataFrame:
    """``layer`` (footprints) with each feature's geometry replaced by its triangles from
    ``companion`` (a :data:`TRIANGLE_LAYERS` layer): the in-memory form every stage reads,
    one MultiPolygon Z per feature, one triangle per polygon (empty where it has none).

    >>> import geopandas as gpd, shapely
    >>> main = gpd.GeoDataFrame({"LaneID": [1, 2]}, geometry=[shapely.box(0, 0, 1, 1)] * 2)
    >>> ring = shapely.from_wkt("MULTILINESTRING Z ((0 0 5, 1 0 5, 1 1 6, 0 0 5))")
    >>> out = with_triangles(main, gpd.GeoDataFrame({"FeatureID": [2]}, geometry=[ring]))
    >>> out.geometry.to_wkt().tolist()
    ['MULTIPOLYGON EMPTY', 'MULTIPOLYGON Z (((0 0 5, 1 0 5, 1 1 6, 0 0 5)))']
    """
    import numpy as np
    import shapely

    tri, row = triangles(companion)
    feature = np.asarray(companion["FeatureID"], dtype=np.int64)[row] - 1  # fids count from 1
    if len(feature) and (feature.min() < 0 or feature.max() >= len(layer)):
        raise InputError(f"{name}: FeatureID outside 1..{len(layer)}, the fids of its main layer")
    geoms = np.full(len(layer), shapely.from_wkt("MULTIPOLYGON Z EMPTY"), dtype=object)
    order = np.argsort(feature, kind="stable")
    present, compact = np.unique(feature[order], return_inverse=True)
    if len(present):
        polys = shapely.polygons(np.concatenate([tri[order], tri[order][:, :1]], axis=1))
        geoms[present] = shapely.multipolygons(polys, indices=compact)
    return layer.set_geometry(np.asarray(geoms), crs=layer.crs)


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
