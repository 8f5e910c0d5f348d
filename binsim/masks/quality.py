"""Predicted masks against the GT visible masks: pairing by IoU and the mask-quality report.

Pairing (:func:`pair_to_gt`), after BOP's matching of detections: predicted instances are
visited by decreasing score (ties in index order); each takes, among the GT instances not yet
taken, the one of highest mask IoU, when that IoU is strictly above :data:`PAIR_MIN_IOU` (0.5;
at that level a prediction can overlap at most one GT instance so much, so the pairing is
one-to-one). GT instances left over are misses; predictions left over are false positives.

The report (:class:`MaskQuality`) pools images. With ``I(p, g)`` the pixels shared by
prediction p and GT g, and ``|.|`` pixel counts, over the non-empty GT visible masks:

- ``mean_iou``: mean over GT instances of the best IoU any prediction reaches (0 without one);
- ``ap50``: average precision at the pairing above (predictions ranked by score; tied scores
  form one operating point; precision made monotone; area under precision-recall);
- ``merges``: predictions covering at least half of each of two or more GT instances
  (``I(p, g) >= |g| / 2``);
- ``splits``: GT instances of which two or more predictions lie at least half inside
  (``I(p, g) >= |p| / 2``);
- ``misses``: GT instances less than half covered by all predictions together;
- ``false_positives``: predictions less than half on any GT instance (``sum_g I(p, g) < |p| / 2``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from binsim.eval.matching import greedy_match

#: A predicted instance pairs with a GT instance when their mask IoU is strictly above this.
PAIR_MIN_IOU = 0.5


def mask_overlaps(pred: np.ndarray, gt: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Shared pixels and sizes of predicted and GT masks.

    Parameters
    ----------
    pred : (P, H, W) bool
    gt : (G, H, W) bool

    Returns
    -------
    shared : (P, G) float64
        Pixels in both masks.
    pred_px : (P,) float64
    gt_px : (G,) float64
    """
    pred = np.asarray(pred, dtype=bool)
    gt = np.asarray(gt, dtype=bool)
    if pred.shape[1:] != gt.shape[1:]:
        raise ValueError(f"predicted masks {pred.shape[1:]} and GT masks {gt.shape[1:]} differ in image size")
    pixels = int(np.prod(gt.shape[1:]))
    p = pred.reshape(len(pred), pixels).astype(np.float32)
    g = gt.reshape(len(gt), pixels).astype(np.float32)
    return (p @ g.T).astype(np.float64), p.sum(axis=1, dtype=np.float64), g.sum(axis=1, dtype=np.float64)


def mask_iou(pred: np.ndarray, gt: np.ndarray) -> np.ndarray:
    """(P, G) float64 IoU of every predicted with every GT mask ((P, H, W), (G, H, W) bool); 0 for two empty masks."""
    return overlap_iou(*mask_overlaps(pred, gt))


def overlap_iou(shared: np.ndarray, pred_px: np.ndarray, gt_px: np.ndarray) -> np.ndarray:
    """(P, G) IoU from :func:`mask_overlaps`' shared pixels and mask sizes; 0 where both are empty."""
    union = pred_px[:, None] + gt_px[None, :] - shared
    return np.divide(shared, union, out=np.zeros_like(shared), where=union > 0)


def pair_to_gt(iou: np.ndarray, scores: np.ndarray) -> np.ndarray:
    """(G,) int64: the prediction paired with each GT instance, -1 if none (module docstring).

    Parameters
    ----------
    iou : (P, G) float64
        :func:`mask_iou`.
    scores : (P,) float
        Prediction confidences.
    """
    return greedy_match(1.0 - np.asarray(iou, dtype=np.float64), scores, 1.0 - PAIR_MIN_IOU)


#: The error counts of :class:`MaskQuality` (module docstring).
ERROR_COUNTS = ("merges", "splits", "misses", "false_positives")


@dataclass
class MaskQuality:
    """Mask-quality figures pooled over images; :meth:`add` one image at a time.

    Attributes
    ----------
    best_iou : list of float
        Per GT instance, the best IoU of any prediction.
    ranked : list of (score, paired)
        Per prediction, its score and whether it paired with a GT instance.
    n_gt, n_pred : int
        GT instances (non-empty masks) and predictions counted.
    counts : dict name -> int
        The :data:`ERROR_COUNTS`.
    """

    best_iou: list = field(default_factory=list)
    ranked: list = field(default_factory=list)
    n_gt: int = 0
    n_pred: int = 0
    counts: dict = field(default_factory=lambda: dict.fromkeys(ERROR_COUNTS, 0))

    def add(self, pred: np.ndarray, scores: np.ndarray, gt: np.ndarray) -> None:
        """Count one image: predicted (P, H, W) bool with (P,) scores against GT (G, H, W) bool
        visible masks (empty GT masks are ignored)."""
        gt = np.asarray(gt, dtype=bool)
        gt = gt[gt.any(axis=(1, 2))]
        shared, pred_px, gt_px = mask_overlaps(pred, gt)
        iou = overlap_iou(shared, pred_px, gt_px)
        paired = pair_to_gt(iou, scores)
        hit = np.zeros(len(pred), dtype=bool)
        hit[paired[paired >= 0]] = True
        self.ranked += list(zip(np.asarray(scores, dtype=np.float64).tolist(), hit.tolist()))
        self.best_iou += (iou.max(axis=0) if len(pred) else np.zeros(len(gt))).tolist()
        self.n_gt += len(gt)
        self.n_pred += len(pred)
        covered = np.any(np.asarray(pred, dtype=bool), axis=0) if len(pred) else np.zeros(gt.shape[1:], bool)
        found = {
            "merges": (shared >= gt_px[None, :] / 2).sum(axis=1) >= 2,
            "splits": (shared >= pred_px[:, None] / 2).sum(axis=0) >= 2,
            "misses": (gt & covered).sum(axis=(1, 2)) < gt_px / 2,
            "false_positives": shared.sum(axis=1) < pred_px / 2,
        }
        for name, flags in found.items():
            self.counts[name] += int(np.count_nonzero(flags))

    @property
    def mean_iou(self) -> float:
        return float(np.mean(self.best_iou)) if self.best_iou else float("nan")

    @property
    def ap50(self) -> float:
        """Average precision at the IoU pairing (module docstring); NaN without GT instances."""
        if self.n_gt == 0:
            return float("nan")
        if not self.ranked:
            return 0.0
        scores, hits = (np.array(c) for c in zip(*self.ranked))
        # per distinct score, from the highest: predictions and hits at or above it (cumulative sums, O(P log P))
        _, level = np.unique(scores, return_inverse=True)
        tp = np.cumsum(np.bincount(level, weights=hits.astype(np.float64))[::-1])
        n = np.cumsum(np.bincount(level)[::-1]).astype(np.float64)
        precision = np.maximum.accumulate((tp / n)[::-1])[::-1]
        recall = tp / self.n_gt
        return float(np.sum(np.diff(np.concatenate([[0.0], recall])) * precision))

    def as_dict(self) -> dict[str, float | int]:
        """Figures for ``mask_quality.json``."""
        return {"ap50": self.ap50, "mean_iou": self.mean_iou, "gt_instances": self.n_gt,
                "predicted_instances": self.n_pred, **self.counts}

    def summary_line(self) -> str:
        """The last line of ``binsim segment``."""
        errors = ", ".join(f"{self.counts[name]} {name.replace('_', ' ')}" for name in ERROR_COUNTS)
        return f"AP50 {self.ap50:.3f}  mean IoU {self.mean_iou:.3f}  ({self.n_gt} GT, {self.n_pred} predicted: {errors})"
