"""PASCAL VOC detection metrics: greedy matching at IoU 0.5, difficult instances ignored,
all-point interpolated average precision. Pure numpy, so results are easy to check by hand."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

IOU_MATCH = 0.5  # VOC's criterion
SCORE_GRID = tuple(round(0.05 * k, 2) for k in range(1, 20))  # candidate operating thresholds
# The operating point weighs recall twice as much as precision (F2): the grasp loop gates every
# box against its track and looks again, so a false bear costs little, but it cannot grasp a bear
# it never saw; and the goals are recall out to a range (issue 3).
OPERATING_BETA = 2.0


def iou_matrix(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """IoU of every box in a (N x 4 xyxy) with every box in b (M x 4)."""
    a, b = np.asarray(a, float).reshape(-1, 4), np.asarray(b, float).reshape(-1, 4)
    low = np.maximum(a[:, None, :2], b[None, :, :2])
    high = np.minimum(a[:, None, 2:], b[None, :, 2:])
    inter = np.prod(np.clip(high - low, 0, None), axis=2)
    area_a = np.prod(a[:, 2:] - a[:, :2], axis=1)
    area_b = np.prod(b[:, 2:] - b[:, :2], axis=1)
    return inter / np.maximum(area_a[:, None] + area_b[None, :] - inter, 1e-12)


@dataclass
class ImageMatch:
    """One image's detections of one class against its ground truth of that class."""

    scores: np.ndarray  # per detection
    true_positive: np.ndarray  # per detection: bool
    ignored: np.ndarray  # per detection: matched a difficult instance
    hit_score: np.ndarray  # per ground-truth box: score of the detection that found it, or -1
    positives: int  # ground-truth boxes that are not difficult


def match(
    boxes: np.ndarray,
    scores: np.ndarray,
    gt_boxes: np.ndarray,
    gt_difficult: np.ndarray,
    iou_threshold: float = IOU_MATCH,
) -> ImageMatch:
    """VOC matching for one class in one image: best-scoring detections claim boxes first."""
    order = np.argsort(-np.asarray(scores, float), kind="stable")
    boxes, scores = np.asarray(boxes, float).reshape(-1, 4)[order], np.asarray(scores)[order]
    gt_difficult = np.asarray(gt_difficult, bool)
    ious = iou_matrix(boxes, gt_boxes)
    hit = np.full(len(gt_difficult), -1.0)
    tp = np.zeros(len(boxes), bool)
    ignored = np.zeros(len(boxes), bool)
    for i in range(len(boxes)):
        if ious.shape[1] == 0:
            break
        j = int(np.argmax(ious[i]))
        if ious[i, j] < iou_threshold:
            continue
        if gt_difficult[j]:
            ignored[i] = True
        elif hit[j] < 0:
            tp[i], hit[j] = True, scores[i]
    return ImageMatch(scores, tp, ignored, hit, int((~gt_difficult).sum()))


@dataclass
class ClassAccumulator:
    """Matches of one class over a dataset, for its precision-recall curve."""

    scores: list[np.ndarray] = field(default_factory=list)
    true_positive: list[np.ndarray] = field(default_factory=list)
    positives: int = 0

    def add(self, m: ImageMatch) -> None:
        keep = ~m.ignored
        self.scores.append(m.scores[keep])
        self.true_positive.append(m.true_positive[keep])
        self.positives += m.positives

    def _pooled(self) -> tuple[np.ndarray, np.ndarray]:
        scores = np.concatenate(self.scores) if self.scores else np.zeros(0)
        tp = np.concatenate(self.true_positive) if self.true_positive else np.zeros(0, bool)
        return scores, tp

    def average_precision(self) -> float:
        """All-point interpolated AP (VOC 2010+); NaN when the class never occurs."""
        if self.positives == 0:
            return float("nan")
        scores, tp = self._pooled()
        order = np.argsort(-scores, kind="stable")
        tp_cum = np.cumsum(tp[order])
        recall = tp_cum / self.positives
        precision = tp_cum / np.arange(1, len(tp) + 1)
        return voc_ap(recall, precision)

    def operating_point(
        self, beta: float = OPERATING_BETA, thresholds: tuple[float, ...] = SCORE_GRID
    ) -> dict | None:
        """The score threshold with the best F-beta (ties: the higher one), with its precision and
        recall: an operating point for a detector that reports boxes above one score."""
        if self.positives == 0:
            return None
        scores, tp = self._pooled()
        best = (-1.0, 0.0, 0, 0)  # f_beta, threshold, hits, reported
        for threshold in thresholds:
            kept = scores >= threshold
            hits, reported = int(tp[kept].sum()), int(kept.sum())
            f_beta = (1 + beta**2) * hits / (beta**2 * self.positives + reported)
            if f_beta >= best[0]:
                best = (f_beta, threshold, hits, reported)
        f_beta, threshold, hits, reported = best
        return {
            "score": threshold,
            "beta": beta,
            "f_beta": round(f_beta, 4),
            "precision": round(hits / reported, 4) if reported else None,
            "recall": round(hits / self.positives, 4),
        }


def voc_ap(recall: np.ndarray, precision: np.ndarray) -> float:
    """Area under the precision envelope (precision made monotonically decreasing)."""
    r = np.concatenate([[0.0], recall, [1.0]])
    p = np.concatenate([[0.0], precision, [0.0]])
    p = np.maximum.accumulate(p[::-1])[::-1]
    steps = np.nonzero(r[1:] != r[:-1])[0]
    return float(np.sum((r[steps + 1] - r[steps]) * p[steps + 1]))
