"""``hdgis CMD --help`` stays fast: a subcommand's module imports no heavy library.

numpy, geopandas, pandas, scipy, trimesh, matplotlib, pyogrio, laspy and the native
stacks (torch, embreex, small_gicp, open3d) together cost seconds of start-up; the
commands import them inside the function that runs, so neither importing a command's
module nor its ``--help`` may load any of them. This checks what is imported, not
how long it takes: bench/startup_bench.py prints the times.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

from hdgis.cli.main import SUBCOMMANDS

HEAVY = ("numpy", "geopandas", "pandas", "pyogrio", "pyproj", "shapely", "scipy", "trimesh",
         "matplotlib", "laspy", "lazrs", "lxml", "torch", "sklearn", "embreex", "small_gicp",
         "open3d", "mapbox_earcut", "tqdm", "PIL", "sqlite3")
COMMAND_MODULES = sorted({module for module, _, _ in SUBCOMMANDS.values()} | {"hdgis.cli.main"})


def _heavy_after(code: str) -> list[str]:
    probe = f"{code}\nimport sys\nprint('HEAVY:' + ','.join(m for m in {HEAVY!r} if m in sys.modules))"
    result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    line = result.stdout.strip().splitlines()[-1]  # after the help text, if any
    assert line.startswith("HEAVY:"), result.stdout
    return [name for name in line.removeprefix("HEAVY:").split(",") if name]


@pytest.mark.parametrize("module", COMMAND_MODULES)
def test_command_module_imports_no_heavy_library(module: str) -> None:
    assert _heavy_after(f"import {module}") == [], f"{module} imports them at import time"


@pytest.mark.parametrize("command", ["", *SUBCOMMANDS])
def test_help_imports_no_heavy_library(command: str) -> None:
    args = [command, "--help"] if command else ["--help"]
    code = (f"import sys; sys.argv = ['hdgis', *{args!r}]\nfrom hdgis.cli.main import cli\n"
            "try:\n    cli()\nexcept SystemExit as done:\n    assert done.code == 0, done.code")
    assert _heavy_after(code) == [], f"hdgis {command} --help imports them"


def test_synth_package_names_resolve_lazily() -> None:
    import hdgis.synth

    assert "sample" in dir(hdgis.synth) and callable(hdgis.synth.sample)
    assert hdgis.synth.SynthConfig().density > 0
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        hdgis.synth.nope  # noqa: B018


def test_conversion_imports_only_what_it_writes_with(tmp_path) -> None:
    """A whole ``xodr2gpkg`` run (styles included) loads no GIS stack and no URL/e-mail machinery."""
    source = tmp_path / "straight.xodr"
    source.write_text(
        '<OpenDRIVE><header revMajor="1" revMinor="6"/><road id="1" length="20" junction="-1">'
        '<planView><geometry s="0" x="0" y="0" hdg="0" length="20"><line/></geometry></planView>'
        '<lanes><laneSection s="0"><center><lane id="0" type="none"/></center><right>'
        '<lane id="-1" type="driving"><width sOffset="0" a="3.5" b="0" c="0" d="0"/></lane>'
        '</right></laneSection></lanes></road></OpenDRIVE>')
    args = ["hdgis", "xodr2gpkg", str(source), "-o", str(tmp_path / "out.gpkg"), "--overwrite"]
    code = (f"import sys; sys.argv = {args!r}\nfrom hdgis.cli.main import cli\n"
            "try:\n    cli()\nexcept SystemExit as done:\n    assert done.code in (0, None), done.code")
    loaded = _heavy_after(code)
    # the parser, the arrays, the valid footprints (shapely's plan union) and the writer
    assert set(loaded) <= {"numpy", "lxml", "shapely", "sqlite3"}, loaded
    probe = code + "\nimport sys\nprint('HEAVY:' + ','.join(m for m in ('urllib.request', 'http.client', " \
                   "'email', 'xml.sax') if m in sys.modules))"
    result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "out.gpkg").exists()
    assert result.stdout.strip().splitlines()[-1] == "HEAVY:", result.stdout


def test_quoteattr_quotes_as_the_standard_library_does() -> None:
    from xml.sax.saxutils import quoteattr as standard

    from hdgis._xml import quoteattr

    for text in ["", "plain", 'a<b & "c"', "it's", "\"it's\"", "tab\there\nnew\rline", "é > ü"]:
        assert quoteattr(text) == standard(text)
