"""``--config FILE.toml`` and the ``<output>.config.toml`` every run writes beside its output: a run
repeated from that file gives the same output (synth, simulate, transfer, register, annotate; train
from the ``CHECKPOINT.toml`` it writes)."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from hdgis.cli.main import cli
from hdgis.lasio import PointCloud, read_cloud, write_cloud
from hdgis.xodr.samples import lane_xml, single_road

CONFIGURED = ("synth", "simulate", "register", "transfer", "annotate")


@pytest.fixture(scope="module")
def road(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("map") / "road.xodr"
    path.write_text(single_road(geometry="<line/>", length=40.0,
                                right=[lane_xml(-1), lane_xml(-2, 2.0, lane_type="sidewalk")]))
    return path


def run(args: list[str]) -> str:
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 0, result.output
    return result.output


def same_cloud(a: Path, b: Path) -> None:
    one, two = read_cloud(a), read_cloud(b)
    np.testing.assert_array_equal(one.xyz, two.xyz)
    assert one.dims.keys() == two.dims.keys()
    for name, values in one.dims.items():
        np.testing.assert_array_equal(values, two.dims[name], err_msg=name)


@pytest.mark.parametrize("command", CONFIGURED)
def test_the_commands_take_a_config_file(command: str) -> None:
    assert "--config FILE.toml" in run([command, "--help"])


def test_synth_repeated_from_its_resolved_file_gives_the_same_cloud(road: Path, tmp_path: Path) -> None:
    first = tmp_path / "first.laz"
    run(["synth", str(road), "-o", str(first), "--density", "7", "--seed", "4", "--sampling", "random"])
    resolved = tmp_path / "first.config.toml"
    table = tomllib.loads(resolved.read_text())["synth"]
    assert table["density"] == 7.0 and table["seed"] == 4 and table["sampling"] == "random"
    assert table["map_path"] == str(road) and "overwrite" not in table
    again = tmp_path / "again.laz"
    run(["synth", "--config", str(resolved), "-o", str(again)])
    same_cloud(first, again)
    # the second run's own resolved file differs from the first only in the output
    second = tomllib.loads((tmp_path / "again.config.toml").read_text())["synth"]
    assert {**second, "output": str(first)} == table


def test_the_command_line_wins_over_the_file(road: Path, tmp_path: Path) -> None:
    config = tmp_path / "mine.toml"
    config.write_text(f'[synth]\nmap_path = "{road}"\ndensity = 3.0\nseed = 1\n')
    run(["synth", "--config", str(config), "-o", str(tmp_path / "a.laz"), "--density", "6"])
    table = tomllib.loads((tmp_path / "a.config.toml").read_text())["synth"]
    assert table["density"] == 6.0 and table["seed"] == 1


@pytest.mark.parametrize("text, message", [
    ("[synth]\ndensty = 3.0\n", "[synth] densty: not settings of `hdgis synth`"),
    ("[register]\nmethod = 'gicp'\n", "has no [synth] table (it has: register)"),
    ("[synth\n", "not a TOML file"),
    ("[synth]\ndensity = -1.0\n", "Invalid value for '--density'"),
])
def test_a_bad_config_file_is_refused_with_its_name(road: Path, tmp_path: Path, text: str, message: str) -> None:
    config = tmp_path / "bad.toml"
    config.write_text(text)
    result = CliRunner().invoke(cli, ["synth", str(road), "-o", str(tmp_path / "a.laz"), "--config", str(config)])
    assert result.exit_code == 2 and message in result.output, result.output
    assert not (tmp_path / "a.laz").exists()


def test_the_resolved_file_is_an_output_refused_without_overwrite(road: Path, tmp_path: Path) -> None:
    user_file = tmp_path / "a.config.toml"
    user_file.write_text("# the user's own notes\n")
    result = CliRunner().invoke(cli, ["synth", str(road), "-o", str(tmp_path / "a.laz"), "--density", "3"])
    assert result.exit_code == 1 and "a.config.toml" in result.output and "--overwrite" in result.output
    assert user_file.read_text() == "# the user's own notes\n" and not (tmp_path / "a.laz").exists()


def test_simulate_repeated_from_its_resolved_file_gives_the_same_scan(road: Path, tmp_path: Path) -> None:
    first = tmp_path / "scan.laz"
    run(["simulate", str(road), "-o", str(first), "--beams", "8", "--h-res", "4", "--max-length", "20",
         "--fov", "-20,10", "--seed", "2"])
    table = tomllib.loads((tmp_path / "scan.config.toml").read_text())["simulate"]
    assert table["fov"] == [-20.0, 10.0] and table["beams"] == 8
    again = tmp_path / "again.laz"
    run(["simulate", "--config", str(tmp_path / "scan.config.toml"), "-o", str(again)])
    same_cloud(first, again)
    assert (tmp_path / "again.transform.json").read_text() == (tmp_path / "scan.transform.json").read_text()


def test_transfer_repeated_from_its_resolved_file_gives_the_same_labels(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    synth_xyz = rng.uniform(0, 20, (3000, 3))
    synth = PointCloud(synth_xyz, {"class_id": rng.integers(0, 3, 3000).astype(np.int16)})
    scan = PointCloud(synth_xyz[:2000] + rng.normal(0, 0.02, (2000, 3)), {})
    write_cloud(tmp_path / "synth.laz", synth)
    write_cloud(tmp_path / "scan.laz", scan)
    first = tmp_path / "labelled.laz"
    run(["transfer", str(tmp_path / "synth.laz"), str(tmp_path / "scan.laz"), "-o", str(first),
         "--k", "3", "--max-distance", "0.2"])
    again = tmp_path / "again.laz"
    run(["transfer", "--config", str(tmp_path / "labelled.config.toml"), "-o", str(again)])
    same_cloud(first, again)
    assert tomllib.loads((tmp_path / "again.config.toml").read_text())["transfer"]["k"] == 3


#: Façades and poles on both sides: registration needs vertical structure to fix x, y, heading.
FURNITURE = "".join(
    f'<object id="b{i}" type="building" s="{s}" t="{t}" zOffset="0" length="8" width="4" height="6" hdg="0"/>'
    f'<object id="p{i}" type="pole" s="{s + 6}" t="{t / 2}" zOffset="0" radius="0.1" height="4"/>'
    for i, (s, t) in enumerate([(6, -12), (20, 12), (30, -12)]))


@pytest.fixture(scope="module")
def street(tmp_path_factory) -> tuple[Path, Path]:
    """A furnished road and a short simulated scan of it."""
    folder = tmp_path_factory.mktemp("street")
    road = folder / "street.xodr"
    road.write_text(single_road(geometry="<line/>", length=40.0, objects=FURNITURE,
                                right=[lane_xml(-1), lane_xml(-2, 2.0, lane_type="sidewalk")]))
    run(["simulate", str(road), "-o", str(folder / "scan.laz"), "--beams", "16", "--h-res", "1",
         "--max-length", "40", "--seed", "1"])
    return road, folder / "scan.laz"


def test_register_repeated_from_its_resolved_file_gives_the_same_transform(street, tmp_path: Path) -> None:
    road, scan = street
    synth = tmp_path / "synth.laz"
    run(["synth", str(road), "-o", str(synth), "--density", "20"])
    first = tmp_path / "T.json"
    run(["register", str(synth), str(scan), "-o", str(first), "--max-distance", "0.3", "--min-fitness", "0",
         "--apply-to", str(tmp_path / "moved.laz")])
    table = tomllib.loads((tmp_path / "T.config.toml").read_text())["register"]
    assert table["max_distance"] == 0.3 and table["apply_to"] == str(tmp_path / "moved.laz")
    again = tmp_path / "again.json"
    run(["register", "--config", str(tmp_path / "T.config.toml"), "-o", str(again),
         "--apply-to", str(tmp_path / "moved_again.laz")])
    one, two = json.loads(first.read_text()), json.loads(again.read_text())
    assert one["transform"] == two["transform"] and one["composed"] == two["composed"]
    same_cloud(tmp_path / "moved.laz", tmp_path / "moved_again.laz")


def test_annotate_repeated_from_its_resolved_file_gives_the_same_labels(street, tmp_path: Path) -> None:
    road, scan = street
    first = tmp_path / "labelled.laz"
    run(["annotate", str(road), str(scan), "-o", str(first), "--density", "20", "--min-fitness", "0",
         "--no-progress"])
    table = tomllib.loads((tmp_path / "labelled.config.toml").read_text())["annotate"]
    assert table["density"] == 20.0 and table["map_path"] == str(road)
    again = tmp_path / "again.laz"
    run(["annotate", "--config", str(tmp_path / "labelled.config.toml"), "-o", str(again), "--no-progress"])
    same_cloud(first, again)


def test_train_repeated_from_its_resolved_file_gives_the_same_weights(tmp_path: Path) -> None:
    """``hdgis train`` writes its resolved configuration as CHECKPOINT.toml: training again
    from it gives the same weights."""
    torch = pytest.importorskip("torch", reason="hdgis train needs torch (the `learn` extra)")
    rng = np.random.default_rng(0)
    ground = np.c_[rng.uniform(0, 12, (3000, 2)), rng.normal(0, 0.01, 3000)]
    wall = np.c_[rng.uniform(0, 12, 1500), np.full(1500, 6.0), rng.uniform(0, 5, 1500)]
    xyz = np.concatenate([ground, wall]) + [500_000.0, 5_700_000.0, 50.0]
    truth = np.r_[np.full(3000, 11), np.full(1500, 8)].astype(np.int16)  # driving, building
    write_cloud(tmp_path / "scene.laz", PointCloud(xyz, {"truth": truth}))
    (tmp_path / "train.toml").write_text(
        f'[data]\ntrain = ["{tmp_path / "scene.laz"}"]\nlabel = "truth"\n'
        'features = ["height", "planarity", "verticality"]\nscales = [0.3, 1.2]\nk = 8\ntile = 8.0\n'
        'margin = 1.0\n[model]\nwidths = [16, 16]\n'
        f'[train]\nepochs = 2\nbatch = 2\noutput = "{tmp_path / "a.pt"}"\n')
    run(["train", str(tmp_path / "train.toml"), "--device", "cpu", "--no-progress"])
    run(["train", str(tmp_path / "a.toml"), "-o", str(tmp_path / "b.pt"), "--no-progress"])
    a, b = (torch.load(tmp_path / name, weights_only=True) for name in ("a.pt", "b.pt"))
    assert a["config"] == {**b["config"], "train": {**b["config"]["train"], "output": str(tmp_path / "a.pt")}}
    assert a["state_dict"].keys() == b["state_dict"].keys()
    for key, value in a["state_dict"].items():
        assert torch.equal(value, b["state_dict"][key]), key
