"""Voxel grids shared by registration, simulation and the PDAL stages: keys and decimation.

>>> xyz = np.array([[0.1, 0, 0], [0.2, 0, 0], [1.5, 0, 0]])
>>> voxel_decimate(xyz, 1.0).tolist()
[0, 2]
>>> voxel_keys(np.array([[1, 0, 0], [0, 5, 0], [1, 0, 0]])).tolist()
[6, 5, 6]
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def voxel_keys(index: np.ndarray | Sequence[np.ndarray]) -> np.ndarray:
    """One sortable key per row of integer voxel indices, ordered like the rows
    (lexicographically); a single int64 when the grid allows (1-D unique is fast).

    ``index`` is (N, 3), or its three columns as separate int64 arrays: those are then
    shifted and combined in place, so that no (N, 3) temporary is made (50 M point scans).
    """
    if isinstance(index, np.ndarray):
        columns = [index[:, axis] - index[:, axis].min() for axis in range(index.shape[1])]
    else:
        columns = list(index)
        for column in columns:
            column -= column.min()
    span = [int(c.max()) + 1 for c in columns]
    if float(np.prod(np.array(span, np.float64))) < 2.0 ** 62:
        key = columns[0]
        for column, size in zip(columns[1:], span[1:]):
            key *= size
            key += column
        return key
    # astronomically large extents: the rank of each row (slower, exact)
    return np.unique(np.column_stack(columns), axis=0, return_inverse=True)[1].ravel()


def voxel_decimate(xyz: np.ndarray, voxel: float, origin: np.ndarray | None = None) -> np.ndarray:
    """Indices of one real point per occupied voxel (the first in input order), ascending.

    Voxels are ``floor((xyz - origin) / voxel)``, ``origin`` the points' minimum corner
    unless given. Keeping real points (rather than voxel centroids) keeps the sensor noise
    honest and lets every kept point carry its attributes (classes) along.

    >>> voxel_decimate(np.array([[0.1, 0, 0], [0.2, 0, 0], [1.5, 0, 0]]), 1.0).tolist()
    [0, 2]
    """
    import pandas as pd  # (a geopandas dependency) its hash table finds first occurrences

    xyz = np.asarray(xyz, dtype=np.float64)
    if len(xyz) == 0:
        return np.zeros(0, np.int64)
    origin = xyz.min(axis=0) if origin is None else np.asarray(origin, dtype=np.float64)
    # voxel indices one axis at a time: no (N, 3) float temporaries on 50 M point scans
    cells = []
    for axis in range(3):
        scaled = xyz[:, axis] - origin[axis]
        scaled /= voxel
        np.floor(scaled, out=scaled)
        cells.append(scaled.astype(np.int64))
        del scaled
    # hashing, not sorting: the first point of each voxel, in input order
    return np.flatnonzero(~pd.Series(voxel_keys(cells), copy=False).duplicated().to_numpy())
