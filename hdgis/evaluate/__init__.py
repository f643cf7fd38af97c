"""Score predicted labels against truth with one global confusion matrix.

One matrix over all points (never an average of per-file scores: Open3D-ML once reported
46 instead of 65.6 mIoU that way). Per class: precision, recall, F1, IoU, support; overall
accuracy, macro and support-weighted averages, mIoU. Printed like the thesis' Table 5.6.

>>> truth = np.array([0, 0, 0, 1, 1, 2])
>>> pred = np.array([0, 0, 1, 1, 1, 2])
>>> report = evaluate(truth, pred)
>>> report.confusion.tolist()
[[2, 1, 0], [0, 2, 0], [0, 0, 1]]
>>> round(report.accuracy, 4), round(report.classes[0].iou, 4), round(report.miou, 4)
(0.8333, 0.6667, 0.7778)
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hdgis._atomic import atomic_output

__all__ = ["ClassScore", "Evaluation", "evaluate", "confusion_matrix"]


@dataclass(frozen=True)
class ClassScore:
    id: int
    name: str
    precision: float
    recall: float
    f1: float
    iou: float
    support: int
    predicted: int


@dataclass
class Evaluation:
    """A global confusion matrix (rows truth, columns prediction) and its scores."""

    labels: list[int]
    names: list[str]
    confusion: np.ndarray
    classes: list[ClassScore]
    accuracy: float
    macro: dict[str, float]
    weighted: dict[str, float]
    miou: float
    points: int
    ignored: list[int] = field(default_factory=list)
    ignored_points: int = 0

    def as_dict(self) -> dict:
        return {
            "points": self.points, "ignored": self.ignored, "ignored_points": self.ignored_points,
            "accuracy": self.accuracy, "miou": self.miou, "macro": self.macro,
            "weighted": self.weighted,
            "classes": [vars(c) for c in self.classes],
            "labels": self.labels, "names": self.names, "confusion": self.confusion.tolist(),
        }

    def table(self) -> str:
        """The report as the thesis' Table 5.6 (plus IoU)."""
        w = max([10] + [len(n) for n in self.names])
        head = f"{'ID':>4}  {'Class Name':<{w}}  {'Precision':>9}  {'Recall':>9}  {'F1-score':>9}  {'IoU':>9}  {'Support':>9}"
        lines = [head, "-" * len(head)]
        for c in self.classes:
            lines.append(f"{c.id:>4}  {c.name:<{w}}  {c.precision:>9.4f}  {c.recall:>9.4f}  "
                         f"{c.f1:>9.4f}  {c.iou:>9.4f}  {c.support:>9}")
        lines.append("-" * len(head))
        lines.append(f"{'':>4}  {'Accuracy':<{w}}  {'':>9}  {'':>9}  {self.accuracy:>9.4f}  {'':>9}  {self.points:>9}")
        for label, avg in (("Macro Avg", self.macro), ("Weighted Avg", self.weighted)):
            lines.append(f"{'':>4}  {label:<{w}}  {avg['precision']:>9.4f}  {avg['recall']:>9.4f}  "
                         f"{avg['f1']:>9.4f}  {avg['iou']:>9.4f}  {self.points:>9}")
        lines.append(f"{'':>4}  {'mIoU':<{w}}  {'':>9}  {'':>9}  {'':>9}  {self.miou:>9.4f}")
        if self.ignored:
            lines.append(f"(ignored ids {', '.join(map(str, self.ignored))}: {self.ignored_points} points "
                         "excluded where the truth has them)")
        return "\n".join(lines)

    def csv_text(self) -> str:
        buf = io.StringIO()
        out = csv.writer(buf, lineterminator="\n")
        out.writerow(["id", "name", "precision", "recall", "f1", "iou", "support", "predicted"])
        for c in self.classes:
            out.writerow([c.id, c.name, f"{c.precision:.6f}", f"{c.recall:.6f}", f"{c.f1:.6f}",
                          f"{c.iou:.6f}", c.support, c.predicted])
        out.writerow(["", "accuracy", "", "", f"{self.accuracy:.6f}", "", self.points, ""])
        for label, avg in (("macro avg", self.macro), ("weighted avg", self.weighted)):
            out.writerow(["", label, f"{avg['precision']:.6f}", f"{avg['recall']:.6f}",
                          f"{avg['f1']:.6f}", f"{avg['iou']:.6f}", self.points, ""])
        out.writerow(["", "miou", "", "", "", f"{self.miou:.6f}", "", ""])
        return buf.getvalue()

    def json_text(self) -> str:
        """The report as JSON (:meth:`as_dict`)."""
        return json.dumps(self.as_dict(), indent=1) + "\n"

    def write_json(self, path: str | Path, overwrite: bool = False) -> Path:
        with atomic_output(path, overwrite) as tmp:
            tmp.write_text(self.json_text(), "utf-8")
        return Path(path)

    def write_csv(self, path: str | Path, overwrite: bool = False) -> Path:
        with atomic_output(path, overwrite) as tmp:
            tmp.write_text(self.csv_text(), "utf-8")
        return Path(path)


