"""Shared CLI options: one definition each, -v/-q anywhere on the line, shell completion."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from hdgis.cli.main import SUBCOMMANDS, cli

CLI = Path(__file__).resolve().parents[1] / "hdgis" / "cli"
XODR = Path(__file__).resolve().parents[1] / "sample_data" / "town.xodr"
#: Options defined once, in hdgis/cli/_options.py: no command module spells them itself.
SHARED = ("--overwrite", "--progress", "--no-progress", "--assume-crs", "--verbose", "--quiet",
          "--classes", "--min-fitness")


@pytest.mark.parametrize("module", sorted(p.name for p in CLI.glob("*.py") if p.name != "_options.py"))
def test_shared_options_are_not_redefined_in_a_command(module: str) -> None:
    source = (CLI / module).read_text(encoding="utf-8")
    redefined = [name for name in SHARED if re.search(rf"click\.option\([^)]*['\"]{name}['\"]", source)]
    assert not redefined, f"{module} defines {redefined} itself; use hdgis.cli._options"


def _leaf_commands():
    for name in SUBCOMMANDS:
        command = cli.get_command(None, name)
        subs = getattr(command, "commands", None)
        yield from ([(name, sub) for sub in subs] if subs else [(name,)])


@pytest.mark.parametrize("path", list(_leaf_commands()), ids=" ".join)
def test_every_command_takes_v_and_q_after_the_subcommand(path: tuple[str, ...]) -> None:
    result = CliRunner().invoke(cli, [*path, "--help"])
    assert result.exit_code == 0, result.output
    assert "-v, --verbose" in result.output and "-q, --quiet" in result.output
    if "--overwrite" in result.output:
        assert re.search(r"--overwrite\s+(Replace|Don't count)", result.output)


def test_v_adds_log_output_before_or_after_the_subcommand() -> None:
    quiet = CliRunner().invoke(cli, ["info", str(XODR)])
    assert quiet.exit_code == 0 and quiet.stderr == ""
    for args in (["-v", "info", str(XODR)], ["info", str(XODR), "-v"], ["info", "-v", str(XODR)]):
        result = CliRunner().invoke(cli, args)
        assert result.exit_code == 0, result.output
        assert re.fullmatch(r"hdgis: info: done in [\d.]+ s, peak memory \d+ MiB\n", result.stderr), args
    assert CliRunner().invoke(cli, ["-v", "info", str(XODR), "-q"]).stderr == ""  # the counts add up


def test_v_after_the_subcommand_gives_the_traceback_of_an_internal_error(tmp_path, monkeypatch) -> None:
    from hdgis.xodr.road import RoadGeometry

    def boom(*args, **kwargs):
        raise ValueError("a planted bug")

    monkeypatch.setattr(RoadGeometry, "lane_mesh", boom)
    plain = CliRunner().invoke(cli, ["xodr2gpkg", str(XODR), "-o", str(tmp_path / "a.gpkg")])
    assert plain.exit_code == 1 and "Traceback" not in plain.stderr
    verbose = CliRunner().invoke(cli, ["xodr2gpkg", str(XODR), "-o", str(tmp_path / "a.gpkg"), "-v"])
    assert verbose.exit_code == 1 and "Traceback (most recent call last)" in verbose.stderr
    assert "in boom" in verbose.stderr


def test_no_progress_is_still_accepted() -> None:
    for name in ("annotate", "train", "predict"):
        help_text = CliRunner().invoke(cli, [name, "--help"]).output
        assert "--progress / --no-progress" in help_text, name


def test_shell_completion_as_the_readme_documents_it() -> None:
    env = {**os.environ, "_HDGIS_COMPLETE": "bash_complete", "COMP_WORDS": "hdgis synth --ove",
           "COMP_CWORD": "2", "PYTHONPATH": str(CLI.parents[1])}
    code = "import sys; sys.argv[0] = 'hdgis'; from hdgis.cli.main import cli; cli()"
    result = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert result.stdout.split() == ["plain,--overwrite"], result.stderr
    env["COMP_WORDS"], env["COMP_CWORD"] = "hdgis ann", "1"
    result = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert result.stdout.split() == ["plain,annotate"], result.stderr
