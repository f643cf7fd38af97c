"""Labelled synthetic point clouds sampled from the map's triangles (thesis 4.2).

>>> import geopandas as gpd, shapely
>>> square = shapely.MultiPolygon([shapely.Polygon([(0, 0, 0), (2, 0, 0), (2, 2, 0)]),
...                                shapely.Polygon([(0, 0, 0), (2, 2, 0), (0, 2, 0)])])
>>> lanes = gpd.GeoDataFrame({"Type": ["driving"]}, geometry=[square])
>>> cloud = sample_layers({"Lane": lanes}, SynthConfig(density=25.0, seed=1))
>>> len(cloud), set(cloud.dims["class_id"].tolist())
(100, {11})
"""

from __future__ import annotations

from hdgis.synth.c2c import C2CStats, c2c_distances, c2c_table, format_c2c_table, symmetric
from hdgis.synth.config import SAMPLING_METHODS, SynthConfig
from hdgis.synth.sampler import (
    LAYER_CODES,
    ClassStats,
    LayerStats,
    SynthResult,
    SynthSummary,
    sample,
    sample_layers,
    synthesize,
)

__all__ = [
    "LAYER_CODES", "SAMPLING_METHODS", "C2CStats", "ClassStats", "LayerStats", "SynthConfig",
    "SynthResult", "SynthSummary", "c2c_distances", "c2c_table", "format_c2c_table", "sample",
    "sample_layers", "symmetric", "synthesize",
]
