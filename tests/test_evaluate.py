"""Evaluation: a hand-computed confusion matrix, ignored ids, the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from hdgis.cli.main import cli
from hdgis.evaluate import confusion_matrix, evaluate
from hdgis.lasio import PointCloud, write_cloud


def test_metrics_on_a_hand_computed_confusion_matrix():
    # truth 0: 4 points (3 right, 1 -> 1); truth 1: 2 points (both right); truth 2: 4 (2 right, 2 -> 0)
    truth = np.array([0, 0, 0, 0, 1, 1, 2, 2, 2, 2])
    pred = np.array([0, 0, 0, 1, 1, 1, 2, 2, 0, 0])
    report = evaluate(truth, pred, {0: "a", 1: "b", 2: "c"})
    assert report.confusion.tolist() == [[3, 1, 0], [0, 2, 0], [2, 0, 2]]
    a, b, c = report.classes
    assert (a.precision, a.recall, a.support) == (pytest.approx(3 / 5), pytest.approx(3 / 4), 4)
    assert a.f1 == pytest.approx(2 * 0.6 * 0.75 / 1.35)
    assert a.iou == pytest.approx(3 / 6)
    assert b.precision == pytest.approx(2 / 3) and b.recall == 1.0 and b.iou == pytest.approx(2 / 3)
    assert c.precision == 1.0 and c.recall == 0.5 and c.iou == pytest.approx(0.5)
    assert report.accuracy == pytest.approx(0.7)
    assert report.miou == pytest.approx((0.5 + 2 / 3 + 0.5) / 3)
    assert report.macro["recall"] == pytest.approx((0.75 + 1 + 0.5) / 3)
    assert report.weighted["recall"] == pytest.approx((0.75 * 4 + 1 * 2 + 0.5 * 4) / 10)
    table = report.table()
    assert "Macro Avg" in table and "Weighted Avg" in table and "Precision" in table


def test_ignored_truth_is_left_out_but_predictions_of_it_count_wrong():
    truth = np.array([0, 0, 1, 1, 5])
    pred = np.array([0, 1, 1, 0, 1])
    report = evaluate(truth, pred, ignore=[0])
    assert report.points == 3 and report.ignored_points == 2
    assert report.accuracy == pytest.approx(1 / 3)  # the truth-1 point predicted 0 is wrong
    assert [c.id for c in report.classes] == [1, 5]
    assert report.miou == pytest.approx((1 / 3 + 0.0) / 2)


def test_score_labels_restrict_the_averages():
    truth = np.array([-1, -1, 3, 3])
    pred = np.array([-1, 3, 3, 3])
    report = evaluate(truth, pred, score_labels=[3])
    assert report.miou == pytest.approx(2 / 3)
    assert confusion_matrix(truth, pred, [-1, 3]).tolist() == [[1, 1], [0, 2]]


def _labelled(tmp_path):
    truth = np.array([11, 11, 0, 4, 4, 8, -1, -1], np.int16)
    pred = np.array([11, 0, 0, 4, 8, 8, -1, 11], np.int16)
    path = tmp_path / "l.laz"
    write_cloud(path, PointCloud(np.arange(24, dtype=float).reshape(8, 3),
                                 {"class_id": pred, "truth": truth}))
    return path, truth, pred


def test_cli_with_a_truth_dimension_writes_json_and_csv(tmp_path):
    path, truth, pred = _labelled(tmp_path)
    result = CliRunner().invoke(cli, ["evaluate", str(path), "--truth", "truth",
                                      "--json", str(tmp_path / "s.json"), "--csv", str(tmp_path / "s.csv")])
    assert result.exit_code == 0, result.output
    assert "driving" in result.output and "mIoU" in result.output
    doc = json.loads((tmp_path / "s.json").read_text())
    assert doc["accuracy"] == pytest.approx(5 / 8)
    assert "unknown" not in [c["name"] for c in doc["classes"]] or doc["miou"] > 0
    assert (tmp_path / "s.csv").read_text().startswith("id,name,precision")


def test_cli_with_a_truth_file_and_the_thesis9_remap(tmp_path):
    path, truth, pred = _labelled(tmp_path)
    other = tmp_path / "truth.las"
    write_cloud(other, PointCloud(np.arange(24, dtype=float).reshape(8, 3), {"class_id": truth}))
    result = CliRunner().invoke(cli, ["evaluate", str(path), "--truth", str(other), "--remap", "thesis9"])
    assert result.exit_code == 0, result.output
    # thesis9: tree 3, building 7, everything else 0 (ignored) -> 3 scored points, 2 right
    assert "tree" in result.output and "building" in result.output
    assert "0.6667" in result.output


def test_cli_reads_a_truth_file_with_only_asprs_classification(tmp_path):
    # A manual annotation from another tool carries ASPRS codes, not hdgis class ids.
    from hdgis.catalog import load_catalog

    path, truth, _ = _labelled(tmp_path)
    other = tmp_path / "asprs_truth.las"
    codes = load_catalog().asprs(truth).astype(np.uint8)
    write_cloud(other, PointCloud(np.arange(24, dtype=float).reshape(8, 3), {"classification": codes}))
    by_file = CliRunner().invoke(cli, ["evaluate", str(path), "--truth", str(other)])
    by_dim = CliRunner().invoke(cli, ["evaluate", str(path), "--truth", "truth"])
    assert by_file.exit_code == 0, by_file.output
    assert by_file.output == by_dim.output  # the same scores as from the class ids themselves


def test_cli_refuses_a_missing_dimension_and_a_short_truth_file(tmp_path):
    path, truth, _ = _labelled(tmp_path)
    result = CliRunner().invoke(cli, ["evaluate", str(path), "--truth", "nope"])
    assert result.exit_code == 2 and "neither a dimension" in result.output
    short = tmp_path / "short.las"
    write_cloud(short, PointCloud(np.zeros((2, 3)), {"class_id": truth[:2]}))
    result = CliRunner().invoke(cli, ["evaluate", str(path), "--truth", str(short)])
    assert result.exit_code == 2 and "same points" in result.output


def test_cli_json_and_csv_to_stdout(tmp_path, monkeypatch):
    """``--json -`` prints the JSON alone on stdout (the table goes to stderr); no file named -."""
    path = tmp_path / "l.las"
    labels = np.array([11, 11, 8, 8, 8, -1], np.int16)
    write_cloud(path, PointCloud(np.arange(18, dtype=float).reshape(6, 3),
                                 {"class_id": labels, "truth": np.array([11, 8, 8, 8, 8, -1], np.int16)}))
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(cli, ["evaluate", str(path), "--truth", "truth", "--json", "-"])
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert doc["points"] == 6 and doc["accuracy"] == pytest.approx(5 / 6)
    assert "Precision" in result.stderr and not (tmp_path / "-").exists()
    csv = CliRunner().invoke(cli, ["evaluate", str(path), "--truth", "truth", "--csv", "-"])
    assert csv.exit_code == 0 and csv.stdout.splitlines()[0].startswith("id,") and not (tmp_path / "-").exists()
    both = CliRunner().invoke(cli, ["evaluate", str(path), "--truth", "truth", "--csv", "-", "--json", "-"])
    assert both.exit_code == 2 and "cannot both write to standard output" in both.output
