"""Mask quality: IoU pairing, AP50, and the merge / split / miss / false-positive counts."""

from __future__ import annotations

import numpy as np
import pytest

from binsim.masks.quality import MaskQuality, mask_iou, pair_to_gt


def _gt():
    gt = np.zeros((3, 40, 60), dtype=bool)
    gt[0, 5:15, 5:15] = True
    gt[1, 5:15, 15:25] = True
    gt[2, 25:35, 40:55] = True
    return gt


def _quality(pred, scores=None):
    quality = MaskQuality()
    quality.add(pred, np.ones(len(pred)) if scores is None else np.asarray(scores), _gt())
    return quality


def test_perfect_predictions_score_one_and_count_nothing():
    q = _quality(_gt())
    assert q.ap50 == 1.0 and q.mean_iou == 1.0
    assert tuple(q.counts.values()) == (0, 0, 0, 0)


def test_a_merge_is_counted_and_its_instances_are_not_paired():
    gt = _gt()
    q = _quality(np.stack([gt[0] | gt[1], gt[2]]))
    assert tuple(q.counts.values()) == (1, 0, 0, 0)
    assert q.mean_iou == pytest.approx((0.5 + 0.5 + 1.0) / 3)
    assert q.ap50 == pytest.approx(0.5 * (1 / 3))  # one operating point: precision 1/2, recall 1/3 (IoU 0.5 is not > 0.5)


def test_split_miss_and_false_positive():
    gt = _gt()
    left, right = gt[2].copy(), gt[2].copy()
    left[:, 47:] = False
    right[:, :47] = False
    blob = np.zeros_like(gt[0])
    blob[30:38, 2:10] = True
    q = _quality(np.stack([gt[0], left, right, blob]))
    assert tuple(q.counts.values()) == (0, 1, 1, 1)
    assert q.n_gt == 3 and q.n_pred == 4


def test_pairing_is_one_to_one_above_half_iou_by_score():
    gt = _gt()
    shifted = np.roll(gt[0], 2, axis=1)  # IoU 8/12 with gt 0
    iou = mask_iou(np.stack([shifted, gt[0], gt[2]]), gt)
    paired = pair_to_gt(iou, np.array([0.9, 0.5, 0.7]))
    assert paired.tolist() == [0, -1, 2]  # the higher score takes gt 0; gt 1 has no prediction


def test_ap50_ranks_by_score():
    gt = _gt()
    blob = np.zeros_like(gt[0])
    blob[30:38, 2:10] = True
    confident_fp = _quality(np.stack([blob, gt[0], gt[1], gt[2]]), [0.9, 0.5, 0.5, 0.5]).ap50
    late_fp = _quality(np.stack([blob, gt[0], gt[1], gt[2]]), [0.1, 0.5, 0.5, 0.5]).ap50
    assert late_fp == 1.0 and confident_fp == pytest.approx(0.75)


def test_ap50_over_many_ranked_predictions_is_the_definition():
    # the cumulative-sum AP against its definition: per distinct score from the highest, precision
    # (made monotone) times the recall gained; ties in score share one operating point
    rng = np.random.default_rng(7)
    q = MaskQuality()
    q.ranked = list(zip(rng.integers(0, 40, 500).astype(float).tolist(), (rng.random(500) < 0.4).tolist()))
    q.n_gt = 300
    scores, hits = (np.array(c) for c in zip(*q.ranked))
    levels = np.unique(scores)[::-1]
    tp = np.array([hits[scores >= s].sum() for s in levels], dtype=float)
    n = np.array([(scores >= s).sum() for s in levels], dtype=float)
    precision = np.maximum.accumulate((tp / n)[::-1])[::-1]
    want = float(np.sum(np.diff(np.concatenate([[0.0], tp / q.n_gt])) * precision))
    assert q.ap50 == want


def test_no_prediction_scores_zero_and_empty_gt_masks_are_ignored():
    q = MaskQuality()
    gt = np.concatenate([_gt(), np.zeros((1, 40, 60), bool)])
    q.add(np.zeros((0, 40, 60), bool), np.zeros(0), gt)
    assert q.n_gt == 3 and q.ap50 == 0.0 and q.mean_iou == 0.0 and q.counts["misses"] == 3
