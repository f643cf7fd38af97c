"""Road marks: libOpenDRIVE's mark pieces of a lane (dashes, explicit lines, doubles) and their strips.

:class:`RoadMarks` is a part of :class:`hdgis.xodr.road.RoadGeometry`: it uses the
road's sampling (``border_samples``) and height requests (``request``).
"""

from __future__ import annotations

import math

import numpy as np

from hdgis.xodr._mesh import Envelope, MarkPiece, strip_triangles
from hdgis.xodr._poly import MAX_SAMPLES, TooManySamples
from hdgis.xodr.elements import Lane

#: Dash / gap (m) used outside compat mode for a "broken" mark without ``<line>`` records
#: (the 3 m / 9 m pattern of the OpenDRIVE examples and of many rural centre lines).
DEFAULT_BROKEN_PATTERN = (3.0, 9.0)
_STANDARD_WIDTH, _BOLD_WIDTH = 0.12, 0.25


class RoadMarks:
    """The road-mark methods of :class:`~hdgis.xodr.road.RoadGeometry`."""

    def mark_pieces(self, index: int, lane: Lane) -> list[MarkPiece]:
        """libOpenDRIVE's Lane::get_roadmarks; outside compat mode "broken" gets dashes."""
        sec = self.road.sections[index]
        s_start, s_end = sec.s0, self.section_end(index)
        # a multimap by start s, document order on ties (libOpenDRIVE 0.6); the first group
        # is the last one starting at or before the section start
        # (GDAL's output fits an ordered set: identical <roadMark>s collapse, and on a tie
        # the narrower/unpainted group sorts first)
        seen, groups = set(), []
        for g in sorted(lane.marks, key=lambda g: (g.s_offset, g.width or 0.0, g.color)):
            ident = (g.s_offset, g.type, g.width, g.color, g.weight, g.type_name,
                     tuple((ln.s_offset, ln.t_offset, ln.length, ln.width, ln.space) for ln in g.lines or ()))
            if ident not in seen:
                seen.add(ident)
                groups.append(g)
        keys = [g.s_offset for g in groups]
        if s_start == s_end or not keys:
            return []
        i0 = max(int(np.searchsorted(keys, s_start, side="right")) - 1, 0)
        i1 = int(np.searchsorted(keys, s_end, side="left"))
        pieces: list[MarkPiece] = []
        for i in range(i0, i1):
            g = groups[i]
            g_s0 = keys[i]
            g_start = max(g_s0, s_start)
            g_end = s_end if i + 1 == i1 else min(keys[i + 1], s_end)
            if not self.compat and g.type.strip().lower() in ("none", ""):
                continue  # no paint: GDAL still meshes a 0.12 m strip for it
            width = _STANDARD_WIDTH
            if g.width is not None and g.width > 0:  # width 0 counts as absent
                width = g.width
            elif (g.weight or "standard") == "bold":
                width = _BOLD_WIDTH
            lines = g.lines
            # GDAL's RoadMark "Type" is libOpenDRIVE 0.6's group type + <type name>
            mtype = g.type + g.type_name if self.compat else g.type
            if not self.compat and g.explicit:
                for ln in g.explicit:
                    a = g_s0 + ln.s_offset
                    b = min(a + ln.length, s_end)
                    if b > a:
                        pieces.append(MarkPiece(a, b, ln.t_offset, ln.width or width, mtype))
                continue
            if lines:
                if self.compat:  # GDAL emits a group's lines by (length, space, tOffset)
                    lines = sorted(lines, key=lambda ln: (ln.length, ln.space or 0.0, ln.t_offset, ln.s_offset))
                for ln in lines:
                    if ln.length < 1e-9:
                        if self.compat:
                            continue
                        # a <line> of length 0 means a continuous line (ASAM): one strip
                        pieces.append(MarkPiece(max(g_s0 + ln.s_offset, g_start), g_end, ln.t_offset,
                                                ln.width if ln.width else width, mtype))
                        continue
                    w = ln.width if (ln.width is not None and ln.width > 0) else width
                    space = ln.space or 0.0
                    a = g_s0 + ln.s_offset
                    if not self.compat and g.s_raw < g_s0 and space > 0:
                        # keep the dash phase of a mark that started before this section
                        period = ln.length + space
                        a = g.s_raw + ln.s_offset
                        a += max(math.floor((g_start - a) / period), 0) * period
                        if a + ln.length <= g_start:
                            a += period
                    end_limit = s_end if self.compat else g_end
                    period = ln.length + space
                    if (g_end - a) / max(period, 1e-12) > MAX_SAMPLES:
                        raise TooManySamples(f"a road mark <line> of length {ln.length:g} would repeat "
                                             f"more than {MAX_SAMPLES} times")
                    if space < 1e-9 and not self.compat:
                        # space 0: a continuous line over the whole group (ASAM); libOpenDRIVE 0.6
                        # repeats the piece back to back, newer versions stop after one piece
                        if g_end > a:
                            pieces.append(MarkPiece(a, g_end, ln.t_offset, w, mtype))
                        continue
                    while a < g_end:
                        pieces.append(MarkPiece(a, min(end_limit, a + ln.length), ln.t_offset, w, mtype))
                        if period <= 0:
                            break
                        a += period
                continue
            if self.compat:
                pieces.append(MarkPiece(g_start, g_end, 0.0, width, mtype))
                continue
            pieces.extend(default_pattern(mtype, g_start, g_end, width))
        return [p for p in pieces if p.s1 > p.s0 or self.compat]

    def mark_mesh(self, index: int, lane: Lane, piece: MarkPiece):
        """Strip of the mark's width along the shifted outer border: a finisher giving (M, 3, 3)."""
        empty = lambda pts: np.empty((0, 3, 3))  # noqa: E731
        if piece.width < 1e-9:
            return empty
        s = self.border_samples(lane, piece.s0, piece.s1)
        if not self.compat:
            s = s[(s >= piece.s0) & (s <= piece.s1)]
        if len(s) < 2:
            return empty
        border = lane.outer_border(s)
        t_a = border + piece.width * 0.5 + piece.t
        t_b = t_a - piece.width
        # the lane's outer border line, widened by the mark's half width and offset
        reach = piece.width * 0.5 + abs(piece.t)
        lo, hi = border - reach, border + reach
        envelope = Envelope(np.concatenate([lo, lo]), np.concatenate([hi, hi]), lane.id, "RoadMark", piece)
        handle = self.request(index, np.concatenate([s, s]), np.concatenate([t_a, t_b]), envelope)
        n = len(s)
        return lambda pts: strip_triangles(pts[handle][:n], pts[handle][n:], flip=False)


def default_pattern(mark_type: str, s0: float, s1: float, width: float) -> list[MarkPiece]:
    """Pieces of a mark without <line> records: dashes for "broken", two strips for doubles."""
    kinds = [k for k in mark_type.lower().split() if k]
    if not kinds or kinds[0] in ("none",):
        return []
    if len(kinds) >= 2 and all(k in ("solid", "broken") for k in kinds[:2]):
        offsets = (width, -width)  # centres one width apart each side: a gap of one width
        kinds = kinds[:2]
    else:
        offsets = (0.0,)
        kinds = kinds[:1]
    pieces = []
    dash, gap = DEFAULT_BROKEN_PATTERN
    for kind, off in zip(kinds, offsets):
        if kind == "broken":
            a = s0
            while a < s1:
                pieces.append(MarkPiece(a, min(a + dash, s1), off, width, mark_type))
                a += dash + gap
        else:
            pieces.append(MarkPiece(s0, s1, off, width, mark_type))
    return pieces
