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

from hdgis.xodr.model import ObjectRepeat, RoadObject

__all__ = ["object_mesh", "cylinder", "box"]


def box(w: float, l: float, h: float) -> tuple[np.ndarray, np.ndarray]:
    from hdgis.xodr.road import _box

    return _box(w, l, h)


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


def _instance(geo, obj: RoadObject, rot: np.ndarray, s: float, t: float, z: float, w: float,
              h: float) -> np.ndarray:
    if obj.radius is not None and obj.radius > 0:
        verts, tris = cylinder(geo.eps, obj.radius, h)
    elif obj.length is not None and obj.length > 0 and w > 0:
        verts, tris = box(w, obj.length, h)
    elif geo.compat:
        return np.empty((0, 3, 3))  # libOpenDRIVE 0.6 meshes nothing for an object without size
    else:
        verts, tris = box(0.1, 0.1, 0.1)  # a 0.1 m marker cube (newer libOpenDRIVE's fallback)
    return geo.place_later(verts, tris, rot, s, t, z)


def _lerp(a: float, b: float, p):
    return a + p * (b - a)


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
        for s in ss:
            p = 1.0 if s_end == s_start else (s - s_start) / (s_end - s_start)
            w = _lerp(rep.width_start, rep.width_end, p) if width_ok else 0.0
            out.append(_instance(geo, obj, rot, s, _lerp(rep.t_start, rep.t_end, p),
                                 _lerp(rep.z_start, rep.z_end, p), w,
                                 _lerp(rep.height_start, rep.height_end, p)))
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
    corners = geo.xyz(np.tile(s, 4), np.concatenate([t - 0.5 * w, t + 0.5 * w, t + 0.5 * w, t - 0.5 * w]),
                      np.concatenate([z, z, z + h, z + h]))
    ring = corners.reshape(4, n, 3).transpose(1, 0, 2)
    verts = ring.reshape(-1, 3)
    tris = [np.array([[0, 2, 1], [0, 3, 2]])]
    if len(s) > 1:
        template = np.array([1, 5, 4, 1, 4, 0, 2, 7, 6, 2, 3, 7, 1, 6, 5, 1, 2, 6, 0, 4, 7, 0, 7, 3]).reshape(-1, 3)
        offs = 4 * np.arange(len(s) - 1)
        tris.append((template[None, :, :] + offs[:, None, None]).reshape(-1, 3))
    last = len(verts) - 1
    tris.append(np.array([[last - 3, last - 2, last - 1], [last - 3, last - 1, last]]))
    out.append(verts[np.concatenate(tris)])
    return out


def _outline_mesh(geo, obj: RoadObject, corners, rot: np.ndarray) -> np.ndarray | None:
    import mapbox_earcut as earcut

    if len(corners) < 2:
        return None
    p0, e_s, e_t, e_h = geo.frame(np.array([obj.s0]))
    p0 = p0[0] + obj.t0 * e_t[0] + obj.z0 * e_h[0]
    base = np.column_stack([e_s[0], e_t[0], e_h[0]])
    flat = all(c.height == 0 for c in corners)

    def ring(with_height: bool) -> np.ndarray:
        local = [c for c in corners if c.kind == "local"]
        pts = np.empty((len(corners), 3))
        idx_local = [i for i, c in enumerate(corners) if c.kind == "local"]
        idx_road = [i for i, c in enumerate(corners) if c.kind == "road"]
        if local:
            uvz = np.array([[c.a, c.b, c.z + (c.height if with_height else 0.0)] for c in local])
            pts[idx_local] = uvz @ rot.T @ base.T + p0
        if idx_road:
            road = [corners[i] for i in idx_road]
            s = np.array([c.a for c in road])
            t = np.array([c.b for c in road])
            z = np.array([c.z + (c.height if with_height else 0.0) for c in road])
            pts[idx_road] = geo.xyz(s, t, z)
        return pts

    verts = [ring(True)] if not flat else []
    verts.append(ring(False))
    verts = np.concatenate(verts)
    n = len(corners)
    cap = np.asarray(earcut.triangulate_float64(verts[:n, :2], np.array([n], dtype=np.uint32)),
                     dtype=np.int64).reshape(-1, 3)
    tris = [cap]
    if not flat:
        i = np.arange(n - 1)
        walls = np.stack([i, i + n, i + 1, i + 1, i + n, i + n + 1], axis=1).reshape(-1, 3)
        tris += [walls, np.array([[n - 1, 2 * n - 1, 0], [0, 2 * n - 1, n]])]
    return verts[np.concatenate(tris)]


def object_mesh(geo, obj: RoadObject):
    """All triangles of one road object: a finisher to call with ``geo.resolve_placements()``."""
    from hdgis.xodr.road import _euler

    rot = _euler(obj.roll, obj.pitch, obj.hdg)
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

    def finish(placed: list[np.ndarray]) -> np.ndarray:
        tris = [placed[p] if isinstance(p, int) else p for p in parts]
        tris = [t for t in tris if len(t)]
        return np.concatenate(tris) if tris else np.empty((0, 3, 3))

    return finish
