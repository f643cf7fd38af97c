"""Rasterising points: colours, orthographic views and a z-buffer, all numpy."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hdgis.catalog import Catalog, load_catalog
from hdgis.errors import InputError
from hdgis.lasio import PointCloud

#: Background of the rasters (dark, so that white road marks show).
BACKGROUND = (30, 30, 30)
#: Dimensions whose values are hdgis class ids, coloured by the catalog.
CLASS_DIMS = ("class_id", "truth", "prediction")
#: Points projected per chunk.
_CHUNK = 1 << 21
#: View name -> (azimuth about z, tilt away from vertical), degrees.
VIEWS = {"top": (0.0, 0.0), "oblique": (-30.0, 55.0)}


@dataclass(frozen=True)
class Colouring:
    """Per-point RGB and the legend that explains it."""

    rgb: np.ndarray                               # (N, 3) uint8
    legend: list[tuple[str, tuple[int, int, int]]]  # (label, colour) per legend entry
    caption: str


def colour_points(cloud: PointCloud, color_by: str = "class",
                  catalog: Catalog | None = None) -> Colouring:
    """Colours of the points by class (catalog), intensity (grey ramp) or any dimension.

    ``class`` uses ``class_id`` (or ``Classification`` mapped back through the
    catalog's ASPRS codes); ``truth``/``prediction``/``class_id`` are class ids
    too; ``classification`` maps ASPRS codes back to classes; ``intensity`` is
    a 2–98 percentile grey ramp; ``z`` and other dimensions get a viridis ramp.
    """
    catalog = catalog or load_catalog()
    name = color_by
    if name == "class":
        name = "class_id" if "class_id" in cloud.dims else "classification"
    if name in CLASS_DIMS or name == "classification":
        if name not in cloud.dims:
            raise InputError(f"cannot colour by {color_by!r}: the cloud has no {name!r} dimension "
                             f"(has: {', '.join(sorted(cloud.dims)) or 'none'})")
        ids = np.asarray(cloud.dims[name]).astype(np.int64)
        if name == "classification":
            ids = catalog.class_of_asprs(ids)
        present = _present(ids)
        legend = [(catalog.by_id[i].name if i in catalog.by_id else str(i),
                   tuple(int(v) for v in catalog.rgb(np.array([i]))[0])) for i in present]
        return Colouring(catalog.rgb(ids), legend, f"by {name}")
    if name == "z":
        values = cloud.xyz[:, 2]
    elif name in cloud.dims:
        values = np.asarray(cloud.dims[name], dtype=np.float64)
    else:
        raise InputError(f"cannot colour by {color_by!r}: not a dimension of the cloud "
                         f"(has: {', '.join(sorted(cloud.dims)) or 'none'}, z)")
    lo, hi = np.percentile(values, [2, 98]) if len(values) else (0.0, 1.0)
    scaled = np.clip((values - lo) / (hi - lo if hi > lo else 1.0), 0.0, 1.0)
    if name == "intensity":
        grey = (40 + 215 * scaled).astype(np.uint8)
        rgb = np.repeat(grey[:, None], 3, axis=1)
        ramp = [(f"{lo:.4g}", (40, 40, 40)), (f"{hi:.4g}", (255, 255, 255))]
    else:
        from matplotlib import colormaps

        table = (colormaps["viridis"](np.linspace(0, 1, 256))[:, :3] * 255).astype(np.uint8)
        rgb = table[(scaled * 255).astype(np.int64)]
        ramp = [(f"{lo:.4g}", tuple(int(v) for v in table[0])),
                (f"{hi:.4g}", tuple(int(v) for v in table[-1]))]
    return Colouring(rgb, ramp, f"by {name} (2–98 % ramp)")


def rasterise(xyz: np.ndarray, rgb: np.ndarray, view: str = "top", width: int = 1200,
              bounds: tuple[float, float, float, float] | None = None,
              point_size: int | None = None, shade: bool = True) -> np.ndarray:
    """An ``(H, width, 3)`` uint8 image of the points seen from ``view``.

    Each pixel shows its point nearest to the viewer (z-buffer). ``bounds``
    (u_min, u_max, v_min, v_max in view coordinates, from :func:`view_bounds`)
    fixes the frame, so that several clouds can share it. ``point_size``
    (pixels) splats sparse clouds; by default it grows when there are fewer
    points than pixels. ``shade`` darkens depth discontinuities (eye-dome
    lighting), which gives objects their outline.
    """
    if bounds is None:
        bounds = view_bounds([xyz], view)
    u0, u1, v0, v1 = bounds
    scale = (width - 1) / max(u1 - u0, 1e-9)
    height = int(np.clip(np.ceil((v1 - v0) * scale) + 1, 1, 4 * width))
    if point_size is None:
        per_pixel = len(xyz) / max(width * height, 1)
        point_size = 1 if per_pixel >= 0.5 else (2 if per_pixel >= 0.1 else 3)
    depth = np.full(width * height, -np.inf)
    offsets = [(dx, dy) for dx in range(point_size) for dy in range(point_size)]
    # Pass 1: the nearest depth per pixel; pass 2: the colours of the winners.
    for lo in range(0, len(xyz), _CHUNK):
        for key, d, _ in _pixels(xyz[lo:lo + _CHUNK], view, bounds, scale, width, height, offsets):
            np.maximum.at(depth, key, d)
    image = np.empty((width * height, 3), np.uint8)
    image[:] = BACKGROUND
    for lo in range(0, len(xyz), _CHUNK):
        for key, d, keep in _pixels(xyz[lo:lo + _CHUNK], view, bounds, scale, width, height, offsets):
            win = d >= depth[key]
            image[key[win]] = rgb[lo:lo + _CHUNK][keep][win]
    image = image.reshape(height, width, 3)
    depth = depth.reshape(height, width)
    for _ in range(2):  # pixels between lattice points: borrow the nearest neighbour
        image, depth = _fill_holes(image, depth)
    if shade:
        image = _eye_dome(image, depth, scale)
    return image


def view_bounds(clouds: Sequence[np.ndarray], view: str) -> tuple[float, float, float, float]:
    """The frame (u_min, u_max, v_min, v_max) holding every cloud in ``view``."""
    boxes = []
    for xyz in clouds:
        if len(xyz):
            # column by column: a reduction along axis 0 of an (N, 3) array is 6x slower
            low = [xyz[:, j].min() for j in range(3)]
            high = [xyz[:, j].max() for j in range(3)]
            corners = np.array(np.meshgrid(*zip(low, high))).T.reshape(-1, 3)
            u, v, _ = _project(corners, view)
            boxes.append((u.min(), u.max(), v.min(), v.max()))
    if not boxes:
        return (0.0, 1.0, 0.0, 1.0)
    b = np.array(boxes)
    return float(b[:, 0].min()), float(b[:, 1].max()), float(b[:, 2].min()), float(b[:, 3].max())


# ---- helpers ------------------------------------------------------------------

def _present(ids: np.ndarray) -> list[int]:
    """The distinct class ids, ascending (a count per id where they span a small range)."""
    if not len(ids):
        return []
    low, high = int(ids.min()), int(ids.max())
    if high - low > 1 << 16:
        return np.unique(ids).tolist()
    return (np.flatnonzero(np.bincount(ids - low)) + low).tolist()


def check_view(view: str) -> str:
    if view not in VIEWS:
        raise InputError(f"unknown view {view!r}; views are {', '.join(VIEWS)}")
    return view


def _project(xyz: np.ndarray, view: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """View coordinates: u right, v up on screen, depth growing toward the viewer."""
    azimuth, tilt = (np.radians(a) for a in VIEWS[view])
    ca, sa, ct, st = np.cos(azimuth), np.sin(azimuth), np.cos(tilt), np.sin(tilt)
    x, y, z = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    u = ca * x - sa * y
    w = sa * x + ca * y          # northing after the azimuth turn
    # Tilt the camera down from the south: height moves things up the screen,
    # and what lies further north is further away.
    return u, ct * w + st * z, -st * w + ct * z


def _pixels(xyz, view, bounds, scale, width, height, offsets):
    u, v, d = _project(xyz, view)
    px = ((u - bounds[0]) * scale).astype(np.int64)
    py = ((bounds[3] - v) * scale).astype(np.int64)
    for dx, dy in offsets:
        x = px + dx if dx else px
        y = py + dy if dy else py
        keep = (x >= 0) & (x < width) & (y >= 0) & (y < height)
        if keep.all():  # the usual case (a frame fitted to the cloud): no copies
            key = y * width
            key += x
            yield key, d, slice(None)
        else:
            yield (y[keep] * width + x[keep]), d[keep], keep


def _fill_holes(image: np.ndarray, depth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fill empty pixels that have at least 3 of 4 filled neighbours (the nearest one wins).

    An even lattice seen at about one point per pixel leaves such pinholes
    (moiré); real gaps, wider than a pixel, stay empty.
    """
    empty = ~np.isfinite(depth)
    padded = np.pad(depth, 1, constant_values=-np.inf)
    neighbours = np.stack([padded[:-2, 1:-1], padded[2:, 1:-1], padded[1:-1, :-2], padded[1:-1, 2:]])
    filled = np.isfinite(neighbours).sum(axis=0)
    holes = empty & (filled >= 3)
    if not holes.any():
        return image, depth
    best = np.argmax(neighbours, axis=0)
    rows, cols = np.nonzero(holes)
    k = best[rows, cols]
    src_r = rows + np.array([-1, 1, 0, 0])[k]
    src_c = cols + np.array([0, 0, -1, 1])[k]
    image = image.copy()
    depth = depth.copy()
    image[rows, cols] = image[src_r, src_c]
    depth[rows, cols] = depth[src_r, src_c]
    return image, depth


def _eye_dome(image: np.ndarray, depth: np.ndarray, scale: float, strength: float = 1.5) -> np.ndarray:
    """Darken pixels that lie behind their neighbours (outlines without normals)."""
    filled = np.isfinite(depth)
    if not filled.any():
        return image
    d = np.where(filled, depth, depth[filled].min())
    response = np.zeros_like(d)
    for axis, shift in ((0, 1), (0, -1), (1, 1), (1, -1)):
        response += np.maximum(np.roll(d, shift, axis=axis) - d, 0.0)
    # Depth steps in pixels (metres times pixels per metre) so zoom does not matter.
    shade = np.exp(-strength * np.minimum(response * scale, 50.0) / 4.0)
    out = image.astype(np.float32)
    out[filled] *= np.clip(0.35 + 0.65 * shade[filled], 0, 1)[:, None]
    return out.astype(np.uint8)


