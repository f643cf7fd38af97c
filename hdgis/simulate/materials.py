"""What the simulated world is made of: materials, parts, and the class of each map feature."""

from __future__ import annotations

import geopandas as gpd
import numpy as np

from hdgis.catalog import UNKNOWN, UNMAPPED, Catalog

# name -> (reflectivity 0..~1.2, porous: a beam may pass and return again behind it)
MATERIALS: dict[str, tuple[float, bool]] = {
    "asphalt": (0.12, False),
    "paint": (0.65, False),
    "concrete": (0.28, False),
    "grass": (0.35, False),
    "leaves": (0.45, True),
    "bark": (0.25, False),
    "facade": (0.32, False),
    "glass": (0.04, False),
    "metal": (0.45, False),
    "dark": (0.08, False),
    "retro": (1.2, False),
    "generic": (0.3, False),
    "car_dark": (0.06, False),
    "car_mid": (0.25, False),
    "car_light": (0.6, False),
    "rubber": (0.04, False),
    "cloth": (0.22, False),
    "wood": (0.3, False),
}
MATERIAL_ID = {name: i for i, name in enumerate(MATERIALS)}
REFLECTIVITY = np.array([v[0] for v in MATERIALS.values()], np.float32)
POROUS = np.array([v[1] for v in MATERIALS.values()], bool)

#: What each triangle was built as (for diagnostics and tests; not written to LAS).
PARTS = ("lane", "roadmark", "curb", "terrain", "flat_object", "object", "tree", "vegetation",
         "building", "pole", "sign", "car", "pedestrian", "bush", "furniture", "unpainted_mark")
PART_ID = {name: i for i, name in enumerate(PARTS)}
CLUTTER_PARTS = ("car", "pedestrian", "bush", "furniture")

RAISED_LANES = {"sidewalk", "walking", "curb"}
LANE_MATERIAL = {"sidewalk": "concrete", "walking": "concrete", "curb": "concrete", "border": "concrete",
                  "median": "grass", "restricted": "asphalt"}
FLAT_CLASSES = {"roadmark", "crosswalk", "parking"}
#: Classes the world paints (bright, a few millimetres proud of the surface).
PAINTED_CLASSES = ("roadmark", "crosswalk")
PAINT_LIFT = 0.005  # m: road paint is a few millimetres proud of the asphalt
FILLER_SINK = 0.003  # m: how far a filler lane lies under a real lane it overlaps


def classify(catalog: Catalog, layer: str, gdf: gpd.GeoDataFrame) -> np.ndarray:
    """Per feature of ``layer``: its class id from the catalog (UNKNOWN where the catalog maps none)."""

    def col(name: str) -> np.ndarray | None:
        return gdf[name].fillna("").astype(str).to_numpy() if name in gdf else None

    types = col("Type")
    types = np.full(len(gdf), "", object) if types is None else types
    dynamic = gdf["Dynamic"].fillna(0).astype(bool).to_numpy() if "Dynamic" in gdf else None
    ids = catalog.classify(layer, types, col("Name"), dynamic)
    return np.where(ids == UNMAPPED, UNKNOWN, ids).astype(np.int16)


def painted_marks(catalog: Catalog, gdf: gpd.GeoDataFrame) -> np.ndarray:
    """Per mark feature: False where the catalog says it is no paint (a kerb)."""
    types = gdf["Type"].fillna("").astype(str).to_numpy() if "Type" in gdf else np.full(len(gdf), "")
    return catalog.painted("RoadMark", types)
