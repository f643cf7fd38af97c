"""Road-object meshes: boxes, cylinders, repeats and outlines, merged per object.

Follows libOpenDRIVE's model (what GDAL's RoadObject layer holds):

* no ``<repeat>`` and no outline: one instance at (s, t, zOffset);
* ``<repeat distance>0``: an instance every ``distance`` metres, t/width/height/zOffset
  interpolated linearly; the instance is a cylinder (radius), a box (length × width ×
  height), or a 0.1 m cube when neither is given;
* ``<repeat distance=0>``: one swept box along the road (guard rails, walls);
* outlines (``cornerLocal`` in the object's u/v frame, ``cornerRoad`` in s/t): a bottom
  ring, a top ring at corner height unless all heights are 0, the top capped with
  earcut, walls in between. Outlines are not repeated.

heading/pitch/roll rotate the local geometry of instances and cornerLocal outlines.
"""

from __future__ import annotations

import math

import numpy as np

from hdgis.xodr._frame import BOX_TRIS, box, euler, offset_in_frame
from hdgis.xodr.elements import ObjectRepeat, RoadObject

__all__ = ["object_mesh", "cylinder", "box"]


def cylinder(eps: float, radius: float, height: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of a closed cylinder; angular step from eps/2 and the radius."""
    eps_adj = 0.5 * eps
    if radius <= eps_adj:
        step = math.pi / 6
    else:
        step = math.acos((radius * radius - 4 * radius * eps_adj + 2 * eps_adj * eps_adj) / (radius * radius))
    angles = np.append(np.arange(0.0, 2 * math.pi, step), 2 * math.pi)
    n = len(angles)
    ring = np.column_stack([radius * np.cos(angles), radius * np.sin(angles)])
    verts = np.zeros((2 + 2 * n, 3))
    verts[1, 2] = height
    verts[2::2, :2] = ring
    verts[3::2, :2] = ring
    verts[3::2, 2] = height
    cur = 2 * np.arange(1, n) + 3  # index of the top vertex of the current angle
    tris = np.stack([np.zeros_like(cur), cur - 1, cur - 3, np.ones_like(cur), cur - 2, cur,
                     cur, cur - 2, cur - 3, cur, cur - 3, cur - 1], axis=1).reshape(-1, 3)
    return verts, tris


def _lerp(a: float, b: float, p):
    return a + p * (b - a)


def _instances(geo, obj: RoadObject, rep: ObjectRepeat, rot: np.ndarray, ss: np.ndarray, s_start: float,
               s_end: float, width_ok: bool) -> list[int]:
    """The instances of a ``<repeat distance>0>`` at ``ss``, queued in batches (placement handles).

    Same vertices, in the same order, as one :func:`_instance` per s: instances of one
    kind (cylinder / box / marker cube) share a topology, so each run of consecutive
    instances of one kind is one batched placement.
    """
    p = np.ones_like(ss) if s_end == s_start else (ss - s_start) / (s_end - s_start)
    w = _lerp(rep.width_start, rep.width_end, p) if width_ok else np.zeros_like(ss)
    t = _lerp(rep.t_start, rep.t_end, p)
    z = _lerp(rep.z_start, rep.z_end, p)
    h = _lerp(rep.height_start, rep.height_end, p)
    k = len(ss)
    if obj.radius is not None and obj.radius > 0:
        kind = np.zeros(k, dtype=int)  # cylinder
    elif obj.length is not None and obj.length > 0:
        kind = np.where(w > 0, 1, 2)  # box where the width is positive, else no size
    else:
        kind = np.full(k, 2)
    handles = []
    cuts = np.flatnonzero(np.diff(kind)) + 1
    for lo, hi in zip(np.concatenate([[0], cuts]).tolist(), np.concatenate([cuts, [k]]).tolist()):
        run = slice(lo, hi)
        if kind[lo] == 0:
            unit, tris = cylinder(geo.eps, obj.radius, 1.0)  # z is 0 or 1: scaled by each height
            local = np.repeat(unit[None], hi - lo, axis=0)
            local[:, :, 2] = np.where(unit[None, :, 2] > 0, h[run, None], 0.0)
        elif kind[lo] == 1:
            local, tris = _boxes(w[run], obj.length, h[run])
        elif geo.compat:
            continue  # libOpenDRIVE 0.6 meshes nothing for an object without size
        else:
            cube, tris = box(0.1, 0.1, 0.1)  # a 0.1 m marker cube (newer libOpenDRIVE's fallback)
            local = np.repeat(cube[None], hi - lo, axis=0)
        handles.append(geo.place_many_later(local, tris, rot, ss[run], t[run], z[run]))
    return handles


def _boxes(w: np.ndarray, length: float, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (k, 8, 3) of k boxes of widths ``w`` and heights ``h`` (the layout of :func:`box`)."""
    k = len(w)
    local = np.zeros((k, 8, 3))
    half_l, half_w = length / 2, w / 2
    local[:, :, 0] = np.array([half_l, -half_l, -half_l, half_l] * 2)[None, :]
    local[:, :, 1] = np.stack([half_w, half_w, -half_w, -half_w] * 2, axis=1)
    local[:, 4:, 2] = h[:, None]
    return local, BOX_TRIS


def _repeat_mesh(geo, obj: RoadObject, rep: ObjectRepeat, rot: np.ndarray) -> list[np.ndarray]:
    road_len = geo.road.length
    s_start = rep.s0
    s_end = min(s_start + rep.length, road_len)
    width_ok = rep.width_start is not None and rep.width_end is not None
    out = []
    if rep.distance != 0:
        if rep.distance < 0 or s_end < s_start:
            return out
        n = math.floor((s_end - s_start) / rep.distance + 1e-9) + 1
        if n > 20000:
            from hdgis.xodr._poly import TooManySamples

            raise TooManySamples(f"object {obj.id!r}: <repeat distance={rep.distance:g}> over "
                                 f"{s_end - s_start:g} m gives {n} instances (more than 20000)")
        ss = s_start + np.cumsum(np.concatenate([[0.0], np.full(n, rep.distance)]))
        ss = ss[ss <= s_end]
        out.extend(_instances(geo, obj, rep, rot, ss, s_start, s_end, width_ok))
        return out
    s = geo.ref_samples(s_start, s_end)
    if len(s) < 1:
        return out
    p = np.ones_like(s) if s_end == s_start else (s - s_start) / (s_end - s_start)
    t = _lerp(rep.t_start, rep.t_end, p)
    h = _lerp(rep.height_start, rep.height_end, p)
    z = _lerp(rep.z_start, rep.z_end, p)
    w = _lerp(rep.width_start, rep.width_end, p) if width_ok else np.zeros_like(s)
    n = len(s)
    handle = geo.frame_later(np.tile(s, 4))  # evaluated with the road's other placements
    t4 = np.concatenate([t - 0.5 * w, t + 0.5 * w, t + 0.5 * w, t - 0.5 * w])
    h4 = np.concatenate([z, z, z + h, z + h])
    tris = [np.array([[0, 2, 1], [0, 3, 2]])]
    if n > 1:
        template = np.array([1, 5, 4, 1, 4, 0, 2, 7, 6, 2, 3, 7, 1, 6, 5, 1, 2, 6, 0, 4, 7, 0, 7, 3]).reshape(-1, 3)
        offs = 4 * np.arange(n - 1)
        tris.append((template[None, :, :] + offs[:, None, None]).reshape(-1, 3))
    last = 4 * n - 1
    tris.append(np.array([[last - 3, last - 2, last - 1], [last - 3, last - 1, last]]))
    tris = np.concatenate(tris)

    def finish(placed: list) -> np.ndarray:
        corners = offset_in_frame(placed[handle], t4, h4)
        ring = corners.reshape(4, n, 3).transpose(1, 0, 2)  # per s: the 4 corners of the section
        return ring.reshape(-1, 3)[tris]

    out.append(finish)
    return out


#: Rings up to this many corners are capped with the classic earcut in compat mode (a
#: pure-Python port, O(n²) per pass: ~0.01 s at 300 corners, ~0.3 s at 2000); larger
#: ones use mapbox_earcut. Real outlines have tens of corners (the largest seen: 89).
LEGACY_EARCUT_MAX_CORNERS = 1000


def _cap(xy: np.ndarray, compat: bool) -> np.ndarray:
    """Triangle indices (k, 3) capping the ring ``xy`` (n, 2) with earcut.

    Default mode: mapbox_earcut (current earcut.hpp). Compat mode: the classic earcut
    (JS/C++ 2.x, the one libOpenDRIVE 0.6 bundles) from the ``earcut`` package: it
    advances two vertices after each clipped ear where the current one advances one,
    so it cuts other diagonals, and on self-overlapping outlines other triangles
    (89-corner "OilPath" crosswalks: 63 vs 51; a gantry with near-duplicate corners).
    Falls back to mapbox_earcut where that package is absent, the ring is too large or
    not finite, or the port fails (its z-order hash divides by the ring's extent).
    """
    n = len(xy)
    if compat and n <= LEGACY_EARCUT_MAX_CORNERS and np.isfinite(xy).all():
        try:
            from earcut.earcut import earcut as classic_earcut
        except ImportError:
            classic_earcut = None
        if classic_earcut is not None:
            try:
                return np.asarray(classic_earcut(xy.reshape(-1).tolist(), None, 2), dtype=np.int64).reshape(-1, 3)
            except (ZeroDivisionError, RecursionError, AttributeError):
                pass
    import mapbox_earcut as earcut

    return np.asarray(earcut.triangulate_float64(np.ascontiguousarray(xy), np.array([n], dtype=np.uint32)),
                      dtype=np.int64).reshape(-1, 3)


def _outline_mesh(geo, obj: RoadObject, corners, rot: np.ndarray):
    """A finisher giving the outline's triangles (or None for fewer than 2 corners).

    The frame at the object's s and at its cornerRoad corners is requested now and
    evaluated with the road's other placements; the cap is triangulated at the end.
    """
    if len(corners) < 2:
        return None
    flat = all(c.height == 0 for c in corners)
    idx_local = [i for i, c in enumerate(corners) if c.kind == "local"]
    idx_road = [i for i, c in enumerate(corners) if c.kind == "road"]
    road = [corners[i] for i in idx_road]
    s_road = np.array([c.a for c in road], dtype=float)
    # frame at the object's s, then at the road corners once per ring
    rings = [True, False] if not flat else [False]
    handle = geo.frame_later(np.concatenate([[obj.s0]] + [s_road] * len(rings)))

    def finish(placed: list) -> np.ndarray:
        f_p0, f_s, f_t, f_h = placed[handle]
        p0 = f_p0[0] + obj.t0 * f_t[0] + obj.z0 * f_h[0]
        base = np.column_stack([f_s[0], f_t[0], f_h[0]])
        n_road = len(road)

        def ring(with_height: bool, k: int) -> np.ndarray:
            pts = np.empty((len(corners), 3))
            if idx_local:
                uvz = np.array([[c.a, c.b, c.z + (c.height if with_height else 0.0)]
                                for c in (corners[i] for i in idx_local)])
                pts[idx_local] = uvz @ rot.T @ base.T + p0
            if idx_road:
                part = slice(1 + k * n_road, 1 + (k + 1) * n_road)
                t = np.array([c.b for c in road])
                z = np.array([c.z + (c.height if with_height else 0.0) for c in road])
                pts[idx_road] = offset_in_frame((f_p0[part], f_s[part], f_t[part], f_h[part]), t, z)
            return pts

        verts = np.concatenate([ring(with_height, k) for k, with_height in enumerate(rings)])
        n = len(corners)
        tris = [_cap(verts[:n, :2], geo.compat)]
        if not flat:
            i = np.arange(n - 1)
            walls = np.stack([i, i + n, i + 1, i + 1, i + n, i + n + 1], axis=1).reshape(-1, 3)
            tris += [walls, np.array([[n - 1, 2 * n - 1, 0], [0, 2 * n - 1, n]])]
        return verts[np.concatenate(tris)]

    return finish


def object_mesh(geo, obj: RoadObject):
    """All triangles of one road object: a finisher to call with ``geo.resolve_placements()``."""
    rot = euler(obj.roll, obj.pitch, obj.hdg)
    repeats = list(obj.repeats)
    if not repeats and not obj.outlines:
        h = obj.height or 0.0
        w = obj.width or 0.0
        repeats = [ObjectRepeat(obj.s0, 0.0, 1.0, obj.t0, obj.t0, w, w, h, h, obj.z0, obj.z0)]
    parts: list = []  # triangle arrays, or handles of queued placements (ints)
    for rep in repeats:
        parts.extend(_repeat_mesh(geo, obj, rep, rot))
    for corners in obj.outlines:
        mesh = _outline_mesh(geo, obj, corners, rot)
        if mesh is not None:
            parts.append(mesh)

    def finish(placed: list) -> np.ndarray:
        # parts: placement handles (int), finishers of deferred frames, or triangle arrays
        tris = [placed[p] if isinstance(p, int) else p(placed) if callable(p) else p for p in parts]
        tris = [t for t in tris if len(t)]
        return np.concatenate(tris) if tris else np.empty((0, 3, 3))

    return finish
