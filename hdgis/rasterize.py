"""A labelled cloud as GIS rasters: class, heights, intensity and point count per cell.

Debian's QGIS has no point-cloud provider, and most GIS work is on rasters: this
grids a cloud (north up, square cells, in the cloud's CRS) and writes
Cloud-Optimised GeoTIFFs through rasterio (GDAL's COG driver):

* ``OUT.tif``: the majority ASPRS code of each cell (uint8, 0 = no point), with the
  catalog's colours as the GeoTIFF colour table, so QGIS shows it styled, and a
  sidecar ``OUT.qml`` (QGIS' paletted style with the class names) that QGIS
  loads with it;
* ``OUT.dsm.tif``: height min, max and mean of all points (float32, 3 bands);
* ``OUT.dtm.tif``: mean height of the ground classes' points (float32);
* ``OUT.intensity.tif``: mean intensity (float32; when the cloud has intensity);
* ``OUT.count.tif``: points per cell (uint32).

Cells without points (without ground points for the DTM) are nodata: nothing is
interpolated. Every statistic is one sort of the points by cell (numpy only).

>>> import numpy as np
>>> from hdgis.lasio import PointCloud
>>> cloud = PointCloud(np.array([[0.1, 0.1, 1.0], [0.2, 0.3, 3.0], [1.2, 0.4, 5.0]]),
...                    {"classification": np.array([11, 11, 6], np.uint8)})
>>> grids = grid_cloud(cloud, cell=1.0)
>>> grids.shape, grids.classes.tolist(), grids.dsm[1].tolist(), grids.count.tolist()
((1, 2), [[11, 6]], [[3.0, 5.0]], [[2, 1]])
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyproj

from hdgis._budget import check_memory
from hdgis.catalog import Catalog, load_catalog
from hdgis.errors import InputError
from hdgis.lasio import PointCloud

__all__ = ["GROUND_CLASSES", "CloudGrids", "grid_cloud", "output_paths", "write_rasters"]

#: Classes whose points are the ground of the DTM (names of the catalog): every lane
#: surface, and the marks that lie on it.
GROUND_CLASSES = ("driving", "parking", "sidewalk", "shoulder", "biking", "median", "otherLane",
                  "restricted", "bidirectional", "border", "curb", "roadmark", "crosswalk")
#: Products besides the class raster, as ``OUT.<name>.tif``.
PRODUCTS = ("dsm", "dtm", "intensity", "count")
#: Bytes per cell while gridding and writing (the float bands, counts, index, GDAL's copy).
_BYTES_PER_CELL = 64


@dataclass(frozen=True)
class CloudGrids:
    """Per-cell rasters of a cloud; row 0 is the northern edge (``top``)."""

    left: float
    top: float
    cell: float
    crs: pyproj.CRS | None
    classes: np.ndarray           # (rows, cols) uint8 majority ASPRS code, 0 = empty
    dsm: np.ndarray               # (3, rows, cols) float32 z min, max, mean; NaN = empty
    dtm: np.ndarray               # (rows, cols) float32 mean ground z; NaN = no ground point
    intensity: np.ndarray | None  # (rows, cols) float32 mean intensity; NaN = empty
    count: np.ndarray             # (rows, cols) uint32

    @property
    def shape(self) -> tuple[int, int]:
        return self.count.shape


def grid_cloud(cloud: PointCloud, cell: float = 0.5, catalog: Catalog | None = None,
               ground_classes: tuple[str | int, ...] = GROUND_CLASSES) -> CloudGrids:
    """Grid ``cloud`` into square cells of ``cell`` metres (CRS units).

    The class of a point is the ASPRS code of its ``class_id`` when it has one (the
    catalog's code), else its ``Classification``; a cell takes its most frequent code
    (the lowest of a tie). Ground points are those whose class is one of
    ``ground_classes`` (by ``class_id``, else by code).
    """
    if not (np.isfinite(cell) and cell > 0):
        raise InputError(f"cell size {cell!r} must be a finite number > 0")
    if not len(cloud):
        raise InputError("the cloud has no points to rasterise")
    catalog = catalog or load_catalog()
    xyz = cloud.xyz
    left = np.floor(xyz[:, 0].min() / cell) * cell
    top = (np.floor(xyz[:, 1].max() / cell) + 1) * cell
    cols = int(np.floor((xyz[:, 0].max() - left) / cell)) + 1
    rows = int(np.floor((top - xyz[:, 1].min()) / cell)) + 1
    check_memory(float(rows) * cols * _BYTES_PER_CELL,
                 f"rasterising {rows:,} x {cols:,} cells of {cell:g} m")
    col = np.minimum(((xyz[:, 0] - left) / cell).astype(np.int64), cols - 1)
    row = np.minimum(((top - xyz[:, 1]) / cell).astype(np.int64), rows - 1)
    index = row * cols + col
    n = rows * cols
    ground_ids = np.array(catalog.class_ids(ground_classes), np.int64)
    if "class_id" in cloud.dims:
        ids = np.asarray(cloud.dims["class_id"], np.int64)
        codes = catalog.asprs(ids).astype(np.uint8)
        ground = np.isin(ids, ground_ids)
    elif "classification" in cloud.dims:
        codes = np.asarray(cloud.dims["classification"]).astype(np.uint8)
        ground = np.isin(codes, catalog.asprs(ground_ids))
    else:
        raise InputError("the cloud has neither class_id nor Classification to rasterise")

    count = np.bincount(index, minlength=n)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.bincount(index, weights=xyz[:, 2], minlength=n) / count
        ground_n = np.bincount(index[ground], minlength=n)
        dtm = np.bincount(index[ground], weights=xyz[ground, 2], minlength=n) / ground_n
        intensity = None
        if "intensity" in cloud.dims:
            weights = np.asarray(cloud.dims["intensity"], np.float64)
            intensity = (np.bincount(index, weights=weights, minlength=n) / count).astype(np.float32)
    order = np.argsort(index, kind="stable")
    cells, starts = np.unique(index[order], return_index=True)
    z_sorted = xyz[order, 2]
    z_min, z_max = np.full(n, np.nan), np.full(n, np.nan)
    z_min[cells] = np.minimum.reduceat(z_sorted, starts)
    z_max[cells] = np.maximum.reduceat(z_sorted, starts)

    def grid(values: np.ndarray) -> np.ndarray:
        return values.reshape(rows, cols)

    dsm = np.stack([grid(z_min), grid(z_max), grid(mean)]).astype(np.float32)
    return CloudGrids(float(left), float(top), float(cell), cloud.crs,
                      grid(_majority(index, codes, n)), dsm, grid(dtm).astype(np.float32),
                      None if intensity is None else grid(intensity), grid(count).astype(np.uint32))


def _majority(index: np.ndarray, codes: np.ndarray, n: int) -> np.ndarray:
    """The most frequent code per cell (lowest code of a tie; 0 where no point)."""
    pairs, counts = np.unique(index * 256 + codes, return_counts=True)
    cell, code = pairs // 256, pairs % 256
    best = np.lexsort((code, -counts, cell))  # by cell, then most points, then lowest code
    first = np.ones(len(best), bool)
    first[1:] = cell[best][1:] != cell[best][:-1]
    out = np.zeros(n, np.uint8)
    out[cell[best][first]] = code[best][first]
    return out


def output_paths(path: str | Path, with_intensity: bool = True,
                 products: tuple[str, ...] = PRODUCTS) -> dict[str, Path]:
    """Every file :func:`write_rasters` writes for ``path`` (``OUT.tif``), by product.

    >>> sorted(p.name for p in output_paths("town.tif").values())
    ['town.count.tif', 'town.dsm.tif', 'town.dtm.tif', 'town.intensity.tif', 'town.qml', 'town.tif']
    """
    path = Path(path)
    stem = path.name[:-len(path.suffix)] if path.suffix else path.name
    paths = {"class": path, "style": path.with_name(f"{stem}.qml")}
    paths.update({p: path.with_name(f"{stem}.{p}.tif") for p in PRODUCTS
                  if p in products and (p != "intensity" or with_intensity)})
    return paths


def write_rasters(grids: CloudGrids, path: str | Path, catalog: Catalog | None = None,
                  overwrite: bool = False, products: tuple[str, ...] = PRODUCTS) -> dict[str, Path]:
    """Write the class raster to ``path`` and the other ``products`` beside it, as COGs.

    Each file is written atomically; returns the paths by product (see :func:`output_paths`).
    """
    from hdgis._atomic import atomic_output

    catalog = catalog or load_catalog()
    paths = output_paths(path, grids.intensity is not None, products)
    names = catalog.lookup_table()
    colours = {c.asprs: c.rgb for c in reversed(catalog.classes)}  # the first class of a code wins
    bands: dict[str, tuple[np.ndarray, list[str], float | None]] = {
        "class": (grids.classes[None], ["class (ASPRS code)"], 0),
        "dsm": (grids.dsm, ["z min", "z max", "z mean"], float("nan")),
        "dtm": (grids.dtm[None], ["ground z mean"], float("nan")),
        "count": (grids.count[None], ["points"], None),
    }
    if grids.intensity is not None:
        bands["intensity"] = (grids.intensity[None], ["intensity mean"], float("nan"))
    for product, (data, descriptions, nodata) in bands.items():
        if product not in paths:
            continue
        palette = {code: (*colours.get(code, (0, 0, 0)), 255 if code in colours else 0)
                   for code in range(256)} if product == "class" else None
        tags = {str(code): name for code, name in names.items()} if product == "class" else {}
        with atomic_output(paths[product], overwrite) as tmp:
            _write_cog(tmp, data, grids, descriptions, nodata, palette, tags)
    with atomic_output(paths["style"], overwrite) as tmp:
        tmp.write_text(paletted_qml(catalog), encoding="utf-8")
    return paths


def _write_cog(path: Path, data: np.ndarray, grids: CloudGrids, descriptions: list[str],
               nodata: float | None, palette: dict | None, tags: dict[str, str]) -> None:
    """One COG: built in memory, then copied by GDAL's COG driver (which makes the overviews)."""
    import rasterio
    import rasterio.shutil
    from rasterio.transform import Affine

    from hdgis.crs import with_epsg

    crs = None if grids.crs is None else rasterio.crs.CRS.from_wkt(with_epsg(grids.crs).to_wkt())
    profile = {"driver": "MEM", "width": data.shape[2], "height": data.shape[1], "count": data.shape[0],
               "dtype": data.dtype.name, "transform": Affine(grids.cell, 0.0, grids.left, 0.0, -grids.cell, grids.top),
               "crs": crs, "nodata": nodata}
    with rasterio.MemoryFile() as memory, memory.open(**profile) as dataset:
        dataset.write(data)
        for band, text in enumerate(descriptions, start=1):
            dataset.set_band_description(band, text)
        if palette is not None:
            dataset.write_colormap(1, palette)
        if tags:
            dataset.update_tags(1, **tags)
        rasterio.shutil.copy(dataset, str(path), driver="COG", COMPRESS="DEFLATE",
                             RESAMPLING="NEAREST" if palette is not None else "AVERAGE")


def paletted_qml(catalog: Catalog | None = None) -> str:
    """QGIS' paletted raster style of the class raster: each code in its class colour and name."""
    from hdgis._xml import quoteattr

    catalog = catalog or load_catalog()
    seen: dict[int, tuple[str, str]] = {}
    for cls in catalog.classes:
        seen.setdefault(cls.asprs, (cls.name, cls.color))
    entries = "".join(f'        <paletteEntry value="{code}" color="{colour}" alpha="255" label={quoteattr(name)}/>\n'
                      for code, (name, colour) in sorted(seen.items()))
    return ("<!DOCTYPE qgis PUBLIC 'http://mrcc.com/qgis.dtd' 'SYSTEM'>\n"
            '<qgis version="3.22.16-Białowieża" styleCategories="Symbology">\n'
            "  <pipe>\n"
            '    <rasterrenderer type="paletted" band="1" opacity="1" alphaBand="-1" nodataColor="">\n'
            f"      <colorPalette>\n{entries}      </colorPalette>\n"
            "    </rasterrenderer>\n"
            "  </pipe>\n"
            "</qgis>\n")
