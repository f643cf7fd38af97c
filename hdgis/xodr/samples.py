"""Tiny OpenDRIVE documents built in code, for tests, examples and notebooks.

>>> from hdgis.xodr import parse_xodr
>>> odr = parse_xodr(single_road(geometry='<line/>', length=100).encode())
>>> [road.id for road in odr.roads]
['1']
"""

from __future__ import annotations

__all__ = ["single_road", "lane_xml", "sectioned_road", "survey_street"]


def lane_xml(lane_id: int, width: float = 3.5, *, lane_type: str = "driving", extra: str = "",
             mark: str | None = '<roadMark sOffset="0" type="solid" width="0.12"/>') -> str:
    """One ``<lane>`` with a constant width (lane 0 gets no width)."""
    width_xml = "" if lane_id == 0 else f'<width sOffset="0" a="{width}" b="0" c="0" d="0"/>'
    return (f'<lane id="{lane_id}" type="{lane_type}" level="false"><link/>{width_xml}'
            f'{mark or ""}{extra}</lane>')


def single_road(*, geometry: str, length: float, x: float = 0.0, y: float = 0.0, hdg: float = 0.0,
                left: list[str] | None = None, right: list[str] | None = None,
                elevation: str = "", lateral: str = "", lane_offset: str = "",
                objects: str = "", signals: str = "", header_extra: str = "",
                geo_reference: str | None = "+proj=utm +zone=32 +ellps=GRS80 +units=m +no_defs",
                road_extra: str = "", rev_minor: int = 6) -> str:
    """An OpenDRIVE document with one road (id "1") of one planView geometry.

    ``left``/``right`` are lists of ``<lane>`` XML (default: one 3.5 m lane each side).
    """
    left = [lane_xml(1)] if left is None else left
    right = [lane_xml(-1)] if right is None else right
    geo = f"<geoReference><![CDATA[{geo_reference}]]></geoReference>" if geo_reference else ""
    left_xml = f"<left>{''.join(left)}</left>" if left else ""
    right_xml = f"<right>{''.join(right)}</right>" if right else ""
    lanes = (f"""
      {lane_offset}
      <laneSection s="0">
        {left_xml}
        <center>{lane_xml(0, mark='<roadMark sOffset="0" type="broken" width="0.12"/>')}</center>
        {right_xml}
      </laneSection>
    """)
    tail = f"""
    <objects>{objects}</objects>
    <signals>{signals}</signals>
    {road_extra}"""
    return _document(rev_minor, f'>{geo}{header_extra}</header>', length, x, y, hdg, geometry, elevation,
                     lateral, lanes, tail)


def sectioned_road(*, geometry: str, length: float, sections: list[tuple[float, list[str], list[str]]],
                   elevation: str = "", lateral: str = "", x: float = 0.0, y: float = 0.0,
                   hdg: float = 0.0, rev_minor: int = 4) -> str:
    """An OpenDRIVE document with one road (id "1") of many lane sections.

    ``sections`` lists ``(s0, left lanes, right lanes)``, each lane as ``<lane>`` XML; lane 0
    (with a solid mark) is added to every section.

    >>> from hdgis.xodr import parse_xodr
    >>> doc = sectioned_road(geometry="<line/>", length=10.0,
    ...                      sections=[(0.0, [], [lane_xml(-1)]), (0.2, [], [lane_xml(-1, 3.0)])])
    >>> [sec.s0 for sec in parse_xodr(doc.encode()).roads[0].sections]
    [0.0, 0.2]
    """
    centre = lane_xml(0, mark='<roadMark sOffset="0" type="solid" width="0.12"/>')
    secs = []
    for s0, left, right in sections:
        left_xml = f"<left>{''.join(left)}</left>" if left else ""
        right_xml = f"<right>{''.join(right)}</right>" if right else ""
        secs.append(f'<laneSection s="{s0!r}">{left_xml}<center>{centre}</center>{right_xml}</laneSection>')
    return _document(rev_minor, "/>", repr(length), repr(x), repr(y), repr(hdg), geometry, elevation,
                     lateral, "".join(secs), "")


def survey_street() -> str:
    """A survey-style street: the construct that once put curb vertices 1e10 m off the map.

    OpenDRIVE 1.4, a paramPoly3 reference line, lane sections of 0.1-0.3 m after 1234 m of
    road, a border and a sidewalk lane whose widths start at exactly 0 at each section start,
    ``level="true"`` lanes whose inner and outer heights differ, curb marks on both.

    >>> from hdgis.xodr import parse_xodr
    >>> road = parse_xodr(survey_street().encode()).roads[0]
    >>> len(road.sections), road.sections[1].lanes[-2].type
    (9, 'border')
    """
    curb = '<roadMark sOffset="0" type="curb" width="0.15"/>'

    def lane(lane_id: int, width: str, lane_type: str, level: bool, extra: str) -> str:
        return (f'<lane id="{lane_id}" type="{lane_type}" level="{str(level).lower()}"><link/>'
                f'<width sOffset="0" {width}/>{extra}</lane>')

    def right(border: str, sidewalk: str) -> list[str]:
        return [lane(-1, 'a="3.0" b="0" c="0" d="0"', "driving", False,
                     '<roadMark sOffset="0" type="solid" width="0.12"/>'),
                lane(-2, border, "border", True, curb + '<height sOffset="0" inner="0.0" outer="0.15"/>'),
                lane(-3, sidewalk, "sidewalk", True, curb + '<height sOffset="0" inner="0.15" outer="0.17"/>')]

    lengths = (1234.567, 0.2, 0.1, 0.3, 0.15, 0.25, 0.13, 0.27, 20.0)
    starts = [sum(lengths[:i]) for i in range(len(lengths))]
    length = sum(lengths)
    geometry = (f'<paramPoly3 aU="0" bU="{length!r}" cU="0" dU="0" aV="0" bV="0" cV="2" dV="-1" '
                'pRange="normalized"/>')
    first = (0.0, [], right('a="0.2" b="0" c="0" d="0"', 'a="0.1" b="0" c="0" d="0"'))
    short = [(s0, [], right('a="0" b="0.8" c="0" d="0"', 'a="0" b="0.3" c="0" d="0"')) for s0 in starts[1:]]
    return sectioned_road(geometry=geometry, length=length, sections=[first] + short,
                          elevation='<elevation s="0" a="10" b="0.02" c="0" d="0"/>',
                          lateral='<superelevation s="0" a="0.03" b="0" c="0" d="0"/>',
                          x=100.0, y=200.0, hdg=0.3)


def _document(rev_minor, header_end: str, length, x, y, hdg, geometry: str, elevation: str, lateral: str,
              lanes: str, tail: str) -> str:
    """The one-road OpenDRIVE document both builders above write."""
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<OpenDRIVE>
  <header revMajor="1" revMinor="{rev_minor}" name="t" version="1"{header_end}
  <road name="r" length="{length}" id="1" junction="-1">
    <link/>
    <planView>
      <geometry s="0" x="{x}" y="{y}" hdg="{hdg}" length="{length}">{geometry}</geometry>
    </planView>
    <elevationProfile>{elevation}</elevationProfile>
    <lateralProfile>{lateral}</lateralProfile>
    <lanes>{lanes}</lanes>{tail}
  </road>
</OpenDRIVE>
"""
