"""hdgis.learn: the loop learns, the loss is the formula, predictions are order-free and
cover every point once, checkpoints load with weights_only, mismatches exit 2."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

torch = pytest.importorskip("torch", reason="hdgis.learn needs torch (the `learn` extra)")

from click.testing import CliRunner  # noqa: E402

from hdgis.cli.main import cli  # noqa: E402
from hdgis.errors import InputError  # noqa: E402
from hdgis.lasio import PointCloud, write_cloud  # noqa: E402
from hdgis.learn.data import IGNORE, cloud_blocks, tiles  # noqa: E402
from hdgis.learn.models import focal_ce_loss  # noqa: E402
from hdgis.learn.predict import Predictor  # noqa: E402
from hdgis.learn.checkpoint import load_checkpoint, restore_model, save_checkpoint  # noqa: E402
from hdgis.learn.config import resolve_config  # noqa: E402
from hdgis.learn.train import train  # noqa: E402

# number_of_returns is a LAS bit field: predict must read it from a file too
FEATURES = ["height", "linearity", "planarity", "scattering", "verticality", "intensity", "number_of_returns"]


def scene(seed: int = 0) -> tuple[PointCloud, np.ndarray]:
    """A 16 m x 8 m street corner: ground (other, 0), a wall (building, 7), two poles
    (pole, 8) and a crown (tree, 3), in thesis9 model ids, with catalog ids in ``truth``."""
    rng = np.random.default_rng(seed)
    parts, labels = [], []
    g = np.c_[rng.uniform(0, 16, (5000, 2)), rng.normal(0, 0.01, 5000)]
    parts.append(g); labels.append(np.full(len(g), -1))
    w = np.c_[rng.uniform(0, 16, 2500), 7.5 + rng.normal(0, 0.01, 2500), rng.uniform(0, 6, 2500)]
    parts.append(w); labels.append(np.full(len(w), 8))        # catalog id of building
    for x in (3.0, 11.0):
        a = rng.uniform(0, 2 * np.pi, 500)
        p = np.c_[x + 0.08 * np.cos(a), 3 + 0.08 * np.sin(a), rng.uniform(0, 5, 500)]
        parts.append(p); labels.append(np.full(len(p), 9))    # pole
    v = rng.normal(size=(2000, 3))
    v = v / np.linalg.norm(v, axis=1, keepdims=True) * rng.uniform(1.0, 2.0, (2000, 1))
    parts.append(v + [7.0, 3.0, 6.0]); labels.append(np.full(2000, 4))  # tree crown
    xyz = np.concatenate(parts) + [500_000.0, 5_700_000.0, 50.0]
    truth = np.concatenate(labels).astype(np.int16)
    dims = {"intensity": rng.integers(1000, 60000, len(xyz)).astype(np.uint16),
            "number_of_returns": np.ones(len(xyz), np.uint8), "truth": truth}
    return PointCloud(xyz, dims), truth


def config(tmp: Path, **train_options) -> dict:
    return resolve_config({
        "data": {"label": "truth", "features": FEATURES, "scales": [0.2, 0.8], "k": 8,
                 "tile": 10.0, "margin": 2.0},
        "model": {"widths": [32, 48]},
        "train": {"epochs": 60, "batch": 4, "lr": 0.01, "patience": 100, "output": str(tmp / "m.pt"),
                  **train_options}})


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> tuple[dict, Path, PointCloud]:
    tmp = tmp_path_factory.mktemp("learn")
    cloud, _ = scene()
    cfg = config(tmp)
    from hdgis.catalog import load_catalog
    from hdgis.learn.data import model_labels
    catalog = load_catalog()
    labels = model_labels(cloud, "truth", catalog.remap("thesis9"), catalog)
    d = cfg["data"]
    blocks = cloud_blocks(cloud, d["features"], d["scales"], d["k"], d["tile"], d["margin"], labels)
    checkpoint = train(cfg, progress=False, blocks=(blocks, blocks))
    return checkpoint, tmp / "m.pt", cloud


def test_context_model_overfits_a_tiny_block(trained) -> None:
    checkpoint, _, _ = trained
    assert max(h["oa"] for h in checkpoint["history"]) >= 0.99


def test_focal_loss_equals_its_formula() -> None:
    logits = torch.tensor([[2.0, 0.0, -1.0], [0.5, 1.5, 0.0], [0.0, 0.0, 3.0]])
    target = torch.tensor([0, 0, IGNORE])
    weight = torch.tensor([2.0, 1.0, 0.5])
    gamma, alpha = 2.0, 0.5
    # by hand: softmax probability of the true class of each scored point
    p0 = math.exp(2.0) / (math.exp(2.0) + 1.0 + math.exp(-1.0))
    p1 = math.exp(0.5) / (math.exp(0.5) + math.exp(1.5) + 1.0)
    expected = sum(-2.0 * math.log(p) * (1 + alpha * (1 - p) ** gamma) for p in (p0, p1)) / 2
    got = float(focal_ce_loss(logits, target, weight, gamma, alpha))
    assert got == pytest.approx(expected, rel=1e-6)
    assert expected == pytest.approx(2.0690, abs=1e-4)  # the numbers above, worked out once


def test_predictions_do_not_depend_on_point_order(trained) -> None:
    _, path, cloud = trained
    predictor = Predictor(path, tile=5.0)  # several tiles: their seams are exercised
    first = predictor.predict_cloud(cloud)
    order = np.random.default_rng(1).permutation(len(cloud))
    again = predictor.predict_cloud(cloud.subset(order))
    assert np.array_equal(again.class_id, first.class_id[order])
    np.testing.assert_allclose(again.confidence, first.confidence[order], atol=1e-5)


def test_predictions_do_not_depend_on_the_number_of_threads(trained) -> None:
    _, path, cloud = trained
    predictor = Predictor(path, tile=5.0)  # several tiles: their seams are exercised
    one = predictor.predict(cloud.xyz, cloud.dims, workers=1)
    three = predictor.predict(cloud.xyz, cloud.dims, workers=3)
    assert np.array_equal(one.class_id, three.class_id)
    assert np.array_equal(one.confidence, three.confidence)
    assert np.all(three.blocks == 1)


def test_a_scan_that_writes_zero_returns_is_read_as_single_returns(trained) -> None:
    # LAS says every echo is return 1 of at least 1; simulators and converters that write 0
    # must not feed the model a value it never saw (on the held-out scan of the acceptance
    # bench, zeros took the shipped model's 9-class accuracy from 0.76 to 0.42)
    _, path, cloud = trained
    predictor = Predictor(path)
    ones = predictor.predict_cloud(cloud)
    zero = {**cloud.dims, "number_of_returns": np.zeros(len(cloud), np.uint8)}
    zeros = predictor.predict(cloud.xyz, zero)
    assert np.array_equal(zeros.class_id, ones.class_id)
    assert np.array_equal(zeros.confidence, ones.confidence)


def test_height_features_ignore_isolated_echoes_under_the_road_and_above_it() -> None:
    # multipath echoes under the road and dust above it: one such echo used to set the
    # ground (or the top) of every point within 3 m around it
    from hdgis.learn.features import build_pyramid, voxel_features
    rng = np.random.default_rng(4)
    floor = np.c_[rng.uniform(0, 20, (40_000, 2)), rng.normal(0, 0.01, 40_000)]
    spots = rng.uniform(2, 18, (6, 2))
    outliers = np.c_[np.r_[spots, spots], np.r_[np.full(6, -3.0), np.full(6, 15.0)]]
    xyz = np.r_[floor, outliers]
    pyramid = build_pyramid(xyz, (0.2, 0.6), 8)
    features = voxel_features(pyramid, {}, ["height", "top"])
    on_floor = np.abs(pyramid.levels[0].xyz[:, 2]) < 0.5
    assert on_floor.sum() > 9000
    assert np.abs(features[on_floor, 0]).max() < 0.1    # height above the floor, not the echo
    assert features[on_floor, 1].max() < 0.1            # the top of the floor, not the dust


def test_feature_jitter_changes_heights_and_intensity_but_not_labels_or_shape() -> None:
    from hdgis.learn.train import jitter_features
    rng = np.random.default_rng(3)
    f = rng.normal(size=(50, 4)).astype(np.float32) + 2.0
    original = f.copy()
    columns = ["height", "intensity", "linearity@0.2", "number_of_returns"]
    seen_zero, factors = False, []
    for _ in range(40):
        out = jitter_features(f, columns, rng)
        ratio = out[:, 0] / f[:, 0]
        assert np.allclose(ratio, ratio[0]) and 0.8 - 1e-6 <= ratio[0] <= 1.25 + 1e-6
        factors.append(ratio[0])
        seen_zero |= bool(np.all(out[:, 1] == 0))
        assert np.abs(out[:, 2] - f[:, 2]).max() < 0.2              # small noise on shapes
        assert np.array_equal(out[:, 3], f[:, 3])                   # counts untouched
    assert seen_zero and np.ptp(factors) > 0.2
    assert np.array_equal(f, original)                              # the block is not modified


def test_a_larger_prediction_tile_keeps_nearly_every_label(trained) -> None:
    _, path, cloud = trained
    small = Predictor(path, tile=5.0).predict_cloud(cloud)
    default = Predictor(path).predict_cloud(cloud)   # twice the 10 m training tile
    assert np.all(default.blocks == 1)
    assert np.mean(small.class_id == default.class_id) >= 0.97
    with pytest.raises(InputError, match="at least the margin"):
        Predictor(path, tile=1.0)


def test_a_model_of_the_nine_classes_only_never_predicts_other(tmp_path) -> None:
    from hdgis.catalog import load_catalog
    from hdgis.learn.data import model_labels

    cloud, _ = scene()
    cfg = config(tmp_path, epochs=30, ignore_other=True)
    catalog = load_catalog()
    labels = model_labels(cloud, "truth", catalog.remap("thesis9"), catalog)
    d = cfg["data"]
    blocks = cloud_blocks(cloud, d["features"], d["scales"], d["k"], d["tile"], d["margin"], labels)
    checkpoint = train(cfg, progress=False, blocks=(blocks, blocks))
    assert max(h["oa"] for h in checkpoint["history"]) >= 0.95      # scored on the object voxels only
    prediction = Predictor(tmp_path / "m.pt").predict_cloud(cloud)
    assert not np.any(prediction.model_class == 0)
    objects = labels > 0
    assert np.mean(prediction.model_class[objects] == labels[objects]) >= 0.95


def test_every_point_gets_exactly_one_prediction(trained) -> None:
    _, path, cloud = trained
    assert np.all(Predictor(path, tile=5.0).predict_cloud(cloud).blocks == 1)
    xy = np.random.default_rng(2).uniform(-30, 30, (5000, 2))
    cores, seen = [], np.zeros(len(xy), int)
    for core, block in tiles(xy, tile=7.0, margin=1.5):
        assert np.isin(core, block).all()
        seen[core] += 1
        cores.append(core)
    assert np.all(seen == 1)


def test_checkpoint_round_trips_with_weights_only(trained, tmp_path) -> None:
    checkpoint, path, _ = trained
    loaded = torch.load(path, weights_only=True)
    assert loaded["classes"] == {"remap": "thesis9", "version": 1, "names": checkpoint["classes"]["names"]}
    assert loaded["features"] == FEATURES and (path.with_suffix(".toml")).is_file()
    again = save_checkpoint(loaded, tmp_path / "copy.pt")
    a, b = restore_model(load_checkpoint(path)), restore_model(load_checkpoint(again))
    for (k, v), (k2, v2) in zip(a.state_dict().items(), b.state_dict().items()):
        assert k == k2 and torch.equal(v, v2)


@pytest.mark.parametrize("change, message", [
    (lambda c: c["classes"].update(version=99), "do not match the catalog"),
    (lambda c: c.update(features=[*c["features"], "colour"]), "cannot compute: colour"),
])
def test_mismatched_checkpoint_is_refused_with_exit_2(trained, tmp_path, change, message) -> None:
    _, path, cloud = trained
    bad = load_checkpoint(path)
    change(bad)
    save_checkpoint(bad, tmp_path / "bad.pt")
    scan = write_cloud(tmp_path / "scan.las", cloud)
    result = CliRunner().invoke(cli, ["predict", str(scan), "-o", str(tmp_path / "p.las"),
                                      "--model", str(tmp_path / "bad.pt"), "--no-progress"])
    assert result.exit_code == 2, result.output
    assert message in result.output and len(result.output.strip().splitlines()) == 1
    with pytest.raises(InputError, match=message):
        Predictor(tmp_path / "bad.pt")


def test_predict_cli_writes_labels_that_evaluate_scores(trained, tmp_path) -> None:
    _, path, cloud = trained
    scan = write_cloud(tmp_path / "scan.laz", cloud)
    out = tmp_path / "pred.laz"
    result = CliRunner().invoke(cli, ["predict", str(scan), "-o", str(out), "--model", str(path),
                                      "--no-progress", "--chunk", "3000"])
    assert result.exit_code == 0, result.output
    from hdgis.lasio import read_cloud
    pred = read_cloud(out)
    assert len(pred) == len(cloud) and {"class_id", "confidence", "truth"} <= set(pred.dims)
    assert np.mean(pred.dims["class_id"] == cloud.dims["truth"]) > 0.95
    scored = CliRunner().invoke(cli, ["evaluate", str(out), "--truth", "truth", "--remap", "thesis9"])
    assert scored.exit_code == 0 and "Accuracy" in scored.output


def test_a_config_with_an_unknown_key_is_refused(tmp_path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("[train]\nepoch = 3\n")
    result = CliRunner().invoke(cli, ["train", str(bad)])
    assert result.exit_code == 2 and "has no key 'epoch'" in result.output


@pytest.mark.parametrize("line, message", [
    ('sampling = "rare"', "[train] sampling = 'rare': expected one of ('balanced', 'uniform')"),
    ('weights = "log"', "[train] weights = 'log': expected one of ('sqrt', 'inverse')"),
])
def test_a_config_naming_an_unknown_choice_is_refused(tmp_path, line, message) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(f"[train]\n{line}\n")
    result = CliRunner().invoke(cli, ["train", str(bad)])
    assert result.exit_code == 2 and message in result.output


def test_predict_uses_the_shipped_model_without_model(tmp_path) -> None:
    cloud, _ = scene(3)
    scan = write_cloud(tmp_path / "scan.laz", cloud)
    result = CliRunner().invoke(cli, ["predict", str(scan), "-o", str(tmp_path / "p.laz"), "--no-progress"])
    assert result.exit_code == 0, result.output
    assert "labelled by context.pt" in result.output


def test_balanced_sampling_draws_tiles_with_rare_classes_more_often() -> None:
    from hdgis.learn.data import Block
    from hdgis.learn.train import block_sampler

    def block(labels: list[int]) -> Block:
        return Block(np.zeros(3), None, np.zeros((len(labels), 1), np.float32), np.array(labels), np.zeros(0), np.zeros(0))
    common = [block([0] * 100) for _ in range(9)]
    rare = block([0] * 90 + [5] * 10)   # the only tile holding class 5
    draw = block_sampler([*common, rare], classes=6, kind="balanced")
    drawn = np.concatenate([draw(np.random.default_rng(i)) for i in range(200)])
    # half the probability follows the weight mass (21.6 of 39.4), half is even: 0.32
    assert 0.30 < np.mean(drawn == 9) < 0.35    # uniform sampling would give 0.1
    uniform = block_sampler([*common, rare], classes=6, kind="uniform")
    assert sorted(uniform(np.random.default_rng(0)).tolist()) == list(range(10))


def _furnish_tool():
    import importlib.util
    import sys

    repo = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("furnish_map", repo / "tools" / "furnish_map.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["furnish_map"] = module
    spec.loader.exec_module(module)
    return module, repo


def test_extended_furniture_adds_delineators_boards_and_booths_and_keeps_basic_maps(tmp_path) -> None:
    from hdgis.xodr import read_xodr

    module, repo = _furnish_tool()
    town = str(repo / "sample_data" / "town.xodr")
    basic, again, extended = tmp_path / "b.xodr", tmp_path / "b2.xodr", tmp_path / "e.xodr"
    assert module.main([town, "-o", str(basic), "--seed", "3"]) == 0
    assert module.main([town, "-o", str(again), "--seed", "3", "--variety", "basic", "--spacing", "5", "18"]) == 0
    assert basic.read_bytes() == again.read_bytes()        # the defaults are the basic set
    assert module.main([town, "-o", str(extended), "--seed", "3", "--variety", "extended",
                        "--spacing", "3", "10"]) == 0
    layers = read_xodr(extended)
    objects = layers["RoadObject"]
    delineators = objects[objects["Name"] == "permanentDelineator"]
    booths = objects[objects["Name"] == "booth"]
    boards = layers["RoadSignal"][layers["RoadSignal"]["Name"] == "directionBoard"]
    assert len(delineators) and len(booths) and len(boards)
    assert (booths["Type"] == "building").all() and (delineators["Type"] == "pole").all()
    assert len(objects) > len(read_xodr(basic)["RoadObject"])  # denser spacing, more elements


def test_furnished_map_adds_furniture_beside_the_lanes_only(tmp_path) -> None:
    from shapely import points

    from hdgis.xodr import read_xodr

    module, repo = _furnish_tool()
    out = tmp_path / "town_f.xodr"
    assert module.main([str(repo / "sample_data" / "town.xodr"), "-o", str(out), "--seed", "3"]) == 0
    before, after = read_xodr(repo / "sample_data" / "town.xodr"), read_xodr(out)
    new = after["RoadObject"][after["RoadObject"]["ObjectID"].astype(str).str.startswith("furn")]
    assert len(new) > 20 and len(after["RoadSignal"]) > len(before["RoadSignal"])
    names = set(new["Name"])
    assert {"fence", "wall", "tree", "building"} <= names
    # nothing stands on a driving lane: every new object's footprint centre is off them
    lanes = after["Lane"][after["Lane"]["Type"] == "driving"].geometry.union_all()
    centres = new.geometry.centroid
    assert not lanes.contains(points(np.c_[centres.x, centres.y])).any()
    # the rest of the map is unchanged
    assert before["Lane"].geometry.geom_equals_exact(after["Lane"].geometry, 0.0).all()


def test_a_time_budget_shortens_the_schedule_so_the_learning_rate_still_anneals(tmp_path, monkeypatch) -> None:
    # a clock that advances 5 s per reading: the first epoch takes 15 s, so a 60 s budget
    # fits 4 of the 12 configured epochs, and the rate must have decayed by their end
    ticks = iter(range(0, 10_000, 5))
    monkeypatch.setattr("hdgis.learn.train._clock", lambda: float(next(ticks)))
    cloud, _ = scene()
    cfg = config(tmp_path, epochs=12, max_minutes=1.0)
    from hdgis.catalog import load_catalog
    from hdgis.learn.data import model_labels
    catalog = load_catalog()
    labels = model_labels(cloud, "truth", catalog.remap("thesis9"), catalog)
    d = cfg["data"]
    blocks = cloud_blocks(cloud, d["features"], d["scales"], d["k"], d["tile"], d["margin"], labels)
    history = train(cfg, progress=False, blocks=(blocks, blocks))["history"]
    assert len(history) == 4
    assert history[-1]["lr"] < 1e-4 * cfg["train"]["lr"]
