"""Checkpoints: a plain dict of tensors, strings, numbers, lists and dicts, so that
``torch.load(path, weights_only=True)`` reads it: the model's state_dict, the resolved
configuration, the class map (the catalog remapping's name, version and class names) and
the feature columns the model reads. The resolved configuration is also written beside it
as TOML, which ``hdgis train`` reads back.
"""

from __future__ import annotations

import pickle
import zipfile
from pathlib import Path

import numpy as np
import torch

from hdgis._atomic import atomic_output, check_output
from hdgis._toml import dump_toml
from hdgis.catalog import UNKNOWN, Catalog, Remap
from hdgis.errors import InputError
from hdgis.learn.data import class_names
from hdgis.learn.models import build_model

#: Checkpoint format tag; a file without it is not an hdgis model.
FORMAT = "hdgis.learn/1"


def save_checkpoint(checkpoint: dict, path: str | Path, overwrite: bool = False) -> Path:
    """Write the checkpoint and its resolved configuration (``PATH.toml``) beside it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    check_output(path, overwrite)
    with atomic_output(path, overwrite) as tmp:
        torch.save(checkpoint, tmp)
    with atomic_output(path.with_suffix(".toml"), True) as tmp:
        Path(tmp).write_text(f"# The resolved configuration of {path.name} ({checkpoint['model']} model).\n"
                             f"# Reproduce it: hdgis train {path.with_suffix('.toml')}\n"
                             + dump_toml(checkpoint["config"]))
    return path


def load_checkpoint(path: str | Path) -> dict:
    """Read a checkpoint with ``weights_only=True``; a file that is not one is an InputError."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such model file")
    # torch.save writes a zip archive; anything else would go to torch's legacy unpickler,
    # which fails on junk with errors such as KeyError
    if not zipfile.is_zipfile(path):
        raise InputError(f"{path}: not a readable hdgis model: not a torch checkpoint (zip archive)")
    try:
        checkpoint = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as error:  # weights_only refused a global: loading it could run code
        lines = [line.strip() for line in str(error).splitlines() if "global" in line.lower()] or [""]
        raise InputError(f"{path}: refused: it holds objects other than tensors and plain data, "
                         f"which could run code on load ({lines[-1][:120]})") from None
    except (RuntimeError, EOFError, OSError, ValueError) as error:
        raise InputError(f"{path}: not a readable hdgis model: {str(error).splitlines()[0]}") from None
    if not isinstance(checkpoint, dict) or checkpoint.get("format") != FORMAT:
        raise InputError(f"{path}: not an hdgis model (no format {FORMAT!r})")
    return checkpoint


def check_classes(checkpoint: dict, catalog: Catalog, source: str) -> Remap:
    """The catalog remapping the checkpoint was trained with, refused when it differs."""
    classes = checkpoint["classes"]
    remap = catalog.remaps.get(classes["remap"])
    if remap is None or remap.version != classes["version"] or class_names(remap) != classes["names"]:
        have = "none" if remap is None else f"version {remap.version}, classes {class_names(remap)}"
        raise InputError(f"{source}: model classes {classes['remap']!r} version {classes['version']} "
                         f"{classes['names']} do not match the catalog's ({have})")
    return remap


def model_class_ids(checkpoint: dict, catalog: Catalog) -> np.ndarray:
    """Catalog class id of each model class (``UNKNOWN`` for class 0, other)."""
    names = checkpoint["classes"]["names"]
    return np.array([UNKNOWN if i == 0 else catalog.by_name[n].id for i, n in enumerate(names)], np.int64)


def restore_model(checkpoint: dict) -> torch.nn.Module:
    config = checkpoint["config"]
    model = build_model(config, len(checkpoint["columns"]), len(checkpoint["classes"]["names"]))
    model.load_state_dict(checkpoint["state_dict"])
    return model.eval()
