"""What a road's meshes are made of: mark pieces, the envelope a feature's vertices must
stay in, and triangle strips between two rows of vertices."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: How far (m) a Lane or RoadMark vertex may lie outside its :class:`Envelope` before it is
#: moved onto it (rounding stays below 1e-9 m even at UTM coordinates).
ENVELOPE_TOL = 1e-3


@dataclass
class MarkPiece:
    """One road-mark strip: [s0, s1] along the lane's outer border, shifted by ``t``."""

    s0: float
    s1: float
    t: float
    width: float
    type: str


@dataclass
class Envelope:
    """Where a feature's surface points may lie: laterally between ``t_lo`` and ``t_hi`` (per
    point, m) in the road's cross-section at their s; ``lane_id`` and ``element`` name the
    feature in a warning."""

    t_lo: np.ndarray
    t_hi: np.ndarray
    lane_id: int
    element: str
    piece: MarkPiece | None = None  # a mark's: named in the warning (formatted only then)

    def describe(self) -> str:
        if self.piece is None:
            return f"lane {self.lane_id}, {self.element}"
        p = self.piece
        return f"lane {self.lane_id}, {self.element} {p.type!r} s={p.s0:.6g}..{p.s1:.6g}"


def strip_triangles(a: np.ndarray, b: np.ndarray, flip: bool) -> np.ndarray:
    """Two triangles per interval of the vertex rows ``a`` and ``b`` (n, 3): (2n-2, 3, 3)."""
    if len(a) < 2:
        return np.empty((0, 3, 3))
    a0, a1, b0, b1 = a[:-1], a[1:], b[:-1], b[1:]
    # one array filled by corner (called thousands of times per map: no stacking temporaries)
    out = np.empty((len(a) - 1, 2, 3, 3), np.result_type(a, b))
    corners = ((b0, a1, b1), (b0, a0, a1)) if flip else ((b0, b1, a1), (b0, a1, a0))
    for k, triangle in enumerate(corners):
        for j, vertex in enumerate(triangle):
            out[:, k, j] = vertex
    return out.reshape(-1, 3, 3)
