#!/usr/bin/python3
"""Open an hdgis GeoPackage in QGIS (headless), check its layers and styles, render a PNG.

Run by the system python that has PyQGIS (Debian: packages ``qgis python3-qgis``),
not by the project venv:

    QT_QPA_PLATFORM=offscreen /usr/bin/python3 tools/qgis_render.py map.gpkg map.png \\
        --expect Lane=32 --expect RoadMark=10

Each map layer of the file is loaded the way QGIS loads it when the file is
dragged in (``path|layername=NAME`` through the ogr provider, default style
loaded), then checked: the layer is valid, its feature count is the expected one,
and its renderer is the one of the default style stored in the file's
``layer_styles`` table (categorised for Lane, RoadMark, RoadObject, RoadSignal).
All layers are rendered to one PNG over their joint extent, Lane at the bottom and
RoadSignal on top. A JSON summary goes to stdout; the exit status is 0 when every
check passed, 1 when one failed, 2 on bad arguments or an unreadable file.
"""

from __future__ import annotations

import argparse
import json
import os
import sqlite3
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

#: Drawing order, bottom to top.
DRAW_ORDER = ("Lane", "RoadMark", "LaneBorder", "ReferenceLine", "RoadObject", "RoadSignal")
#: Layers whose default style must be a categorised renderer.
CATEGORISED = ("Lane", "RoadMark", "RoadObject", "RoadSignal")


