"""The map made real: a triangle world with the true class of every triangle.

The simulator never scans the map itself. Roads get roughness and a slow
height drift, sidewalks a curb step, a terrain skirt surrounds the roads,
trees become trunks with irregular, partly transparent crowns larger than the
map's solid, façades move by up to ``map_error`` and get recessed windows,
poles lean and carry lamp heads, signs become plates on posts, and unmapped
clutter (parked cars, pedestrians, bushes, street furniture, class -1) appears
where it would be. Everything is built in local coordinates (map minus
``origin``) so that Embree's float32 keeps sub-millimetre precision.
"""


from __future__ import annotations

from hdgis.simulate.clutter import ClutterBuilder
from hdgis.simulate.ground import GroundBuilder
from hdgis.simulate.objects import ObjectBuilder


class WorldBuilder(GroundBuilder, ObjectBuilder, ClutterBuilder):
    """Builds a :class:`~hdgis.simulate.scene.World` from the map layers around the given passes.

    Call :meth:`build_ground`, then :meth:`build_objects`, :meth:`build_signals` and
    :meth:`build_clutter` (they stand on the ground); ``out.world(origin)`` is the result.
    """
