"""What a QA check reports: :class:`Finding`, the tolerances, and the :class:`QaReport`.

A finding names its check (``id``), its severity, the features concerned (road, lane,
s), the value measured and the tolerance it broke, and where it is (x, y in the map's
coordinates, header ``<offset>`` applied), so that a map maker can jump to it in QGIS.

>>> f = Finding("road.link.gap", "error", "reference lines 0.200 m apart", road="2",
...             value=0.2, tolerance=0.01, x=1.0, y=2.0)
>>> report = QaReport("map.xodr", [f])
>>> report.errors, report.counts()
(1, {'road.link.gap': 1})
"""

from __future__ import annotations

import html
import math
from collections import Counter
from dataclasses import dataclass, field

__all__ = ["Finding", "Tolerances", "QaReport", "CHECKS", "FINDINGS_FIELDS"]


@dataclass(frozen=True)
class Tolerances:
    """Position (m) and heading (rad) tolerances: ASAM's OpenDRIVE checker uses the same."""

    position: float = 0.01
    heading: float = 0.001


#: Every check id with its severity and what it means (the README's table is this one).
CHECKS: dict[str, tuple[str, str]] = {
    "road.planview.gap": ("error", "consecutive <geometry> pieces of a road do not meet"),
    "road.planview.kink": ("error", "consecutive <geometry> pieces of a road meet at an angle"),
    "road.length": ("error", "road length differs from the sum of its <geometry> lengths"),
    "road.link.gap": ("error", "centre lines (reference line + laneOffset) of linked roads do not meet (links, junctions)"),
    "road.link.kink": ("error", "centre lines of linked roads meet at an angle"),
    "lane.link.gap": ("error", "borders of linked lanes do not meet (across lane sections, links, junctions)"),
    "lane.link.kink": ("warning", "borders of linked lanes meet at an angle"),
    "lane.overlap": ("error", "a lane's outer border crosses its inner one (negative width: overlaps its neighbour)"),
    "lane.width.zero": ("error", "a lane has zero width where it links to another lane"),
    "link.missing_road": ("error", "a link or connection names a road or junction that does not exist"),
    "link.missing_lane": ("error", "a lane link names a lane that does not exist at the linked end"),
    "link.one_way": ("error", "a road or lane link that the linked element does not return"),
    "schema.value": ("error", "an attribute is missing, not a number, or out of its range"),
    "schema.structure": ("error", "an element is missing, duplicated or out of order"),
    "reader.warning": ("warning", "the OpenDRIVE reader ignored or repaired something"),
}

#: Fields of the findings layer (GeoPackage ``QaFinding``), numpy dtype names.
FINDINGS_FIELDS = {"CheckID": "object", "Severity": "object", "RoadID": "object", "LaneID": "object",
                   "S": "float64", "Value": "float64", "Tolerance": "float64", "Message": "object"}


@dataclass(frozen=True)
class Finding:
    """One defect: check id, severity, message, features concerned and location."""

    id: str
    severity: str
    message: str
    road: str | None = None
    lane: str | None = None
    s: float = math.nan
    value: float = math.nan
    tolerance: float = math.nan
    x: float = math.nan
    y: float = math.nan

    def row(self) -> dict:
        return {"CheckID": self.id, "Severity": self.severity, "RoadID": self.road, "LaneID": self.lane,
                "S": self.s, "Value": self.value, "Tolerance": self.tolerance, "Message": self.message}


@dataclass
class QaReport:
    """All findings of one map, sorted by severity, check and feature."""

    path: str
    findings: list[Finding]
    crs: object = None
    stats: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.findings = sorted(self.findings, key=lambda f: (f.severity != "error", f.id, str(f.road),
                                                             str(f.lane), f.s))

    @property
    def errors(self) -> int:
        return sum(f.severity == "error" for f in self.findings)

    @property
    def warnings(self) -> int:
        return sum(f.severity == "warning" for f in self.findings)

    def counts(self, severity: str | None = None) -> dict[str, int]:
        """Findings per check id (of one severity, or all)."""
        return dict(Counter(f.id for f in self.findings if severity in (None, f.severity)))

    def to_text(self, limit: int = 50) -> str:
        """A terminal summary: counts per check, then the first ``limit`` findings."""
        lines = [f"{self.path}: {self.errors} error(s), {self.warnings} warning(s)"]
        for check, n in sorted(self.counts().items()):
            lines.append(f"  {check:<20} {CHECKS[check][0]:<8} {n}")
        for f in self.findings[:limit]:
            where = ", ".join(p for p in (f"road {f.road}" if f.road else "", f"lane {f.lane}" if f.lane else "",
                                          f"s={f.s:.3f}" if math.isfinite(f.s) else "") if p)
            lines.append(f"{f.severity}: {f.id}: {where}: {f.message}")
        if len(self.findings) > limit:
            lines.append(f"... {len(self.findings) - limit} more (see the findings layer)")
        return "\n".join(lines)

    def to_html(self) -> str:
        """A standalone HTML report: the check table and every finding."""
        esc = html.escape
        rows = "".join(f"<tr><td>{esc(k)}</td><td>{CHECKS[k][0]}</td><td>{n}</td><td>{esc(CHECKS[k][1])}</td></tr>"
                       for k, n in sorted(self.counts().items()))
        items = "".join(
            f"<tr><td>{esc(f.severity)}</td><td>{esc(f.id)}</td><td>{esc(f.road or '')}</td>"
            f"<td>{esc(f.lane or '')}</td><td>{'' if math.isnan(f.s) else f'{f.s:.3f}'}</td>"
            f"<td>{'' if math.isnan(f.value) else f'{f.value:.4g}'}</td><td>{esc(f.message)}</td></tr>"
            for f in self.findings)
        return ("<!doctype html><meta charset='utf-8'><title>hdgis qa</title>"
                "<style>table{border-collapse:collapse}td,th{border:1px solid #999;padding:2px 6px}</style>"
                f"<h1>hdgis qa: {esc(self.path)}</h1><p>{self.errors} error(s), {self.warnings} warning(s)</p>"
                "<table><tr><th>check</th><th>severity</th><th>findings</th><th>meaning</th></tr>"
                f"{rows}</table><h2>Findings</h2><table><tr><th>severity</th><th>check</th><th>road</th>"
                f"<th>lane</th><th>s</th><th>value</th><th>message</th></tr>{items}</table>")
