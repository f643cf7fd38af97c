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
    check_invertible(matrix, what)
    return tuple(map(tuple, matrix.tolist()))


#: Condition number of the linear (3x3) part above which a transform counts as singular:
#: its inverse (which registration and transfer take) would amplify rounding errors
#: beyond any use. The translation is left out: map coordinates of 10^6 m are fine.
MAX_CONDITION = 1e10


def check_invertible(matrix: np.ndarray, what: str) -> None:
    """Refuse a finite 4x4 ``matrix`` whose inverse does not exist or is meaningless.

    >>> check_invertible(np.eye(4), "transform")
    >>> try:
    ...     check_invertible(np.zeros((4, 4)), "T.json")
    ... except InputError as error:
    ...     print(error)
    T.json: the 4x4 matrix is singular (condition number inf); a transform must be invertible
    """
    with np.errstate(all="ignore"):
        condition = float(np.linalg.cond(matrix[:3, :3]))
    if not condition < MAX_CONDITION:  # NaN (all zero) too
        raise InputError(f"{what}: the 4x4 matrix is singular (condition number {condition:.3g}); "
                         "a transform must be invertible")
