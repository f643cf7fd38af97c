"""The native stages: PDAL's names, options, defaults and metadata, vectorised.

Each stage is a :class:`StageDef` in :data:`NATIVE_STAGES`: its options (see
:mod:`hdgis.pdal.options`), a ``check`` run at validation time (files exist,
expressions parse) and a ``run`` that maps input views to output views and
returns the stage's metadata node, keyed as PDAL keys it. The stages live by kind:
:mod:`~hdgis.pdal.io_stages` (readers, writers), :mod:`~hdgis.pdal.geometry_stages`
(decimation, voxels, ICP, transformation, reprojection, normals) and
:mod:`~hdgis.pdal.label_stages` (neighbour classifier, assign, overlay, merge), on
:mod:`~hdgis.pdal.stagedef` and the array algorithms of :mod:`~hdgis.pdal.algorithms`.

Semantics follow PDAL 2.10 (checked against real PDAL 2.10.2 outputs in
``tests/test_pdal_reference.py``):

* ``filters.voxelcenternearestneighbor`` keeps, per populated voxel, the point
  *of that voxel* nearest the voxel centre; voxels are
  ``trunc((p - min) / cell)`` from the view's minimum corner, output in
  (Y, X, Z) voxel order.
* ``filters.icp`` registers the second view to the first: both demeaned by the
  fixed centroid, nearest neighbours (optionally within ``max_dist``), Umeyama
  point-to-point, the increment composed on the right
  (``final = final @ T``, as PDAL 2.10 does), stopping on ``|Δmse| < mse_abs`` or
  on ``cos(angle) >= rt`` and ``|t|² <= tt`` of the increment. Its "mse" and
  ``fitness`` are *mean nearest-neighbour distances* in metres (PDAL 2.10's
  ``sqrt`` accumulation), fitness over all moving points without ``max_dist``.
* ``filters.neighborclassifier`` sets the dimension to the majority value of
  the ``k`` nearest candidates when it has more than half the votes; ties go to
  the smallest value; no distance cut-off (hdgis adds ``hdgis_max_distance``).
"""

from __future__ import annotations

from hdgis.pdal.geometry_stages import (FILTERS_DECIMATION, FILTERS_ICP, FILTERS_NORMAL, FILTERS_REPROJECTION,
                                        FILTERS_TRANSFORMATION, FILTERS_VOXELCENTER, FILTERS_VOXELCENTROID,
                                        FILTERS_VOXELDOWNSIZE)
from hdgis.pdal.io_stages import READERS_LAS, WRITERS_LAS
from hdgis.pdal.label_stages import FILTERS_ASSIGN, FILTERS_MERGE, FILTERS_NEIGHBORCLASSIFIER, FILTERS_OVERLAY
from hdgis.pdal.stagedef import StageDef

#: Every stage the native executor runs, by PDAL name.
NATIVE_STAGES: dict[str, StageDef] = {s.name: s for s in (
    READERS_LAS, WRITERS_LAS, FILTERS_DECIMATION, FILTERS_VOXELCENTER, FILTERS_VOXELCENTROID,
    FILTERS_VOXELDOWNSIZE, FILTERS_ICP, FILTERS_NEIGHBORCLASSIFIER, FILTERS_ASSIGN,
    FILTERS_TRANSFORMATION, FILTERS_MERGE, FILTERS_REPROJECTION, FILTERS_NORMAL, FILTERS_OVERLAY,
)}

__all__ = ["NATIVE_STAGES"]
