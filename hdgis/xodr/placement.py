"""Signals and objects set into the road frame, deferred so that one frame evaluation serves all.

:class:`Placements` is a part of :class:`hdgis.xodr.road.RoadGeometry`: it uses the
road frame (``frame``, ``xyz``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from hdgis.xodr._frame import box, euler
from hdgis.xodr.elements import RoadObject, RoadSignal
from hdgis.xodr.objects import object_mesh

#: Thickness of a signal's box (m), as GDAL/libOpenDRIVE model it.
SIGNAL_THICKNESS = 0.2


class Placements:
    """The placement methods of :class:`~hdgis.xodr.road.RoadGeometry`."""

    def _place(self, local: np.ndarray, rot: np.ndarray, s: float, t: float, z: float) -> np.ndarray:
        """Local (u, v, z) vertices rotated by ``rot`` and set into the road frame at (s, t, z)."""
        p0, e_s, e_t, e_h = self.frame(np.array([s]))
        p0 = p0[0] + t * e_t[0] + z * e_h[0]
        base = np.column_stack([e_s[0], e_t[0], e_h[0]])
        return local @ rot.T @ base.T + p0

    def place_later(self, local: np.ndarray, tris: np.ndarray, rot: np.ndarray, s: float, t: float,
                    z: float) -> int:
        """Queue a placement (see :meth:`_place`); :meth:`resolve_placements` gives its triangles."""
        self._place_req.append((local @ rot.T, tris, s, t, z))
        return len(self._place_req) - 1

    def place_many_later(self, local: np.ndarray, tris: np.ndarray, rot: np.ndarray, s: np.ndarray,
                         t: np.ndarray, z: np.ndarray) -> int:
        """Queue k placements of one topology at once: ``local`` (k, V, 3), ``s``/``t``/``z`` (k,).

        :meth:`resolve_placements` gives their triangles concatenated in instance order
        (what k calls of :meth:`place_later` would give, with one request instead of k).
        """
        self._place_req.append((local @ rot.T, tris, np.asarray(s, dtype=float),
                                np.asarray(t, dtype=float), np.asarray(z, dtype=float)))
        return len(self._place_req) - 1

    def frame_later(self, s: np.ndarray) -> int:
        """Queue a frame evaluation at ``s``; :meth:`resolve_placements` gives (p0, e_s, e_t, e_h)."""
        self._place_req.append(("frame", np.asarray(s, dtype=float)))
        return len(self._place_req) - 1

    def resolve_placements(self) -> list:
        """Every queued request, one frame evaluation for all (the frame is elementwise in s).

        Placements give triangles (M, 3, 3); :meth:`frame_later` requests a tuple
        (p0, e_s, e_t, e_h) of (n, 3) arrays.
        """
        reqs, self._place_req = self._place_req, []
        if not reqs:
            return []
        is_frame = [r[0] == "frame" if isinstance(r[0], str) else False for r in reqs]
        s_parts = [r[1] if f else np.atleast_1d(r[2]) for r, f in zip(reqs, is_frame)]
        counts = np.array([len(x) for x in s_parts])
        s = np.concatenate(s_parts).astype(float)
        zeros = [np.zeros(len(x)) for x in s_parts]
        t = np.concatenate([z if f else np.atleast_1d(r[3]) for r, f, z in zip(reqs, is_frame, zeros)])
        z = np.concatenate([zz if f else np.atleast_1d(r[4]) for r, f, zz in zip(reqs, is_frame, zeros)])
        p0, e_s, e_t, e_h = self.frame(s)
        origin = p0 + t.astype(float)[:, None] * e_t + z.astype(float)[:, None] * e_h
        # basis per instance: rows e_s, e_t, e_h (base.T of column_stack([e_s, e_t, e_h]))
        basis_t = np.stack([e_s, e_t, e_h], axis=1)
        starts = np.cumsum(counts) - counts
        out: list = []
        for req, frame_only, k0, n in zip(reqs, is_frame, starts.tolist(), counts.tolist()):
            if frame_only:
                part = slice(k0, k0 + n)
                out.append((p0[part], e_s[part], e_t[part], e_h[part]))
                continue
            local, tris = req[0], req[1]
            if local.ndim == 2:  # one instance
                out.append((local @ basis_t[k0] + origin[k0])[tris])
            else:  # k instances of one topology: batched matmul, then gather per instance
                verts = np.matmul(local, basis_t[k0:k0 + n]) + origin[k0:k0 + n, None, :]
                out.append(verts[:, tris].reshape(-1, 3, 3))
        return out

    def signal_mesh(self, sig: RoadSignal):
        """A finisher: call it with :meth:`resolve_placements`' result."""
        rot = euler(sig.roll, sig.pitch, sig.h_offset)
        verts, tris = box(sig.width, SIGNAL_THICKNESS, sig.height)
        handle = self.place_later(verts, tris, rot, sig.s0, sig.t0, sig.z_offset)
        return lambda placed: placed[handle]

    def signal_point(self, sig: RoadSignal) -> np.ndarray:
        return self.xyz(np.array([sig.s0]), sig.t0, sig.z_offset)[0]

    def object_mesh(self, obj: RoadObject) -> Callable[[list], np.ndarray]:
        """A finisher, as :meth:`signal_mesh`'s: see :func:`hdgis.xodr.objects.object_mesh`."""
        return object_mesh(self, obj)
