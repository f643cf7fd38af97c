"""Run QGIS Processing's ``native:dissolve`` on GeoPackage layers with QGIS' own settings.

Runs under the system python that has PyQGIS (Debian: ``apt-get install qgis python3-qgis``):

    QT_QPA_PLATFORM=offscreen /usr/bin/python3 tools/qgis_processing.py MAP.gpkg Lane,RoadObject

The context comes from Processing's ``dataobjects.createContext()``, which applies the
user-facing default "Stop algorithm execution when a geometry is invalid", the setting under
which QGIS refuses OGC-invalid features. Prints one JSON object: per layer whether the
algorithm ran, the invalid-geometry check in force (2 = abort), QGIS' log, the feature count.
"""

from __future__ import annotations

import json
import os
import sys

sys.path.append("/usr/share/qgis/python/plugins")  # Debian's place for the processing plugin


def main(gpkg: str, layers: list[str]) -> dict:
    from qgis.core import QgsApplication, QgsProcessingFeedback, QgsVectorLayer

    app = QgsApplication([], False)
    app.initQgis()
    from processing.core.Processing import Processing
    from processing.tools import dataobjects

    Processing.initialize()
    out = {}
    for name in layers:
        layer = QgsVectorLayer(f"{gpkg}|layername={name}", name, "ogr")
        context = dataobjects.createContext()
        feedback = QgsProcessingFeedback()
        algorithm = QgsApplication.processingRegistry().createAlgorithmById("native:dissolve")
        _, ok = algorithm.run({"INPUT": layer, "FIELD": [], "OUTPUT": "memory:"}, context, feedback)
        out[name] = {"ok": bool(ok), "check": int(context.invalidGeometryCheck()),
                     "log": feedback.textLog().strip(), "features": layer.featureCount()}
    return out


if __name__ == "__main__":
    print(json.dumps(main(sys.argv[1], sys.argv[2].split(","))), flush=True)
    os._exit(0)  # QgsApplication's teardown can crash a headless run after the work is done
