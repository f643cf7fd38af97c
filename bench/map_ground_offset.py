"""How far a simulated scan's ground is from the map's, in the true frame: the floor of any
rigid registration's error.

The simulator makes the world differ from the map on purpose (long-wave road height drift,
per-pass trajectory drift). Mapped back with the *true* transform, the scan's ground points
(truth = a ground class) are compared with the map's ground surface; a plane fitted to their
heights gives the offset and tilt that a perfect rigid fit to the map would inherit.

    python bench/map_ground_offset.py sample_data/town_scan.laz sample_data/town.xodr
"""

from __future__ import annotations

import argparse
import sys
import warnings

import numpy as np

GROUND_CLASSES = ("driving", "sidewalk", "parking", "biking", "roadmark")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scan", help="simulated scan with a truth dim and SCAN.transform.json beside it")
    parser.add_argument("map", help="the map it was simulated from (.xodr or .gpkg)")
    args = parser.parse_args(argv)

    from hdgis.catalog import load_catalog
    from hdgis.mapio import read_layers
    from hdgis.lasio import read_cloud
    from hdgis.register import apply_transform, read_transform
    from hdgis.simulate import transform_path
    from hdgis.transfer import MapIndex, TransferConfig

    warnings.simplefilter("ignore")
    scan = read_cloud(args.scan)
    xyz = apply_transform(scan.xyz, np.linalg.inv(read_transform(transform_path(args.scan))))
    catalog = load_catalog()
    index = MapIndex(read_layers(args.map), catalog, TransferConfig(), np.floor(xyz.min(axis=0)))
    ids = [catalog.by_name[n].id for n in GROUND_CLASSES if n in catalog.by_name]
    on_ground = np.isin(scan.dims["truth"], ids)
    points = xyz[on_ground] - index.origin
    _, height, _, _ = index.ground(points, 0.2)
    ok = np.isfinite(height)
    p, h = points[ok], height[ok]
    design = np.column_stack([np.ones(len(p)), p[:, 0] - p[:, 0].mean(), p[:, 1] - p[:, 1].mean()])
    (offset, slope_x, slope_y), *_ = np.linalg.lstsq(design, h, rcond=None)
    print(f"{len(p):,} ground points: the scan's ground lies {offset * 100:+.2f} cm above the map's "
          f"(median {np.median(h) * 100:+.2f} cm), tilted {np.degrees(slope_x):+.4f} deg along x and "
          f"{np.degrees(slope_y):+.4f} deg along y")
    return 0


if __name__ == "__main__":
    sys.exit(main())
