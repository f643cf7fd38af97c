"""Labelled synthetic point clouds sampled from the map's triangles (thesis 4.2).

>>> import geopandas as gpd, shapely
>>> from hdgis.synth import SynthConfig, sample_layers
>>> square = shapely.MultiPolygon([shapely.Polygon([(0, 0, 0), (2, 0, 0), (2, 2, 0)]),
...                                shapely.Polygon([(0, 0, 0), (2, 2, 0), (0, 2, 0)])])
>>> lanes = gpd.GeoDataFrame({"Type": ["driving"]}, geometry=[square])
>>> cloud = sample_layers({"Lane": lanes}, SynthConfig(density=25.0, seed=1))
>>> len(cloud), set(cloud.dims["class_id"].tolist())
(100, {11})
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from hdgis._lazy import lazy_exports
from hdgis.synth.config import SAMPLING_METHODS, SynthConfig

if TYPE_CHECKING:
    from hdgis.synth.c2c import C2CStats, c2c_distances, c2c_table, format_c2c_table, symmetric
    from hdgis.synth.sampler import LAYER_CODES, SynthResult, sample, sample_layers, synthesize
    from hdgis.synth.summary import ClassStats, LayerStats, SynthSummary

# The sampler and c2c pull in geopandas, trimesh and scipy (~0.8 s); the
# ``hdgis synth`` CLI only needs the config at import time (for --help), so
# those names are resolved on first use (PEP 562) instead of here.
_LAZY = {
    **dict.fromkeys(("C2CStats", "c2c_distances", "c2c_table", "format_c2c_table", "symmetric"),
                    "hdgis.synth.c2c"),
    **dict.fromkeys(("LAYER_CODES", "SynthResult", "sample", "sample_layers", "synthesize"),
                    "hdgis.synth.sampler"),
    **dict.fromkeys(("ClassStats", "LayerStats", "SynthSummary"), "hdgis.synth.summary"),
}

__getattr__, __dir__ = lazy_exports(__name__, _LAZY)


__all__ = [
    "LAYER_CODES", "SAMPLING_METHODS", "C2CStats", "ClassStats", "LayerStats", "SynthConfig",
    "SynthResult", "SynthSummary", "c2c_distances", "c2c_table", "format_c2c_table", "sample",
    "sample_layers", "symmetric", "synthesize",
]
