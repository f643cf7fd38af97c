"""TOML out (the standard library reads TOML but does not write it).

>>> print(dump_toml({"synth": {"density": 100.0, "layers": ["Lane", "RoadMark"], "seed": 0}}, "made by hdgis"))
# made by hdgis
<BLANKLINE>
[synth]
density = 100.0
layers = ["Lane", "RoadMark"]
seed = 0
<BLANKLINE>
"""

from __future__ import annotations

import json
import math
from typing import Any


def toml_value(value: Any) -> str:
    r"""One TOML value: bool, int, finite float, str or a list of them.

    >>> toml_value((1, 2.5)), toml_value(True)
    ('[1, 2.5]', 'true')
    >>> import tomllib
    >>> tomllib.loads("x = " + toml_value('a "b" \\ c'))["x"] == 'a "b" \\ c'
    True
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"TOML has no value for {value!r} here")
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)  # JSON's string escapes are TOML's
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(item) for item in value) + "]"
    raise TypeError(f"no TOML form for {type(value).__name__} {value!r}")


def dump_toml(tables: dict[str, dict[str, Any]], comment: str = "") -> str:
    """Tables of plain values as TOML text, under ``comment`` lines (``# ...``)."""
    lines = [f"# {line}" for line in comment.splitlines()] + ([""] if comment else [])
    for name, values in tables.items():
        lines.append(f"[{name}]")
        lines += [f"{key} = {toml_value(value)}" for key, value in values.items()]
        lines.append("")
    return "\n".join(lines)
