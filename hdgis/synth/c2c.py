"""Cloud-to-cloud distances between the sampling methods (thesis Table 5.1).

The C2C distance of a point of cloud A to cloud B is the distance to its
nearest neighbour in B (CloudCompare's C2C without local modelling). The
thesis reports one mean / standard deviation per pair of methods; here both
directions are computed (``A -> B`` and ``B -> A``) and the pair's figure is
the mean and standard deviation over the union of the two distance sets.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import geopandas as gpd
import numpy as np
from scipy.spatial import cKDTree

from hdgis.synth.config import SAMPLING_METHODS, SynthConfig
from hdgis.synth.sampler import sample

if TYPE_CHECKING:
    from hdgis.catalog import Catalog


@dataclass(frozen=True)
class C2CStats:
    """Distances (m) from the points of ``source`` to their nearest point in ``target``."""

    source: str
    target: str
    mean: float
    std: float
    n: int


def c2c_distances(source: np.ndarray, target: np.ndarray, workers: int = -1) -> np.ndarray:
    """Nearest-neighbour distance of each ``source`` point to the ``target`` cloud."""
    distance, _ = cKDTree(target).query(source, k=1, workers=workers)
    return distance


def c2c_table(layers: dict[str, gpd.GeoDataFrame], density: float = 100.0, seed: int = 0,
              methods: tuple[str, ...] = SAMPLING_METHODS, catalog: Catalog | str | Path | None = None,
              **config) -> dict[tuple[str, str], C2CStats]:
    """Table 5.1: C2C statistics between the clouds of every pair of ``methods``.

    Returns ``{(a, b): stats}`` for every ordered pair (``a -> b``: distances
    of a's points to b's cloud; the diagonal is 0). :func:`symmetric` pools
    the two directions of a pair; :func:`format_c2c_table` prints the table.
    ``config`` passes further :class:`SynthConfig` fields (``layers``, ...).
    """
    clouds = {m: sample(layers, SynthConfig(sampling=m, density=density, seed=seed, **config),
                        catalog).cloud.xyz for m in methods}
    table: dict[tuple[str, str], C2CStats] = {}
    for a in methods:
        for b in methods:
            d = np.zeros(len(clouds[a])) if a == b else c2c_distances(clouds[a], clouds[b])
            table[a, b] = C2CStats(a, b, float(d.mean()) if len(d) else 0.0,
                                   float(d.std()) if len(d) else 0.0, len(d))
    return table


def symmetric(table: dict[tuple[str, str], C2CStats], a: str, b: str) -> tuple[float, float]:
    """Mean and std over both directions of a pair (pooled from the directed figures)."""
    ab, ba = table[a, b], table[b, a]
    n = ab.n + ba.n
    if n == 0:
        return 0.0, 0.0
    mean = (ab.mean * ab.n + ba.mean * ba.n) / n
    second = ((ab.std ** 2 + ab.mean ** 2) * ab.n + (ba.std ** 2 + ba.mean ** 2) * ba.n) / n
    return mean, float(np.sqrt(max(second - mean ** 2, 0.0)))


def format_c2c_table(table: dict[tuple[str, str], C2CStats]) -> str:
    """The thesis' layout: rows and columns are methods, cells ``mean / std`` (m).

    Cells are the pooled two-way figures; the directed ones follow below.
    """
    methods = list(dict.fromkeys(a for a, _ in table))
    width = 17
    lines = ["C2C mean / std (m), both directions pooled",
             f"{'':<10}" + "".join(f"{m:>{width}}" for m in methods)]
    for a in methods:
        cells = []
        for b in methods:
            mean, std = (0.0, 0.0) if a == b else symmetric(table, a, b)
            cells.append(f"{mean:.4f} / {std:.4f}".rjust(width))
        lines.append(f"{a:<10}" + "".join(cells))
    lines.append("")
    lines.append("directed: source -> target  mean / std (m), points")
    for (a, b), s in table.items():
        if a != b:
            lines.append(f"  {a:>8} -> {b:<8} {s.mean:.4f} / {s.std:.4f}  n={s.n:,}")
    return "\n".join(lines)