def confusion_matrix(truth: np.ndarray, pred: np.ndarray, labels: Sequence[int]) -> np.ndarray:
    """Counts (rows truth, columns prediction) over ``labels``; pairs outside are dropped."""
    labels = np.asarray(labels, dtype=np.int64)
    truth = np.asarray(truth, dtype=np.int64)
    pred = np.asarray(pred, dtype=np.int64)
    lo = int(min(truth.min(initial=0), pred.min(initial=0), labels.min()))
    span = int(max(labels.max(), truth.max(initial=0), pred.max(initial=0))) - lo + 1
    lut = np.full(span, -1, np.int64)
    lut[labels - lo] = np.arange(len(labels))
    t, p = lut[truth - lo], lut[pred - lo]
    ok = (t >= 0) & (p >= 0)
    k = len(labels)
    return np.bincount(t[ok] * k + p[ok], minlength=k * k).reshape(k, k)


def evaluate(truth: np.ndarray, pred: np.ndarray, names: dict[int, str] | None = None,
             ignore: Sequence[int] = (), labels: Sequence[int] | None = None,
             score_labels: Sequence[int] | None = None) -> Evaluation:
    """Score ``pred`` against ``truth`` (same length, integer class ids).

    Parameters
    ----------
    names : dict, optional
        id -> class name for the table.
    ignore : ids
        Points whose *truth* is one of these are left out (the thesis' "ignored index").
        A prediction of an ignored id on a scored point counts as wrong.
    labels : ids, optional
        Rows/columns of the matrix (default: every id seen, ignored ids left out).
    score_labels : ids, optional
        Classes averaged into macro/weighted figures and mIoU (default: the classes with
        support; e.g. the mapped classes, without ``unknown``).
    """
    truth = np.asarray(truth).astype(np.int64).reshape(-1)
    pred = np.asarray(pred).astype(np.int64).reshape(-1)
    if truth.shape != pred.shape:
        raise ValueError(f"truth has {len(truth)} values, prediction {len(pred)}")
    ignore = sorted(int(i) for i in ignore)
    keep = ~np.isin(truth, ignore) if ignore else np.ones(len(truth), bool)
    ignored_points = int((~keep).sum())
    truth, pred = truth[keep], pred[keep]
    seen = np.union1d(np.unique(truth), np.unique(pred))
    if labels is None:
        labels = [int(v) for v in seen]
    else:
        labels = sorted(set(int(v) for v in labels) | set(int(v) for v in seen))
    # a prediction of an ignored id is still a (wrong) column
    cm = confusion_matrix(truth, pred, labels) if labels else np.zeros((0, 0), np.int64)
    tp = np.diag(cm).astype(np.float64)
    support = cm.sum(axis=1)
    predicted = cm.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        precision = np.where(predicted > 0, tp / predicted, 0.0)
        recall = np.where(support > 0, tp / support, 0.0)
        f1 = np.where(precision + recall > 0, 2 * precision * recall / (precision + recall), 0.0)
        union = support + predicted - tp
        iou = np.where(union > 0, tp / union, 0.0)
    names = names or {}
    classes = [ClassScore(int(c), names.get(int(c), str(int(c))), float(precision[i]),
                          float(recall[i]), float(f1[i]), float(iou[i]), int(support[i]),
                          int(predicted[i]))
               for i, c in enumerate(labels) if int(c) not in ignore]
    if score_labels is None:
        scored = [i for i, c in enumerate(labels) if support[i] > 0 and int(c) not in ignore]
    else:
        wanted = set(int(v) for v in score_labels)
        scored = [i for i, c in enumerate(labels) if int(c) in wanted and support[i] > 0]
    scored = np.asarray(scored, dtype=np.int64)
    total = int(support.sum())

    def averages(weights: np.ndarray | None) -> dict[str, float]:
        if len(scored) == 0:
            return {"precision": 0.0, "recall": 0.0, "f1": 0.0, "iou": 0.0}
        w = None if weights is None else weights[scored]
        return {k: float(np.average(v[scored], weights=w)) for k, v in
                (("precision", precision), ("recall", recall), ("f1", f1), ("iou", iou))}

    return Evaluation(
        labels=[int(c) for c in labels], names=[names.get(int(c), str(int(c))) for c in labels],
        confusion=cm, classes=classes, accuracy=float(tp.sum() / total) if total else 0.0,
        macro=averages(None), weighted=averages(support.astype(np.float64)),
        miou=averages(None)["iou"], points=total, ignored=ignore, ignored_points=ignored_points)
