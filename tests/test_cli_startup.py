"""``hdgis CMD --help`` stays fast: a subcommand's module imports no heavy library.

geopandas, pandas, scipy, trimesh, matplotlib and pyogrio together cost about a
second of start-up; the commands import them inside the function that runs.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

HEAVY = ("geopandas", "pandas", "pyogrio", "scipy", "trimesh", "matplotlib", "laspy")
LIGHT_COMMANDS = ("main", "info", "synth", "simulate", "render", "pipeline", "xodr", "register",
                  "annotate", "transfer", "evaluate")


@pytest.mark.parametrize("module", LIGHT_COMMANDS)
def test_command_module_imports_no_heavy_library(module: str) -> None:
    code = (f"import sys; import hdgis.cli.{module}\n"
            f"print(','.join(m for m in {HEAVY!r} if m in sys.modules))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "", f"hdgis.cli.{module} imports {result.stdout.strip()}"


def test_synth_package_names_resolve_lazily() -> None:
    import hdgis.synth

    assert "sample" in dir(hdgis.synth) and callable(hdgis.synth.sample)
    assert hdgis.synth.SynthConfig().density > 0
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        hdgis.synth.nope  # noqa: B018
