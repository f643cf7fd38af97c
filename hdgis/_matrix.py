"""4x4 rigid-transform values in frozen config objects."""

from __future__ import annotations

import numpy as np

from hdgis.errors import InputError

Matrix4 = tuple[tuple[float, ...], ...]


def frozen_matrix4(value, what: str) -> Matrix4:
    """``value`` as a nested tuple (hashable, immutable), refused unless a finite 4x4 matrix.

    >>> frozen_matrix4(np.eye(4), "transform")[3]
    (0.0, 0.0, 0.0, 1.0)
    """
    matrix = np.asarray(value, dtype=np.float64)
    if matrix.shape != (4, 4) or not np.all(np.isfinite(matrix)):
        raise InputError(f"{what} must be a finite 4x4 matrix")
    return tuple(map(tuple, matrix.tolist()))