def parse_args(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("gpkg", type=Path, help="GeoPackage with the map layers")
    parser.add_argument("png", type=Path, help="PNG to write")
    parser.add_argument("--expect", action="append", default=[], metavar="LAYER=COUNT",
                        help="expected feature count of a layer (repeatable)")
    parser.add_argument("--width", type=int, default=1600, help="image width in pixels")
    parser.add_argument("--max-height", type=int, default=2400, help="cap on the image height")
    parser.add_argument("--background", default="#ffffff", help="background colour")
    parser.add_argument("--legend", choices=("none", "top-left", "top-right", "bottom-left",
                                             "bottom-right"), default="none",
                        help="draw a legend of the classes drawn, in this corner")
    parser.add_argument("--title", default="", help="title drawn above the legend")
    args = parser.parse_args(argv)
    expected = {}
    for item in args.expect:
        name, sep, count = item.partition("=")
        if not sep or not count.isdigit():
            parser.error(f"--expect {item!r}: expected LAYER=COUNT")
        expected[name] = int(count)
    args.expected = expected
    return args


def stored_styles(gpkg: Path) -> tuple[list[str], dict[str, dict]]:
    """Feature tables of the file, and per table what its default stored style says."""
    connection = sqlite3.connect(f"file:{gpkg}?mode=ro", uri=True)
    try:
        layers = [name for (name,) in connection.execute(
            "SELECT table_name FROM gpkg_contents WHERE data_type = 'features'")]
        styles: dict[str, dict] = {}
        has_table = connection.execute("SELECT 1 FROM sqlite_master WHERE type = 'table' "
                                       "AND name = 'layer_styles'").fetchone()
        if has_table:
            # QGIS' own choice: the default one first, then the newest
            for table, name, qml in connection.execute(
                    "SELECT f_table_name, styleName, styleQML FROM layer_styles "
                    "ORDER BY useAsDefault DESC, update_time DESC"):
                if table in styles:
                    continue
                renderer = ET.fromstring(qml).find("renderer-v2")
                styles[table] = {
                    "name": name,
                    "renderer": None if renderer is None else renderer.get("type"),
                    "attr": None if renderer is None else renderer.get("attr"),
                    "categories": 0 if renderer is None else len(renderer.findall("categories/category")),
                }
    finally:
        connection.close()
    return layers, styles


def colour_hex(symbol) -> str:
    return symbol.color().name()


def class_text(label: str) -> str:
    """The class a category label names: "onRamp (driving)" -> "driving"."""
    return label[label.rfind("(") + 1:-1] if label.endswith(")") else label


def feature_colours(layer, labels: dict[tuple[str, str], int] | None = None) -> dict[str, int]:
    """How many features the layer's renderer draws in each colour (first symbol layer).

    ``labels``, when given, is filled with (legend text, colour) -> feature count;
    the text is the class of a categorised layer's category, else the layer name.
    """
    from qgis.core import QgsCategorizedSymbolRenderer, QgsExpressionContextUtils, QgsRenderContext

    context = QgsRenderContext()
    context.expressionContext().appendScopes(
        QgsExpressionContextUtils.globalProjectLayerScopes(layer))
    renderer = layer.renderer().clone()
    text_by_colour: dict[str, str] = {}
    if isinstance(renderer, QgsCategorizedSymbolRenderer):
        for category in renderer.categories():
            text_by_colour.setdefault(colour_hex(category.symbol()), class_text(category.label()))
    renderer.startRender(context, layer.fields())
    counts: dict[str, int] = {}
    try:
        for feature in layer.getFeatures():
            context.expressionContext().setFeature(feature)
            symbol = renderer.symbolForFeature(feature, context)
            key = colour_hex(symbol) if symbol is not None else "none"
            counts[key] = counts.get(key, 0) + 1
            if labels is not None and symbol is not None:
                label = (text_by_colour.get(key, layer.name()), key)
                labels[label] = labels.get(label, 0) + 1
    finally:
        renderer.stopRender(context)
    return counts


def legend_entries(loaded: dict, drawn: dict) -> list[tuple[str, str, str]]:
    """(kind, colour, text) per class drawn, top layer first; one entry per class."""
    entries: list[tuple[str, str, str]] = []
    seen: set[tuple[str, str]] = set()
    for name in reversed([n for n in DRAW_ORDER if n in loaded]):
        geometry = loaded[name].geometryType()  # 0 point, 1 line, 2 polygon
        for (text, colour), _count in sorted(drawn.get(name, {}).items(), key=lambda i: -i[1]):
            if geometry == 1:
                text = "reference line" if name == "ReferenceLine" else "lane border"
            if (text, colour) not in seen:
                seen.add((text, colour))
                kind = ("dash" if name == "ReferenceLine" else "line") if geometry == 1 \
                    else "dot" if geometry == 0 or name == "RoadSignal" else "fill"
                entries.append((kind, colour, text))
    return entries


def draw_legend(image, entries: list[tuple[str, str, str]], corner: str, title: str) -> list[str]:
    """Draw a legend box on ``image``; the texts drawn."""
    from qgis.PyQt.QtCore import QPointF, QRectF, Qt
    from qgis.PyQt.QtGui import QColor, QFont, QFontMetrics, QPainter, QPen

    painter = QPainter(image)
    painter.setRenderHint(QPainter.Antialiasing)
    font = QFont("DejaVu Sans")
    font.setPixelSize(max(12, image.width() // 90))
    bold = QFont(font)
    bold.setBold(True)
    metrics, bold_metrics = QFontMetrics(font), QFontMetrics(bold)
    row = round(metrics.height() * 1.35)
    swatch_w, pad = round(row * 1.6), round(row * 0.6)
    text_w = max([metrics.horizontalAdvance(e[2]) for e in entries] + [0])
    title_h = round(bold_metrics.height() * 1.5) if title else 0
    width = max(pad * 3 + swatch_w + text_w, pad * 2 + bold_metrics.horizontalAdvance(title))
    height = pad * 2 + title_h + row * len(entries)
    margin = pad
    x = margin if corner.endswith("left") else image.width() - width - margin
    y = margin if corner.startswith("top") else image.height() - height - margin
    painter.setPen(QPen(QColor(120, 120, 120), 1))
    painter.setBrush(QColor(255, 255, 255, 235))
    painter.drawRoundedRect(QRectF(x, y, width, height), pad / 2, pad / 2)
    cy = y + pad
    if title:
        painter.setFont(bold)
        painter.setPen(QColor(30, 30, 30))
        painter.drawText(QRectF(x + pad, cy, width - 2 * pad, title_h), Qt.AlignLeft | Qt.AlignVCenter,
                         title)
        cy += title_h
    painter.setFont(font)
    for kind, colour, text in entries:
        box = QRectF(x + pad, cy + row * 0.2, swatch_w, row * 0.6)
        if kind == "fill":
            painter.setPen(QPen(QColor(90, 90, 90), 1))
            painter.setBrush(QColor(colour))
            painter.drawRect(box)
        elif kind == "dot":
            painter.setPen(QPen(QColor(35, 35, 35), 1))
            painter.setBrush(QColor(colour))
            painter.drawEllipse(box.center(), box.height() / 2, box.height() / 2)
        else:
            pen = QPen(QColor(colour), max(2.0, row * 0.12))
            if kind == "dash":
                pen.setStyle(Qt.DashLine)
            painter.setPen(pen)
            painter.drawLine(QPointF(box.left(), box.center().y()), QPointF(box.right(), box.center().y()))
        painter.setPen(QColor(30, 30, 30))
        painter.drawText(QRectF(x + pad * 2 + swatch_w, cy, text_w + pad, row),
                         Qt.AlignLeft | Qt.AlignVCenter, text)
        cy += row
    painter.end()
    return [e[2] for e in entries]


def main(argv: list[str]) -> int:
    args = parse_args(argv)
    if not args.gpkg.is_file():
        print(json.dumps({"ok": False, "error": f"{args.gpkg}: no such file"}))
        return 2
    try:
        present, styles = stored_styles(args.gpkg)
        # the <Layer>Triangles companions repeat their layer's footprints as meshes: a map
        # view draws the footprints (a companion is drawn only when asked for by name)
        present = [n for n in present if not n.endswith("Triangles") or n in args.expected]
    except (sqlite3.Error, ET.ParseError) as error:
        print(json.dumps({"ok": False, "error": f"{args.gpkg}: not a readable GeoPackage: {error}"}))
        return 2

    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    from qgis.core import (QgsApplication, QgsCategorizedSymbolRenderer, QgsMapRendererSequentialJob,
                           QgsMapSettings, QgsRectangle, QgsVectorLayer)
    from qgis.PyQt.QtCore import QSize
    from qgis.PyQt.QtGui import QColor

    app = QgsApplication([], False)
    app.initQgis()
    failures: list[str] = []
    summary: dict = {"gpkg": str(args.gpkg), "qgis": None, "layers": {}}
    from qgis.core import Qgis
    summary["qgis"] = Qgis.QGIS_VERSION

    for name in args.expected:
        if name not in present:
            failures.append(f"{name}: expected in the file, absent")

    loaded = {}
    drawn: dict[str, dict[tuple[str, str], int]] = {}
    for name in present:
        layer = QgsVectorLayer(f"{args.gpkg}|layername={name}", name, "ogr")
        info: dict = {"valid": layer.isValid()}
        summary["layers"][name] = info
        if not layer.isValid():
            failures.append(f"{name}: QGIS cannot load the layer")
            continue
        loaded[name] = layer
        renderer = layer.renderer()
        info["features"] = layer.featureCount()
        info["renderer"] = renderer.type() if renderer else None
        stored = styles.get(name)
        info["stored_style"] = stored["name"] if stored else None
        if name in args.expected and info["features"] != args.expected[name]:
            failures.append(f"{name}: {info['features']} features, expected {args.expected[name]}")
        if isinstance(renderer, QgsCategorizedSymbolRenderer):
            info["attr"] = renderer.classAttribute()
            info["categories"] = {str(c.value()) if c.value() is not None else "": colour_hex(c.symbol())
                                  for c in renderer.categories()}
        elif renderer is not None and hasattr(renderer, "symbol") and renderer.symbol():
            info["color"] = colour_hex(renderer.symbol())
        info["colors"] = feature_colours(layer, drawn.setdefault(name, {}))
        if name in CATEGORISED and info["renderer"] != "categorizedSymbol":
            failures.append(f"{name}: renderer {info['renderer']}, expected categorizedSymbol")
        if name in DRAW_ORDER:
            # The renderer in use must be the one of the style stored in the file
            if stored is None:
                failures.append(f"{name}: no style stored in layer_styles")
            elif stored["renderer"] != info["renderer"] or (
                    stored["attr"] is not None and stored["attr"] != info.get("attr")) or (
                    stored["categories"] and stored["categories"] != len(info.get("categories", {}))):
                failures.append(f"{name}: the stored default style was not applied "
                                f"(stored {stored}, loaded {info['renderer']} {info.get('attr')})")

    order = [n for n in DRAW_ORDER if n in loaded] + [n for n in loaded if n not in DRAW_ORDER]
    extent = QgsRectangle()
    extent.setMinimal()
    crs = None
    for name in order:
        layer = loaded[name]
        if layer.featureCount() and not layer.extent().isEmpty():
            extent.combineExtentWith(layer.extent())
            crs = crs or layer.crs()
    if extent.isEmpty() or not extent.isFinite() or extent.width() <= 0:
        failures.append("no layer has an extent to render")
    else:
        extent.scale(1.04)
        height = max(1, min(args.max_height, round(args.width * extent.height() / extent.width())))
        settings = QgsMapSettings()
        settings.setLayers([loaded[n] for n in reversed(order)])  # first is drawn on top
        if crs is not None and crs.isValid():
            settings.setDestinationCrs(crs)
        settings.setBackgroundColor(QColor(args.background))
        settings.setOutputSize(QSize(args.width, height))
        settings.setOutputDpi(96)
        settings.setExtent(extent)
        job = QgsMapRendererSequentialJob(settings)
        job.start()
        job.waitForFinished()
        image = job.renderedImage()
        if args.legend != "none":
            summary["legend"] = draw_legend(image, legend_entries(loaded, drawn), args.legend,
                                            args.title)
        args.png.parent.mkdir(parents=True, exist_ok=True)
        tmp = args.png.with_name(f".{args.png.name}.tmp.png")
        if not image.save(str(tmp), "PNG"):
            failures.append(f"{args.png}: cannot write the PNG")
        else:
            os.replace(tmp, args.png)
            step = max(1, min(image.width(), image.height()) // 200)
            colours = {image.pixel(x, y) for x in range(0, image.width(), step)
                       for y in range(0, image.height(), step)}
            summary["png"] = {"path": str(args.png), "width": image.width(),
                              "height": image.height(), "sampled_colors": len(colours)}
            if len(colours) < 3:
                failures.append(f"{args.png}: rendered image is blank ({len(colours)} colours)")
        errors = [f"{e.layerID}: {e.message}" for e in job.errors()]
        if errors:
            failures.extend(errors)
        summary["draw_order"] = order
    summary["failures"] = failures
    summary["ok"] = not failures
    print(json.dumps(summary, indent=1, sort_keys=True))
    return 0 if not failures else 1


if __name__ == "__main__":
    status = main(sys.argv[1:])
    sys.stdout.flush()
    sys.stderr.flush()
    # QGIS 3.22's teardown may crash the interpreter (seen: segfault in exitQgis with
    # layers alive); the work is done and reported, so leave without it.
    os._exit(status)
