"""4x4 rigid transforms: frozen config values, the one JSON reader, and applying one to points."""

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


#: The keys that may hold a forward transform, in the order they are looked for:
#: ``hdgis register``'s ``transform``, a simulated scan's ``matrix``, PDAL's ``composed``.
TRANSFORM_KEYS = ("transform", "matrix", "composed")


def read_transform(path, key: str | None = None) -> np.ndarray:
    """The forward 4x4 transform of a JSON file, read by explicit keys only.

    The file holds a bare 4x4 list, a flat list or string of 16 row-major numbers, or an
    object with one of :data:`TRANSFORM_KEYS` (the first present wins). ``key`` names the
    one key to read instead, dotted for a nested object (``"misregistration.matrix"``).
    Nothing else is guessed: a file holding only ``inverse`` is refused rather than read
    as the forward transform (inverting it silently would hide that the wrong file, or
    the wrong direction, was given); where ``matrix`` and ``inverse`` are both present
    they must agree.

    >>> import json, tempfile, pathlib
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "t.json"
    >>> _ = path.write_text(json.dumps({"composed": "1 0 0 5 0 1 0 0 0 0 1 0 0 0 0 1"}))
    >>> float(read_transform(path)[0, 3])
    5.0
    >>> _ = path.write_text(json.dumps({"inverse": np.eye(4).tolist()}))
    >>> read_transform(path)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    hdgis.errors.InputError: ...t.json: holds only 'inverse', not the forward transform (expected 'transform', 'matrix' or 'composed')
    """
    import json
    from pathlib import Path

    path = Path(path)
    try:
        doc = json.loads(path.read_text("utf-8"))
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise InputError(f"{path}: not a readable JSON transform: {error}") from None
    if key is not None:
        value, where = doc, key
        for part in key.split("."):
            if not isinstance(value, dict) or part not in value:
                raise InputError(f"{path}: has no '{key}'")
            value = value[part]
    elif isinstance(doc, dict):
        present = [k for k in TRANSFORM_KEYS if k in doc]
        if not present:
            if "inverse" in doc:
                raise InputError(f"{path}: holds only 'inverse', not the forward transform "
                                 "(expected 'transform', 'matrix' or 'composed')")
            raise InputError(f"{path}: holds no 4x4 transform (expected 'transform': [[4x4]], "
                             "'matrix': [[4x4]] or 'composed': '16 numbers')")
        where = present[0]
        value = doc[where]
    else:
        value, where = doc, "the file"
    matrix = _rigid4(value, path, where)
    if key is None and isinstance(doc, dict) and "inverse" in doc:
        inverse = _rigid4(doc["inverse"], path, "inverse")
        if not np.allclose(matrix @ inverse, np.eye(4), atol=1e-6):
            raise InputError(f"{path}: '{where}' and 'inverse' are not inverses of each other")
    return matrix


def _rigid4(value, path, where: str) -> np.ndarray:
    """``value`` (4x4 list, or 16 numbers as a list or string) as a 4x4 array, else InputError."""
    try:
        if isinstance(value, str):
            value = [float(v) for v in value.replace(",", " ").split()]
        matrix = np.asarray(value, dtype=np.float64).reshape(4, 4)
    except (TypeError, ValueError):
        raise InputError(f"{path}: '{where}' holds no 4x4 transform (expected [[4x4]] or "
                         "16 row-major numbers)") from None
    if not np.all(np.isfinite(matrix)) or not np.allclose(matrix[3], [0, 0, 0, 1]):
        raise InputError(f"{path}: '{where}' is not a finite 4x4 transform with last row 0 0 0 1")
    check_invertible(matrix, f"{path}: '{where}'")
    return matrix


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


#: Points from which :func:`apply_transform` splits the work over threads.
_PARALLEL_POINTS = 200_000


def apply_transform(xyz: np.ndarray, matrix: np.ndarray, offset=None) -> np.ndarray:
    """``matrix @ [xyz + offset, 1]`` for (N, 3) points, float64 (``offset``: a 3-vector, default none).

    Written out per row: a (N, 3) @ (3, 3) product takes numpy's slow small-matrix
    path, 2-50x slower than these sums of products, computed on contiguous copies of
    the columns, in place, in the order ``((x m0 + y m1) + z m2) + m3``. Large inputs
    (the label transfer maps every point of a 54 M point scan) are cut into blocks of
    rows computed side by side in threads (numpy releases the GIL): each point's
    arithmetic is the same.

    >>> apply_transform(np.array([[1.0, 2.0, 3.0]]), np.diag([2.0, 2.0, 2.0, 1.0]), offset=[1, 0, 0]).tolist()
    [[4.0, 4.0, 6.0]]
    """
    from hdgis._parallel import thread_count

    m = np.asarray(matrix, float)
    xyz = np.asarray(xyz, float)
    out = np.empty_like(xyz)
    add = np.zeros(3) if offset is None else np.asarray(offset, float)
    threads = thread_count() if len(xyz) >= _PARALLEL_POINTS else 1
    bounds = np.linspace(0, len(xyz), threads + 1).astype(int)

    def block(k: int) -> None:
        lo, hi = bounds[k], bounds[k + 1]
        part = xyz[lo:hi]
        columns = ([np.ascontiguousarray(part[:, j]) for j in range(3)] if offset is None else
                   [part[:, j] + float(add[j]) for j in range(3)])
        row, term = np.empty(hi - lo), np.empty(hi - lo)
        for i in range(3):
            np.multiply(columns[0], m[i, 0], out=row)
            row += np.multiply(columns[1], m[i, 1], out=term)
            row += np.multiply(columns[2], m[i, 2], out=term)
            row += m[i, 3]
            out[lo:hi, i] = row

    if threads == 1:
        block(0)
    else:
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(threads) as pool:
            list(pool.map(block, range(threads)))
    return out
