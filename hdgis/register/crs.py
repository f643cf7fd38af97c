"""Bringing both clouds of a registration into one coordinate reference system."""

from __future__ import annotations

import warnings

import numpy as np
import pyproj

from hdgis.crs import parse_crs, same_crs
from hdgis.errors import HdgisWarning, InputError
from hdgis.lasio import PointCloud


def harmonise_crs(source: PointCloud, target: PointCloud,
                  assume_crs: str | pyproj.CRS | None = None,
                  names: tuple[str, str] = ("source", "target")) -> tuple[PointCloud, PointCloud]:
    """Bring both clouds into the target's CRS.

    A cloud without a CRS takes ``assume_crs``; a CRS mismatch is reprojected (with a
    warning); one cloud with a CRS and one without, and no ``assume_crs``, is refused.
    """
    assumed = None if assume_crs is None else _parse_crs(assume_crs)
    s_crs = source.crs or assumed
    t_crs = target.crs or assumed
    if (s_crs is None) != (t_crs is None):
        missing, other = names if s_crs is None else names[::-1]
        raise InputError(f"{missing} has no CRS and {other} has one; "
                         "pass --assume-crs (assume_crs=) to say which CRS it is in")
    if s_crs is None:
        warnings.warn(f"neither {names[0]} nor {names[1]} has a CRS: assuming one coordinate frame",
                      HdgisWarning, stacklevel=2)
        return source, target
    source = PointCloud(source.xyz, source.dims, t_crs if same_crs(s_crs, t_crs) else s_crs)
    target = PointCloud(target.xyz, target.dims, t_crs)
    if not same_crs(s_crs, t_crs):
        warnings.warn(f"{names[0]} is in {s_crs.name}, {names[1]} in {t_crs.name}: "
                      f"reprojecting {names[0]} to {t_crs.name}", HdgisWarning, stacklevel=2)
        transformer = pyproj.Transformer.from_crs(s_crs, t_crs, always_xy=True)
        x, y, z = transformer.transform(source.xyz[:, 0], source.xyz[:, 1], source.xyz[:, 2])
        source = PointCloud(np.column_stack([x, y, z]), source.dims, t_crs)
        if not np.all(np.isfinite(source.xyz)):
            raise InputError(f"{names[0]}: reprojection to {t_crs.name} gave non-finite coordinates")
    return source, target


def map_in_scan_crs(synthetic: PointCloud, scan: PointCloud, layers: dict | None,
                    assume_crs: str | pyproj.CRS | None = None) -> tuple[PointCloud, PointCloud, dict | None]:
    """The map's synthetic cloud and layers in the scan's CRS, and the scan with its CRS set.

    The labels belong to the user's scan, so the map comes to the scan, not the other
    way round. A cloud without a CRS takes ``assume_crs``; a map with a CRS beside a
    scan without one (or the reverse), and no ``assume_crs``, is refused; neither
    having one means one coordinate frame.
    """
    if synthetic.crs is None and scan.crs is None and assume_crs is None:
        return synthetic, scan, layers
    moved, scan = harmonise_crs(synthetic, scan, assume_crs, names=("the map", "the scan"))
    if layers is not None and moved.crs is not None:
        source_crs = synthetic.crs or moved.crs  # a map without a CRS took assume_crs
        layers = {name: gdf.set_crs(moved.crs, allow_override=True)
                  if same_crs(gdf.crs or source_crs, moved.crs)  # one CRS, maybe named by its EPSG code
                  else (gdf if gdf.crs is not None else gdf.set_crs(source_crs)).to_crs(moved.crs)
                  for name, gdf in layers.items()}
    return moved, scan, layers


def _parse_crs(value: str | pyproj.CRS) -> pyproj.CRS:
    return parse_crs(value, "--assume-crs")
