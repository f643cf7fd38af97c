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
from scipy.spatial.transform import Rotation

from hdgis._atomic import atomic_output
from hdgis._matrix import apply_transform
from hdgis._matrix import read_transform  # noqa: F401  (the one transform reader, re-exported)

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


def decompose(matrix: np.ndarray, pivot) -> tuple[np.ndarray, tuple[float, float, float]]:
    """The inverse of :func:`rigid`: (translation, (roll, pitch, yaw) in degrees) about ``pivot``."""
    matrix = np.asarray(matrix, float)
    pivot = np.asarray(pivot, float)
    rot = matrix[:3, :3]
    yaw, pitch, roll = Rotation.from_matrix(rot).as_euler("ZYX", degrees=True)
    return matrix[:3, 3] - pivot + rot @ pivot, (float(roll), float(pitch), float(yaw))


def observed_rigid_part(points: np.ndarray, displacement: np.ndarray, directions: np.ndarray,
                        weights: np.ndarray | None = None) -> np.ndarray:
    """The rigid motion that surfaces show of a displacement field, in least squares.

    Each observation is a point, its displacement and the one direction along which
    the point shows it: a surface its normal (a lift moves a road, not a pole; a shift
    along a wall moves nothing), road paint its outline's plan normal (a slide along a
    line moves nothing either; a dash's end shows it). Returns the 4x4 ``M`` fitting
    ``n . (M p - p) ~ n . d`` with the given ``weights`` (default all 1), about the
    weighted centroid; a motion nothing shows (along a straight street of road alone)
    is left out.
    """
    displacement = np.asarray(displacement, float)
    points = np.asarray(points, float)
    direction = np.asarray(directions, float)
    if len(points) < 6:
        return np.eye(4)
    weight = np.ones(len(points)) if weights is None else np.asarray(weights, float)
    centre = (points * weight[:, None]).sum(axis=0) / weight.sum()
    q = points - centre
    # n . (t + w x q) = n . t + w . (q x n): one row (n, q x n) per observation
    root = np.sqrt(weight)[:, None]
    jac = np.hstack([direction, np.cross(q, direction)]) * root
    target = np.einsum("ij,ij->i", direction, displacement) * root[:, 0]
    solution = np.linalg.lstsq(jac, target, rcond=1e-9)[0]
    return _turn_about(Rotation.from_rotvec(solution[3:]).as_matrix(), centre, solution[:3])


def _turn_about(rot: np.ndarray, centre: np.ndarray, shift: np.ndarray) -> np.ndarray:
    """The 4x4 of turning by ``rot`` about ``centre``, then shifting by ``shift``."""
    matrix = np.eye(4)
    matrix[:3, :3] = rot
    matrix[:3, 3] = centre + shift - rot @ centre
    return matrix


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


def apply(matrix: np.ndarray, xyz: np.ndarray, offset=None) -> np.ndarray:
    """``matrix @ [xyz + offset, 1]``: :func:`hdgis._matrix.apply_transform` in this module's argument order."""
    return apply_transform(xyz, matrix, offset)


def transform_path(scan_path: str | Path) -> Path:
    """``SCAN.laz`` -> ``SCAN.transform.json``."""
    scan_path = Path(scan_path)
    return scan_path.with_name(scan_path.stem + ".transform.json")


def write_transform(path: str | Path, info: dict, overwrite: bool = False) -> Path:
    path = Path(path)
    with atomic_output(path, overwrite) as tmp:
        tmp.write_text(json.dumps(info, indent=2) + "\n", encoding="utf-8")
    return path
