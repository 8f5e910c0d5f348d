"""Correspondence precision of a relative-pose method's matches, against ground truth.

A match (anchor sample x, instance sample y) is *right* when y lies within ``tol_m`` of where the
GT relative pose maps x, for some symmetry S of the object:
``min_S | T_j S inv(T_a) x - y | < tol_m`` (poses model->camera, points camera frame, metres).

For one pair (anchor a, instance j) and one stage of matches:

- precision: the fraction of the stage's matches that are right;
- chance: the fraction a matcher choosing targets uniformly from ``samples[j]`` would get right
  for the same source points;
- ceiling: the fraction of the anchor's samples that have any right target among
  ``samples[j]`` (co-visibility: no matcher can do better on all anchor samples).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from scipy.spatial import cKDTree

from binsim.eval._checks import as_array, as_points, as_pose, as_positive, as_symmetries
from binsim.eval.geometry import transform_points


@dataclass(frozen=True)
class StagePrecision:
    """Precision figures of one stage of matches of one pair (fractions in [0, 1]).

    Attributes
    ----------
    matches : int
        Number of matches of the stage.
    precision : float
        Right matches / matches (NaN without matches).
    chance : float
        Expected precision of uniformly random targets for the same sources (NaN without matches).
    """

    matches: int
    precision: float
    chance: float


def right_targets(samples_anchor_m, samples_j_m, pose_anchor, pose_j, symmetries, *, tol_m):
    """Which samples of j are right targets for each anchor sample.

    Parameters
    ----------
    samples_anchor_m : (W_a, 3) float64
        Anchor samples, camera frame, metres.
    samples_j_m : (W_j, 3) float64
        Instance j samples, camera frame, metres.
    pose_anchor, pose_j : (4, 4) float64
        GT model->camera poses of the anchor and of j.
    symmetries : (k, 4, 4) float64
        Symmetry transforms of the object, model frame, identity first.
    tol_m : float
        Distance under which a target is right, metres.

    Returns
    -------
    (W_a, W_j) bool
    """
    src = as_points(samples_anchor_m, "samples_anchor_m")
    dst = as_points(samples_j_m, "samples_j_m")
    pose_anchor, pose_j = as_pose(pose_anchor, "pose_anchor"), as_pose(pose_j, "pose_j")
    syms = as_symmetries(symmetries)
    tol_m = as_positive(tol_m, "tol_m")
    # in model coordinates: x is right for y when some S maps inv(T_a) x within tol of inv(T_j) y
    model_src = transform_points(src, np.linalg.inv(pose_anchor))
    model_dst = transform_points(dst, np.linalg.inv(pose_j))
    moved = (model_src @ np.swapaxes(syms[:, :3, :3], 1, 2) + syms[:, None, :3, 3]).reshape(-1, 3)  # (k * W_a, 3)
    close = cKDTree(moved).sparse_distance_matrix(cKDTree(model_dst), tol_m, output_type="ndarray")
    close = close[close["v"] < tol_m]
    right = np.zeros((len(src), len(dst)), dtype=bool)
    right[close["i"] % len(src), close["j"]] = True
    return right


def stage_precision(right, pairs) -> StagePrecision:
    """Precision and chance level of one stage of matches.

    Parameters
    ----------
    right : (W_a, W_j) bool
        From :func:`right_targets`.
    pairs : (M, 2) int
        Matches (anchor sample row, instance sample row).
    """
    right = as_array(right, "right", (None, None), dtype=bool)
    pairs = as_array(pairs, "pairs", (None, 2), dtype=np.int64)
    if len(pairs) == 0:
        return StagePrecision(0, float("nan"), float("nan"))
    for column, size in ((0, right.shape[0]), (1, right.shape[1])):
        if pairs[:, column].min() < 0 or pairs[:, column].max() >= size:
            raise ValueError(f"`pairs` column {column} must index 0..{size - 1}; got "
                             f"{pairs[:, column].min()}..{pairs[:, column].max()}")
    return StagePrecision(
        matches=int(len(pairs)),
        precision=float(right[pairs[:, 0], pairs[:, 1]].mean()),
        chance=float(right[pairs[:, 0]].mean()),
    )


def covisibility_ceiling(right) -> float:
    """Fraction of anchor samples with at least one right target (from :func:`right_targets`)."""
    right = as_array(right, "right", (None, None), dtype=bool)
    return float(right.any(axis=1).mean()) if len(right) else float("nan")


def pair_precision(samples_anchor_m, samples_j_m, stages: Mapping[str, np.ndarray], pose_anchor, pose_j,
                   symmetries, *, tol_m) -> tuple[dict[str, StagePrecision], float]:
    """Every stage's precision for one pair, and the pair's co-visibility ceiling.

    Parameters are those of :func:`right_targets`, plus ``stages``: stage name -> (M, 2) int
    matches, in pipeline order (kept in the returned mapping).
    """
    right = right_targets(samples_anchor_m, samples_j_m, pose_anchor, pose_j, symmetries, tol_m=tol_m)
    return {stage: stage_precision(right, pairs) for stage, pairs in stages.items()}, covisibility_ceiling(right)


def best_pose_support(samples_anchor_m, samples_j_m, pairs, pose_anchor, pose_j, symmetries, *, tol_m) -> int:
    """Inliers the best single GT-equivalent pose has among ``pairs``.

    :func:`right_targets` accepts a match when *some* symmetry explains it, so for a
    symmetric object its count over a set of matches can exceed what any one pose explains.
    This is the count a registration could reach: ``max_S`` over the symmetries of the
    matches within ``tol_m`` of the pose ``T_j S inv(T_a)``.

    Parameters
    ----------
    samples_anchor_m, samples_j_m, pose_anchor, pose_j, symmetries, tol_m
        As in :func:`right_targets`.
    pairs : (M, 2) int
        Matches (anchor sample row, instance sample row).

    Returns
    -------
    int
    """
    pairs = as_array(pairs, "pairs", (None, 2), dtype=np.int64)
    src = as_points(samples_anchor_m, "samples_anchor_m")[pairs[:, 0]]
    dst = as_points(samples_j_m, "samples_j_m")[pairs[:, 1]]
    syms = as_symmetries(symmetries)
    tol_m = as_positive(tol_m, "tol_m")
    model_src = transform_points(src, np.linalg.inv(as_pose(pose_anchor, "pose_anchor")))
    model_dst = transform_points(dst, np.linalg.inv(as_pose(pose_j, "pose_j")))
    moved = model_src[None] @ np.swapaxes(syms[:, :3, :3], 1, 2) + syms[:, None, :3, 3]  # (k, M, 3)
    within = np.linalg.norm(moved - model_dst[None], axis=2) < tol_m
    return int(within.sum(axis=1).max()) if len(pairs) else 0
