"""hdgis: annotate LiDAR point clouds from HD maps, and build HD maps back from them.

Stages, one sub-package each: :mod:`hdgis.xodr` (OpenDRIVE → OGC layers),
:mod:`hdgis.synth` (layers → labelled synthetic cloud), :mod:`hdgis.simulate`
(mobile-mapping scan simulator), :mod:`hdgis.pdal` (PDAL-compatible pipelines),
:mod:`hdgis.register` (ICP), :mod:`hdgis.transfer` (label transfer) and
:mod:`hdgis.evaluate` (metrics).
"""

from hdgis.errors import HdgisError, HdgisWarning

__version__ = "0.1.0"
__all__ = ["HdgisError", "HdgisWarning", "__version__"]
