"""Tiny OpenDRIVE documents built in code, for tests, examples and notebooks.

>>> from hdgis.xodr import parse_xodr
>>> odr = parse_xodr(single_road(geometry='<line/>', length=100).encode())
>>> [road.id for road in odr.roads]
['1']
"""

from __future__ import annotations

__all__ = ["single_road", "lane_xml"]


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
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<OpenDRIVE>
  <header revMajor="1" revMinor="{rev_minor}" name="t" version="1">{geo}{header_extra}</header>
  <road name="r" length="{length}" id="1" junction="-1">
    <link/>
    <planView>
      <geometry s="0" x="{x}" y="{y}" hdg="{hdg}" length="{length}">{geometry}</geometry>
    </planView>
    <elevationProfile>{elevation}</elevationProfile>
    <lateralProfile>{lateral}</lateralProfile>
    <lanes>
      {lane_offset}
      <laneSection s="0">
        {left_xml}
        <center>{lane_xml(0, mark='<roadMark sOffset="0" type="broken" width="0.12"/>')}</center>
        {right_xml}
      </laneSection>
    </lanes>
    <objects>{objects}</objects>
    <signals>{signals}</signals>
    {road_extra}
  </road>
</OpenDRIVE>
"""
