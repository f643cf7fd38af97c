"""The known georeferencing error of a simulated scan, and its JSON sidecar.

Convention (column vectors, homogeneous map-CRS coordinates)::

    points_scan = T @ points_true        T = [[R, c + t - R c], [0, 0, 0, 1]]

i.e. the true points are rotated by ``R`` about the pivot ``c`` and then shifted
by ``t``. ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``. Undo it with ``inverse``.
``SCAN.laz`` gets ``SCAN.transform.json`` beside it.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from hdgis._atomic import atomic_output
from hdgis.errors import InputError

CONVENTION = ("points_scan = matrix @ points_true (homogeneous column vectors in the map CRS); "
              "matrix = [[R, pivot + translation - R @ pivot], [0, 0, 0, 1]], "
              "R = Rz(yaw) @ Ry(pitch) @ Rx(roll); points_true = inverse @ points_scan")


def rotation(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """``Rz(yaw) @ Ry(pitch) @ Rx(roll)`` from angles in degrees."""
    r, p, y = np.radians([roll, pitch, yaw])
    rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def rigid(translation, roll: float, pitch: float, yaw: float, pivot) -> np.ndarray:
    """The 4x4 matrix of the convention above."""
    rot = rotation(roll, pitch, yaw)
    pivot = np.asarray(pivot, float)
    matrix = np.eye(4)
    matrix[:3, :3] = rot
    matrix[:3, 3] = pivot + np.asarray(translation, float) - rot @ pivot
    return matrix


def random_misregistration(metres: float, degrees: float, pivot, rng: np.random.Generator) -> dict:
    """A random error of ``metres`` (mostly horizontal) and ``degrees`` (mostly heading).

    The translation has length ``metres``, its vertical part at most a quarter of
    it; the heading error is ``±degrees``, roll and pitch at most a tenth of it
    (a GNSS/INS survey is far better levelled than it is oriented).
    """
    direction = rng.normal(size=3) * [1.0, 1.0, 0.25]
    direction /= max(np.linalg.norm(direction), 1e-12)
    translation = direction * metres
    yaw = degrees * rng.choice([-1.0, 1.0])
    roll, pitch = rng.uniform(-0.1, 0.1, 2) * degrees
    return describe(rigid(translation, roll, pitch, yaw, pivot), translation, (roll, pitch, yaw), pivot)


def describe(matrix: np.ndarray, translation, angles, pivot) -> dict:
    roll, pitch, yaw = (float(a) for a in angles)
    return {
        "convention": CONVENTION,
        "matrix": np.asarray(matrix).tolist(),
        "inverse": np.linalg.inv(matrix).tolist(),
        "translation": [float(v) for v in translation],
        "rotation_deg": {"roll": roll, "pitch": pitch, "yaw": yaw},
        "pivot": [float(v) for v in pivot],
    }


def apply(matrix: np.ndarray, xyz: np.ndarray) -> np.ndarray:
    """``matrix @ [xyz, 1]`` for (N, 3) points.

    Written out per row: a (N, 3) @ (3, 3) product takes numpy's slow
    small-matrix path, 50x slower than these three fused lines.
    """
    m = np.asarray(matrix, float)
    xyz = np.asarray(xyz, float)
    out = np.empty_like(xyz)
    for i in range(3):
        out[:, i] = xyz[:, 0] * m[i, 0] + xyz[:, 1] * m[i, 1] + xyz[:, 2] * m[i, 2] + m[i, 3]
    return out


def transform_path(scan_path: str | Path) -> Path:
    """``SCAN.laz`` -> ``SCAN.transform.json``."""
    scan_path = Path(scan_path)
    return scan_path.with_name(scan_path.stem + ".transform.json")


def write_transform(path: str | Path, info: dict, overwrite: bool = False) -> Path:
    path = Path(path)
    with atomic_output(path, overwrite) as tmp:
        tmp.write_text(json.dumps(info, indent=2) + "\n", encoding="utf-8")
    return path


def read_transform(path: str | Path) -> np.ndarray:
    """The 4x4 ``matrix`` (points_scan = matrix @ points_true) of a transform sidecar."""
    path = Path(path)
    try:
        info = json.loads(path.read_text("utf-8"))
        matrix = np.asarray(info["matrix"], float)
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise InputError(f"{path}: not a transform file (expected JSON with a 4x4 'matrix'): {error}") from None
    if matrix.shape != (4, 4):
        raise InputError(f"{path}: 'matrix' must be 4x4, got shape {matrix.shape}")
    return matrix
