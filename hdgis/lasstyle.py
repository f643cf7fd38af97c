"""Class names and colours of labelled clouds for viewers, from the class catalog.

A LAS file names its classes only in the classification lookup VLR, which QGIS
and CloudCompare ignore (QGIS shows codes 64-255 as "User Definable"). Two
files, made from the catalog like the vector styles of :mod:`hdgis.xodr.styles`,
carry the names and colours instead:

* :func:`pointcloud_qml` - a QGIS point-cloud style, a ``classified`` renderer on
  ``Classification`` with one category per ASPRS code of the catalog, for QGIS'
  Layer Properties > Symbology > Style > Load Style (QGIS 3.22's own parser reads it;
  Debian's 3.22 cannot open the cloud itself, having no PDAL provider);
* :func:`cloudcompare_scale` - a CloudCompare colour scale (the XML of its colour
  scale editor's import, version 1) in absolute mode on 0-255, flat in the colour of
  each class over code +/- 0.49, with a label at every code, for the
  ``Classification`` scalar field.

``styles/PointCloud.qml`` and ``styles/classes.cloudcompare.xml`` are the ones
made from the shipped catalog (``python -m hdgis.lasstyle styles`` remakes them).

>>> 'value="11" label="driving" color="80,80,80,255"' in pointcloud_qml()
True
"""

from __future__ import annotations

import sys
import uuid
from pathlib import Path
from hdgis._xml import quoteattr

from hdgis.catalog import Catalog, load_catalog

#: File names of the two documents, in ``styles/`` and wherever :func:`write_class_styles` writes.
QML_NAME, CLOUDCOMPARE_NAME = "PointCloud.qml", "classes.cloudcompare.xml"
#: The half-width of the flat colour step around each code of the CloudCompare scale.
_HALF_STEP = 0.49  # CloudCompare samples its scale up to ~0.4 of a code off (0.4 failed 17 codes)


def _classes(catalog: Catalog) -> list[tuple[int, str, tuple[int, int, int]]]:
    """(code, name, rgb) per ASPRS code, the first class of a shared code naming it."""
    seen: dict[int, tuple[int, str, tuple[int, int, int]]] = {}
    for cls in catalog.classes:
        seen.setdefault(cls.asprs, (cls.asprs, cls.name, cls.rgb))
    return [seen[code] for code in sorted(seen)]


def pointcloud_qml(catalog: Catalog | None = None) -> str:
    """The QGIS point-cloud style (``.qml``) that shows ``Classification`` by class."""
    catalog = catalog or load_catalog()
    categories = "".join(
        f'      <category value="{code}" label={quoteattr(name)} color="{r},{g},{b},255" render="true"/>\n'
        for code, name, (r, g, b) in _classes(catalog))
    return ("<!DOCTYPE qgis PUBLIC 'http://mrcc.com/qgis.dtd' 'SYSTEM'>\n"
            '<qgis version="3.22.16-Białowieża" styleCategories="Symbology">\n'
            f"  <!-- hdgis point-cloud style, classes from {catalog.source} -->\n"
            '  <renderer type="classified" attribute="Classification" pointSize="2" '
            'pointSizeUnit="MM" pointSizeMapUnitScale="3x:0,0,0,0,0,0" maximumScreenError="0.3" '
            'maximumScreenErrorUnit="MM" pointSymbol="0" drawOrder2d="0">\n'
            f"    <categories>\n{categories}    </categories>\n"
            "  </renderer>\n"
            "  <blendMode>0</blendMode>\n  <layerOpacity>1</layerOpacity>\n"
            "</qgis>\n")


def cloudcompare_scale(catalog: Catalog | None = None) -> str:
    """The CloudCompare colour scale (XML) of the catalog's classes on ``Classification``."""
    catalog = catalog or load_catalog()
    classes = _classes(catalog)
    # CloudCompare refuses a scale whose steps do not span 0..1: the end classes extend to it
    ends = [(classes[0][0] - _HALF_STEP, 0.0), (classes[-1][0] + _HALF_STEP, 255.0)]
    steps, labels = [], []
    for i, (code, _name, (r, g, b)) in enumerate(classes):
        values = [code - _HALF_STEP, code + _HALF_STEP]
        if i == 0 and ends[0][0] > 0:
            values.insert(0, 0.0)
        if i == len(classes) - 1 and ends[1][0] < 255:
            values.append(255.0)
        for value in values:
            pos = min(max(value, 0.0), 255.0) / 255.0
            steps.append(f'   <step r="{r}" g="{g}" b="{b}" pos="{pos:.12g}"/>\n')
        labels.append(f'   <label val="{code}"/>\n')
    # a stable uuid: the same catalog gives the same file
    scale_id = uuid.uuid5(uuid.NAMESPACE_URL, f"hdgis:classes:{catalog.source}")
    names = ", ".join(f"{code} {name}" for code, name, _ in _classes(catalog))
    return ('<?xml version="1.0" encoding="UTF-8"?>\n'
            f"<!-- hdgis classes ({catalog.source}): {names} -->\n"
            '<CloudCompare>\n <ColorScale version="1">\n  <Properties>\n'
            "   <name>hdgis classes</name>\n"
            f"   <uuid>{{{scale_id}}}</uuid>\n"
            "   <absolute>1</absolute>\n   <minValue>0</minValue>\n   <range>255</range>\n"
            "  </Properties>\n  <Data>\n"
            f"{''.join(steps)}{''.join(labels)}"
            "  </Data>\n </ColorScale>\n</CloudCompare>\n")


def write_class_styles(folder: str | Path, catalog: Catalog | None = None) -> list[Path]:
    """Write :data:`QML_NAME` and :data:`CLOUDCOMPARE_NAME` into ``folder``; the paths."""
    from hdgis._atomic import atomic_output

    catalog = catalog or load_catalog()
    written = []
    for name, text in ((QML_NAME, pointcloud_qml(catalog)), (CLOUDCOMPARE_NAME, cloudcompare_scale(catalog))):
        target = Path(folder) / name
        with atomic_output(target, overwrite=True) as tmp:
            tmp.write_text(text, encoding="utf-8")
        written.append(target)
    return written


if __name__ == "__main__":  # python -m hdgis.lasstyle FOLDER [CATALOG.toml]
    if not 1 <= len(sys.argv) - 1 <= 2:
        sys.exit("usage: python -m hdgis.lasstyle FOLDER [CATALOG.toml]")
    for path in write_class_styles(sys.argv[1], load_catalog(sys.argv[2] if len(sys.argv) > 2 else None)):
        print(path)
