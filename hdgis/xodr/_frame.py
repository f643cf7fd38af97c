"""Placement primitives shared by road features and road objects (a leaf module).

:mod:`hdgis.xodr.road` places signals and objects with them and
:mod:`hdgis.xodr.objects` builds object meshes from them; both import them from here
so that neither imports the other's private names.
"""

from __future__ import annotations

import math

import numpy as np


def offset_in_frame(frame: tuple, t, h) -> np.ndarray:
    """Points ``p0 + t·e_t + h·e_h`` (n, 3) of a frame (p0, e_s, e_t, e_h) at n values of s.

    >>> frame = (np.zeros((2, 3)), None, np.array([[0, 1, 0]] * 2), np.array([[0, 0, 1]] * 2))
    >>> offset_in_frame(frame, 2.0, [0.0, 1.0]).tolist()
    [[0.0, 2.0, 0.0], [0.0, 2.0, 1.0]]
    """
    p0, _, e_t, e_h = frame
    t = np.broadcast_to(np.asarray(t, dtype=float), p0.shape[:1])[:, None]
    h = np.broadcast_to(np.asarray(h, dtype=float), p0.shape[:1])[:, None]
    return p0 + t * e_t + h * e_h


def euler(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """The rotation matrix of OpenDRIVE's roll, pitch and heading (radians), applied
    roll first, heading last, as libOpenDRIVE does.

    >>> np.round(euler(0.0, 0.0, math.pi / 2) @ [1.0, 0.0, 0.0], 12).tolist()
    [0.0, 1.0, 0.0]
    """
    su, cu = math.sin(roll), math.cos(roll)
    sv, cv = math.sin(pitch), math.cos(pitch)
    sw, cw = math.sin(yaw), math.cos(yaw)
    return np.array([[cv * cw, su * sv * cw - cu * sw, su * sw + cu * sv * cw],
                     [cv * sw, cu * cw + su * sv * sw, cu * sv * sw - su * cw],
                     [-sv, su * cv, cu * cv]])


#: The 12 outward triangles of a box over the 8 corners of :func:`box` (bottom ring, top ring).
BOX_TRIS = np.array([0, 3, 1, 3, 2, 1, 4, 5, 7, 7, 5, 6, 7, 6, 3, 3, 6, 2, 5, 4, 1, 1, 4, 0, 0, 4, 7,
                     7, 3, 0, 1, 6, 5, 1, 2, 6]).reshape(-1, 3)


def box(w: float, l: float, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Corners (8, 3) and :data:`BOX_TRIS` of a box of length ``l`` (along u), width ``w``
    and height ``h``, centred on the origin at its base.

    >>> verts, tris = box(2.0, 4.0, 1.0)
    >>> verts.min(axis=0).tolist(), verts.max(axis=0).tolist(), tris.shape
    ([-2.0, -1.0, 0.0], [2.0, 1.0, 1.0], (12, 3))
    """
    verts = np.array([[l / 2, w / 2, 0], [-l / 2, w / 2, 0], [-l / 2, -w / 2, 0], [l / 2, -w / 2, 0],
                      [l / 2, w / 2, h], [-l / 2, w / 2, h], [-l / 2, -w / 2, h], [l / 2, -w / 2, h]],
                     dtype=float)
    return verts, BOX_TRIS
