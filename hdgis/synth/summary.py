"""What one synthesis did, per layer and per class: the figures ``hdgis synth`` prints.

Apart from :mod:`hdgis.synth.sampler` because they are plain records (no geometry, no
sampling): a notebook can read them, and their table, without the sampler's machinery.

>>> s = SynthSummary({"Lane": LayerStats("Lane", degenerate=2)}, [ClassStats(11, "driving", 100, 4.0, 0.0)])
>>> print(s.table())
  id  class                points      area m2  volume m3
  11  driving                 100          4.0        0.0
      total                   100          4.0        0.0
Lane: 2 degenerate triangles skipped
"""

from __future__ import annotations

from dataclasses import dataclass, field

from hdgis.catalog import Catalog

__all__ = ["LayerStats", "ClassStats", "SynthSummary", "class_stats"]


@dataclass
class LayerStats:
    """What happened to one layer's triangles."""

    layer: str
    features: int = 0
    triangles: int = 0
    degenerate: int = 0        # zero-area or non-finite triangles, skipped
    unmapped: int = 0          # triangles of features no catalog rule matches, skipped
    unmapped_types: dict[str, int] = field(default_factory=dict)  # type -> features
    skipped: int = 0           # triangles left out on purpose (unpainted marks, surface treatments)
    area: float = 0.0          # m² sampled
    volume: float = 0.0        # m³ filled
    points: int = 0
    overlay_removed: int = 0   # lane points removed under marks/crosswalks/parking
    open_volumes: int = 0      # bodies of volumetric features that are not closed meshes


@dataclass
class ClassStats:
    """Points, sampled area and filled volume of one class."""

    class_id: int
    name: str
    points: int
    area: float
    volume: float


@dataclass
class SynthSummary:
    """Per-layer and per-class figures of one synthesis."""

    layers: dict[str, LayerStats]
    classes: list[ClassStats]

    @property
    def points(self) -> int:
        return sum(c.points for c in self.classes)

    @property
    def degenerate(self) -> int:
        return sum(s.degenerate for s in self.layers.values())

    @property
    def unmapped(self) -> int:
        return sum(s.unmapped for s in self.layers.values())

    def table(self) -> str:
        """A plain-text per-class table (what ``hdgis synth`` prints)."""
        lines = [f"{'id':>4}  {'class':<14} {'points':>12} {'area m2':>12} {'volume m3':>10}"]
        for c in self.classes:
            lines.append(f"{c.class_id:>4}  {c.name:<14} {c.points:>12,} {c.area:>12,.1f} {c.volume:>10,.1f}")
        total_area = sum(c.area for c in self.classes)
        total_volume = sum(c.volume for c in self.classes)
        lines.append(f"{'':>4}  {'total':<14} {self.points:>12,} {total_area:>12,.1f} {total_volume:>10,.1f}")
        notes = []
        for s in self.layers.values():
            if s.degenerate:
                notes.append(f"{s.layer}: {s.degenerate} degenerate triangles skipped")
            if s.unmapped:
                notes.append(f"{s.layer}: {s.unmapped} triangles of unmapped features skipped")
            if s.skipped:
                notes.append(f"{s.layer}: {s.skipped} triangles of unpainted marks or surface treatments left out")
            if s.overlay_removed:
                notes.append(f"{s.layer}: {s.overlay_removed:,} points under marks/overlays removed")
            if s.open_volumes:
                notes.append(f"{s.layer}: {s.open_volumes} bodies of volumetric objects not closed (surface only)")
        return "\n".join(lines + notes)


def class_stats(points: dict[int, int], catalog: Catalog, area: dict, vol: dict) -> list[ClassStats]:
    """One row per class met in any of the per-class point, area and volume tallies."""
    out = []
    for cid in sorted(set(points) | set(area) | set(vol)):
        cls = catalog.by_id.get(cid)
        out.append(ClassStats(cid, cls.name if cls else str(cid), points.get(cid, 0),
                              area.get(cid, 0.0), vol.get(cid, 0.0)))
    return out
