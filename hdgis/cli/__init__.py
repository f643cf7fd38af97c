"""The ``hdgis`` command: a thin click layer over the library API."""
