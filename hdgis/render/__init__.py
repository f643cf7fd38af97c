"""PNG renders of point clouds: a bird's-eye and an oblique view side by side.

Points are rasterised with numpy (an orthographic projection per view and a
z-buffer kept with ``np.maximum.at``, in chunks), never scatter-plotted, so tens
of millions of points render in seconds; matplotlib only lays out the images,
titles and legend. Colours come from the class catalog (the same as the QGIS
styles and the reports) or from a grey intensity ramp.

>>> import numpy as np, tempfile, pathlib
>>> from hdgis.lasio import PointCloud
>>> xyz = np.random.default_rng(0).uniform(0, 10, (1000, 3))
>>> cloud = PointCloud(xyz, {"class_id": np.full(1000, 11, np.int16)})
>>> out = pathlib.Path(tempfile.mkdtemp()) / "view.png"
>>> render_cloud(cloud, out, width=200).exists()
True
"""

from __future__ import annotations

from hdgis.render.figure import render_cloud, render_side_by_side
from hdgis.render.raster import VIEWS, Colouring, colour_points, rasterise, view_bounds

__all__ = ["VIEWS", "Colouring", "colour_points", "rasterise", "render_cloud", "render_side_by_side",
           "view_bounds"]
