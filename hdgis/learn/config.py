"""Training configurations: the defaults, their types and bounds, and TOML files over them.

>>> config = resolve_config({"train": {"epochs": 3}})
>>> config["train"]["epochs"], config["model"]["name"], config["data"]["remap"]
(3, 'context', 'thesis9')
"""

from __future__ import annotations

import copy
import math
import tomllib
from pathlib import Path

from hdgis.errors import InputError, refuse_special_file
from hdgis.learn.features import FEATURES

MODELS = ("context", "geopointnet")

#: The defaults every configuration starts from (a config file overrides any of them).
DEFAULTS: dict[str, dict] = {
    "data": {"train": [], "val": [], "val_fraction": 0.2, "label": "class_id", "remap": "thesis9",
             "features": ["height", "top", "linearity", "planarity", "scattering", "verticality",
                          "intensity", "number_of_returns"],
             "scales": [0.2, 0.6, 1.8], "k": 16, "tile": 30.0, "margin": 3.0, "classes": ""},
    "model": {"name": "context", "widths": [32, 64, 96]},
    "train": {"epochs": 30, "batch": 2, "lr": 0.005, "weight_decay": 1e-4, "patience": 6,
              "seed": 0, "device": "auto", "gamma": 2.0, "alpha": 1.0, "n_points": 4096,
              "output": "build/learn/model.pt", "max_minutes": 0.0, "weights": "sqrt",
              "sampling": "balanced", "augment": True, "ignore_other": False},
}

#: Inclusive (low, high) bounds of the numeric settings (None: unbounded); a float must
#: also be finite. Outside them training fails late (torch, numpy) or silently does nothing.
LIMITS: dict[tuple[str, str], tuple[float | None, float | None]] = {
    ("data", "val_fraction"): (0.0, 0.9), ("data", "k"): (1, 256), ("data", "tile"): (1e-3, 1e5),
    ("data", "margin"): (0.0, 1e4), ("model", "widths"): (1, 4096), ("train", "epochs"): (1, None),
    ("train", "batch"): (1, 4096), ("train", "lr"): (1e-12, 10.0), ("train", "weight_decay"): (0.0, 10.0),
    ("train", "patience"): (0, None), ("train", "seed"): (0, 2**32 - 1), ("train", "gamma"): (0.0, 100.0),
    ("train", "alpha"): (0.0, 100.0), ("train", "n_points"): (0, None), ("train", "max_minutes"): (0.0, None),
}


#: The settings that name one of a few choices.
CHOICES: dict[tuple[str, str], tuple[str, ...]] = {
    ("model", "name"): MODELS, ("train", "weights"): ("sqrt", "inverse"),
    ("train", "sampling"): ("balanced", "uniform"),
}


def _check_limit(source: str, section: str, key: str, value: object) -> None:
    low, high = LIMITS[section, key]
    for number in value if isinstance(value, list) else [value]:
        if not (isinstance(number, int | float) and math.isfinite(number)
                and (low is None or number >= low) and (high is None or number <= high)):
            raise InputError(f"{source}: [{section}] {key} = {value!r}: expected numbers in "
                             f"{'-inf' if low is None else low}..{'inf' if high is None else high}")


def resolve_config(doc: dict, source: str = "<config>") -> dict:
    """``doc`` over :data:`DEFAULTS`, each value checked against the default's type."""
    config = copy.deepcopy(DEFAULTS)
    for section, values in doc.items():
        if section not in config or not isinstance(values, dict):
            raise InputError(f"{source}: unknown section [{section}] (have: {', '.join(config)})")
        for key, value in values.items():
            if key not in config[section]:
                raise InputError(f"{source}: [{section}] has no key {key!r} "
                                 f"(have: {', '.join(config[section])})")
            default = config[section][key]
            ok = (isinstance(value, bool) == isinstance(default, bool)) and (
                isinstance(value, type(default)) or (isinstance(default, float) and isinstance(value, int)))
            if not ok:
                raise InputError(f"{source}: [{section}] {key} = {value!r}: expected a "
                                 f"{type(default).__name__}")
            if (section, key) in LIMITS:
                _check_limit(source, section, key, value)
            config[section][key] = float(value) if isinstance(default, float) else value
    for (section, key), allowed in CHOICES.items():
        if config[section][key] not in allowed:
            raise InputError(f"{source}: [{section}] {key} = {config[section][key]!r}: expected one of {allowed}")
    for name in config["data"]["features"]:
        if name not in FEATURES:
            raise InputError(f"{source}: [data] features: unknown feature {name!r} (have: {', '.join(FEATURES)})")
    if config["model"]["name"] == "context" and len(config["model"]["widths"]) != len(config["data"]["scales"]):
        raise InputError(f"{source}: [model] widths needs one width per [data] scale "
                         f"({len(config['data']['scales'])})")
    return config


def load_config(path: str | Path) -> dict:
    """Read and resolve a training configuration TOML."""
    path = Path(path)
    refuse_special_file(path)
    try:
        doc = tomllib.loads(path.read_text("utf-8"))
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except UnicodeDecodeError as error:
        raise InputError(f"{path}: not a UTF-8 TOML file (byte {error.start}: {error.reason})") from None
    except OSError as error:
        raise InputError(f"{path}: cannot read: {error.strerror}") from None
    except tomllib.TOMLDecodeError as error:
        raise InputError(f"{path}: not valid TOML: {error}") from None
    return resolve_config(doc, str(path))
