"""Small OpenDRIVE maps with defects made on purpose: what each QA check must find.

Two straight roads, 1 ("A", two lane sections) and 2 ("B"), A's end linked to B's start
(integer ids: ASAM's checker skips roads with other ids); each
keyword of :func:`make_map` adds one defect. :data:`DEFECTS` names them with the check
id that must find them, and nothing else (the tests and ``bench/qa_vs_asam.py`` use it).

>>> from hdgis.qa import check_map
>>> import pathlib, tempfile
>>> path = pathlib.Path(tempfile.mkdtemp()) / "gap.xodr"
>>> _ = path.write_text(make_map(b_x=100.3))
>>> check_map(path).counts()
{'road.link.gap': 1}
"""

from __future__ import annotations

__all__ = ["make_map", "DEFECTS", "KINK"]

_HEADER = '<?xml version="1.0"?>\n<OpenDRIVE><header revMajor="1" revMinor="{minor}"/>\n'


def _lane(lane_id: int, widths: list[tuple], pred: int | None = None, succ: int | None = None) -> str:
    link = "".join(f'<{tag} id="{v}"/>' for tag, v in (("predecessor", pred), ("successor", succ)) if v)
    recs = "".join(f'<width sOffset="{r[0]}" a="{r[1]}" b="{r[2] if len(r) > 2 else 0}" '
                   f'c="{r[3] if len(r) > 3 else 0}" d="{r[4] if len(r) > 4 else 0}"/>' for r in widths)
    return f'<lane id="{lane_id}" type="driving"><link>{link}</link>{recs}</lane>'


def _road(rid: str, x: float, hdg: float, links: str, sections: list[tuple[float, str, str]]) -> str:
    secs = "".join(f'<laneSection s="{s}"><left>{left}</left><center><lane id="0" type="none"/></center>'
                   f'<right>{right}</right></laneSection>' for s, left, right in sections)
    return (f'<road id="{rid}" length="100" junction="-1"><link>{links}</link><planView>'
            f'<geometry s="0" x="{x}" y="0" hdg="{hdg}" length="100"><line/></geometry></planView>'
            f'<lanes>{secs}</lanes></road>\n')


def make_map(*, b_x: float = 100.0, b_hdg: float = 0.0, b_lane1: float = 3.5, a_dip: bool = False,
             b_succ: str = "", b_pred: bool = True, zero_lane: bool = False, minor: int = 6) -> str:
    """Two straight roads A (two lane sections) and B, A's end linked to B's start."""
    right2 = [(0, 2.0)]
    if a_dip:  # lane -2 narrows to -0.5 m and back, smoothly: it overlaps lane -1 in between
        right2 = [(0, 2.0), (10, 2.0, 0, -7.5 / 400, 5 / 8000), (30, -0.5, 0, 7.5 / 400, -5 / 8000), (50, 2.0)]
    extra_a = _lane(-3, [(0, 0.0)], succ=-3) if zero_lane else ""
    extra_b = _lane(-3, [(0, 0.0, 0, 0.001)], pred=-3) if zero_lane else ""
    a = _road("1", 0.0, 0.0, '<successor elementType="road" elementId="2" contactPoint="start"/>', [
        (0, _lane(1, [(0, 3.5)], succ=1), _lane(-1, [(0, 3.5)], succ=-1) + _lane(-2, [(0, 2.0)], succ=-2)),
        (40, _lane(1, [(0, 3.5)], pred=1, succ=1),
         _lane(-1, [(0, 3.5)], pred=-1, succ=-1) + _lane(-2, right2, pred=-2, succ=-2) + extra_a)])
    links = ('<predecessor elementType="road" elementId="1" contactPoint="end"/>' if b_pred else "") + b_succ
    b = _road("2", b_x, b_hdg, links, [
        (0, _lane(1, [(0, 3.5)], pred=1), _lane(-1, [(0, b_lane1)], pred=-1) + _lane(-2, [(0, 2.0)], pred=-2)
         + extra_b)])
    return _HEADER.format(minor=minor) + a + b + "</OpenDRIVE>\n"



#: Road B rotated about its start by 0.002 rad: a kink of 0.002 rad.
KINK = dict(b_x=100.0, b_hdg=0.002)

#: defect -> (make_map keywords, the check id that must find it, its road, its lane).
DEFECTS: dict[str, tuple[dict, str, str, str | None]] = {
    "gap between roads (B 0.3 m further on)": (dict(b_x=100.3), "road.link.gap", "1", None),
    "gap across the link (B's lane -1 0.2 m narrower)": (dict(b_lane1=3.3), "lane.link.gap", "1", "-1"),
    "overlap (A's lane -2 narrows to -0.5 m)": (dict(a_dip=True), "lane.overlap", "1", "-2"),
    "broken link (B's successor is a missing road)": (
        dict(b_succ='<successor elementType="road" elementId="3" contactPoint="start"/>'),
        "link.missing_road", "2", None),
    "one-way link (B does not link back to A)": (dict(b_pred=False), "link.one_way", "1", None),
    "kink (B turned by 0.002 rad)": (KINK, "road.link.kink", "1", None),
    "zero-width lane with links": (dict(zero_lane=True), "lane.width.zero", "1", "-3"),
}
