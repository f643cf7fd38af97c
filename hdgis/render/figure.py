"""PNG figures: panels of rasters side by side, titles and a legend (matplotlib)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hdgis._atomic import atomic_output
from hdgis.catalog import Catalog
from hdgis.errors import InputError
from hdgis.lasio import PointCloud
from hdgis.render.raster import check_view, colour_points, rasterise, view_bounds


def plain_text(text: str) -> str:
    r"""``text`` escaped so that matplotlib draws it as written, never as mathtext.

    Class names and titles come from the user: ``$x^$`` would otherwise be parsed
    (and fail). With every ``$`` escaped matplotlib sees no math and draws ``\$``
    as ``$``; backslashes outside math are drawn as they are.

    >>> print(plain_text(r"lane $a_1$ \foo"))
    lane \$a_1\$ \foo
    """
    return str(text).replace("$", r"\$")


def render_cloud(cloud: PointCloud, path: str | Path, color_by: str = "class",
                 views: Sequence[str] = ("top", "oblique"), width: int = 1200,
                 catalog: Catalog | None = None, title: str | None = None,
                 overwrite: bool = False, point_size: int | None = None) -> Path:
    """Write a PNG of ``cloud``: one panel per view, side by side, with a legend."""
    if not views:
        raise InputError("no view named; views are top, oblique")
    colouring = colour_points(cloud, color_by, catalog)
    panels = [(view, rasterise(cloud.xyz, colouring.rgb, check_view(view), width,
                               point_size=point_size)) for view in views]
    return _save(path, panels, colouring.legend, title or f"{len(cloud):,} points, {colouring.caption}",
                 overwrite)


def render_side_by_side(clouds: Sequence[PointCloud], titles: Sequence[str], path: str | Path,
                        color_by: str = "class", view: str = "oblique", width: int = 1000,
                        catalog: Catalog | None = None, overwrite: bool = False,
                        point_size: int | None = None) -> Path:
    """Several clouds in one frame, side by side (e.g. a scan and its synthetic twin)."""
    if len(clouds) != len(titles):
        raise InputError(f"{len(clouds)} clouds but {len(titles)} titles")
    check_view(view)
    bounds = view_bounds([c.xyz for c in clouds], view)
    panels, legend = [], {}
    for cloud, title in zip(clouds, titles):
        colouring = colour_points(cloud, color_by, catalog)
        legend.update(dict(colouring.legend))
        panels.append((title, rasterise(cloud.xyz, colouring.rgb, view, width, bounds, point_size)))
    return _save(path, panels, list(legend.items()), None, overwrite)


def _save(path, panels, legend, title, overwrite) -> Path:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    heights = [img.shape[0] / img.shape[1] for _, img in panels]
    dpi = 100
    panel_w = 6.0
    fig = Figure(figsize=(panel_w * len(panels), panel_w * max(heights) + 1.4), dpi=dpi,
                 facecolor="#1e1e1e")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    for ax, (name, img) in zip(axes, panels):
        ax.imshow(img, interpolation="nearest")
        ax.set_title(plain_text(name), color="white")
        ax.set_axis_off()
    if legend:
        handles = [Patch(facecolor=np.array(c) / 255, edgecolor="#888888", label=plain_text(label))
                   for label, c in legend]
        fig.legend(handles=handles, loc="lower center", ncol=min(len(handles), 8), frameon=False,
                   labelcolor="white", fontsize=9)
    if title:
        fig.suptitle(plain_text(title), color="white")
    fig.subplots_adjust(left=0.01, right=0.99, top=0.9 if title else 0.95, bottom=0.12, wspace=0.03)
    path = Path(path)
    with atomic_output(path, overwrite) as tmp:
        fig.savefig(tmp, format="png", facecolor=fig.get_facecolor())
    return path
