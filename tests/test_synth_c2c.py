"""Cloud-to-cloud distances between the sampling methods (thesis Table 5.1)."""

from __future__ import annotations

import numpy as np
import pytest

from hdgis.synth import SAMPLING_METHODS, c2c_distances, c2c_table, format_c2c_table, symmetric
from synth_helpers import small_map


def test_c2c_distances_are_nearest_neighbour_distances():
    target = np.array([[0, 0, 0], [10, 0, 0]], float)
    source = np.array([[1, 0, 0], [7, 0, 0], [10, 0, 3]], float)
    np.testing.assert_allclose(c2c_distances(source, target), [1, 3, 3])


def test_c2c_table_of_the_three_methods():
    table = c2c_table(small_map(), density=50.0, seed=0, volume_density=0.0)
    assert set(table) == {(a, b) for a in SAMPLING_METHODS for b in SAMPLING_METHODS}
    spacing = 1 / np.sqrt(50.0)
    for (a, b), stats in table.items():
        if a == b:
            assert stats.mean == 0.0
        else:
            # Two clouds on the same surfaces: distances of the order of the spacing.
            assert 0.1 * spacing < stats.mean < 2 * spacing, (a, b, stats)
    mean, std = symmetric(table, "uniform", "random")
    assert mean == pytest.approx(symmetric(table, "random", "uniform")[0])
    ab, ba = table["uniform", "random"], table["random", "uniform"]
    assert min(ab.mean, ba.mean) <= mean <= max(ab.mean, ba.mean) and std > 0
    text = format_c2c_table(table)
    assert "gaussian" in text and f"{mean:.4f} / {std:.4f}" in text
