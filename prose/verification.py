"""Pose verification against the frame: how well does a relative pose explain the depth image?

Registration scores a hypothesis by its feature inliers, so a wrong pose that many wrong
matches agree on (symmetric faces, repeated teeth, a label seen on two faces) beats the right
one. The frame itself offers a check that no feature enters: move the anchor's observed
points by the hypothesis into instance j; where the camera sees them, they must land on
instance j's observed surface, and none may float in front of what the camera saw (free
space). The same holds from j back to the anchor under the inverse pose.

The depth cannot tell apart poses related by a symmetry of the shape (a box turned over, a
cup turned about its axis). :func:`feature_agreement` scores a pose by how similar the
features of all the points it makes coincide are (option ``verification_feature_weight``);
measured, it chose worse than the depth alone (docs/prose_accuracy.md, "Stop 19"): the wrong
poses the matches support are those whose points look alike, so their features agree too.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
from scipy.spatial import cKDTree

from .registration import HypothesisPool, RansacResult, ransac, refit_on_inliers


@dataclass(frozen=True)
class FrameView:
    """What the camera saw, for verification.

    Attributes
    ----------
    depth_m : (H, W) float32
        Depth in metres, 0 = missing.
    K : (3, 3) float64
        Camera matrix.
    labels : (H, W) int32
        0-based instance index of every pixel, -1 where no instance mask is.
    """

    depth_m: np.ndarray
    K: np.ndarray
    labels: np.ndarray

    @classmethod
    def from_masks(cls, depth_m: np.ndarray, K: np.ndarray, masks: np.ndarray) -> "FrameView":
        """Build from an (N, H, W) bool mask stack (the first mask wins where two overlap)."""
        labels = np.full(depth_m.shape, -1, dtype=np.int32)
        for i in range(len(masks) - 1, -1, -1):  # last to first, so the first mask is written last
            labels[masks[i]] = i
        return cls(depth_m=depth_m, K=K, labels=labels)


def surface_agreement(
    T: np.ndarray, points: np.ndarray, target: int, view: FrameView, tolerance_m: float
) -> np.ndarray:
    """Share of moved points that the frame confirms, minus the share it contradicts.

    A point ``p`` of one instance is moved to ``q = R p + t`` and projected. It is
    confirmed when it falls on a pixel of instance ``target`` whose depth is within
    ``tolerance_m`` of ``q_z``; contradicted when it lies more than ``tolerance_m`` in front
    of the measured depth of its pixel (the camera saw through where it would be). Points
    behind the measured surface (occluded, or on the far side of the object), off the image
    or on pixels without depth are neither.

    Parameters
    ----------
    T : (b, 4, 4) float64
        Hypotheses mapping ``points`` onto instance ``target``, metres.
    points : (n, 3) float64
        Observed points of the source instance, camera frame, metres.
    target : int
        Instance index the points should land on.
    view : FrameView
    tolerance_m : float
        Depth agreement band, metres.

    Returns
    -------
    (b,) float64
        (confirmed - contradicted) / n, in [-1, 1].
    """
    moved = np.einsum("bij,nj->bni", T[:, :3, :3], points) + T[:, None, :3, 3]
    z = moved[..., 2]
    height, width = view.depth_m.shape
    with np.errstate(divide="ignore", invalid="ignore"):
        pix = np.einsum("ij,bnj->bni", view.K, moved)
        u = np.rint(pix[..., 0] / z)
        v = np.rint(pix[..., 1] / z)
    inside = (z > 0) & (u >= 0) & (u < width) & (v >= 0) & (v < height)
    ui = np.where(inside, u, 0).astype(np.int64)
    vi = np.where(inside, v, 0).astype(np.int64)
    measured = np.where(inside, view.depth_m[vi, ui], 0.0)
    seen = inside & (measured > 0)
    confirmed = seen & (view.labels[vi, ui] == target) & (np.abs(z - measured) < tolerance_m)
    contradicted = seen & (z < measured - tolerance_m)
    return (confirmed.sum(axis=1) - contradicted.sum(axis=1)) / max(points.shape[0], 1)


def pair_agreement(
    T: np.ndarray, source_points: np.ndarray, target_points: np.ndarray, source: int, target: int,
    view: FrameView, tolerance_m: float,
) -> np.ndarray:
    """:func:`surface_agreement` of both directions, summed: source -> target under T and back under T^-1.

    Parameters
    ----------
    T : (b, 4, 4) float64
        Hypotheses ``X_target ≈ T X_source``.
    source_points, target_points : (n, 3), (m, 3) float64
        Observed points of the two instances, metres.
    source, target : int
        Their instance indices.
    view : FrameView
    tolerance_m : float

    Returns
    -------
    (b,) float64
        In [-2, 2]; higher = better explained.
    """
    return surface_agreement(T, source_points, target, view, tolerance_m) + surface_agreement(
        np.linalg.inv(T), target_points, source, view, tolerance_m
    )


#: Radius within which a moved sample meets a target sample, in target sample spacings
#: (median nearest-neighbour distance among the target's samples).
MEETING_RADIUS_SPACINGS = 1.5


def feature_agreement(
    T: np.ndarray, source_points: np.ndarray, source_features: np.ndarray,
    target_points: np.ndarray, target_features: np.ndarray,
) -> np.ndarray:
    """Mean feature similarity of the samples a hypothesis brings together.

    Every source sample is moved by ``T``; where it lands within
    :data:`MEETING_RADIUS_SPACINGS` sample spacings of a target sample, the two features'
    dot product counts, elsewhere 0 (not co-visible under ``T``). With centred, unit
    features a random pairing scores about 0.

    Parameters
    ----------
    T : (b, 4, 4) float64
        Hypotheses ``X_target ≈ T X_source``, metres.
    source_points : (n, 3) float64
    source_features : (n, F) float32
        Unit features of the source samples.
    target_points : (m, 3) float64, m >= 2
    target_features : (m, F) float32

    Returns
    -------
    (b,) float64
        Sum of the met pairs' similarities / n, in [-1, 1].
    """
    tree = cKDTree(target_points)
    spacing_m = float(np.median(tree.query(target_points, k=2)[0][:, 1]))
    moved = np.einsum("bij,nj->bni", T[:, :3, :3], source_points) + T[:, None, :3, 3]
    distance, nearest = tree.query(moved.reshape(-1, 3), distance_upper_bound=MEETING_RADIUS_SPACINGS * spacing_m)
    met = np.isfinite(distance)
    n = source_points.shape[0]
    similarity = np.zeros(distance.shape)
    similarity[met] = np.einsum(
        "kf,kf->k", source_features[np.flatnonzero(met) % n].astype(np.float64), target_features[nearest[met]]
    )
    return similarity.reshape(len(T), n).sum(axis=1) / max(n, 1)


def pair_score(
    T: np.ndarray, source_points: np.ndarray, target_points: np.ndarray, source: int, target: int,
    view: FrameView, tolerance_m: float, source_features: np.ndarray | None = None,
    target_features: np.ndarray | None = None, feature_weight: float = 0.0,
) -> np.ndarray:
    """:func:`pair_agreement` plus ``feature_weight`` x :func:`feature_agreement` of both directions.

    Parameters as :func:`pair_agreement`; ``source_features`` (n, F) and ``target_features``
    (m, F) are needed when ``feature_weight > 0``.

    Returns
    -------
    (b,) float64
        Higher = better explained, in [-2 (1 + feature_weight), 2 (1 + feature_weight)].
    """
    score = pair_agreement(T, source_points, target_points, source, target, view, tolerance_m)
    if feature_weight > 0:
        if source_features is None or target_features is None:
            raise ValueError("source_features and target_features must be given when feature_weight > 0")
        score = score + feature_weight * (
            feature_agreement(T, source_points, source_features, target_points, target_features)
            + feature_agreement(np.linalg.inv(T), target_points, target_features, source_points, source_features)
        )
    return score


#: Inliers a pooled hypothesis needs, as a share of RANSAC's best, to be verified.
MIN_SUPPORT_RATIO = 0.25


def verified_ransac(
    src: np.ndarray,
    dst: np.ndarray,
    verify: Callable[[np.ndarray], np.ndarray],
    *,
    hypotheses: int = 32,
    margin: float = 0.0,
    threshold: float = 0.005,
    extra_sources: Sequence[tuple[np.ndarray, np.ndarray]] = (),
    rng: np.random.Generator,
    **ransac_options,
) -> RansacResult:
    """RANSAC whose pose is chosen by ``verify`` among its most-supported distinct hypotheses.

    :func:`prose.registration.ransac` runs as usual and fills a
    :class:`~prose.registration.HypothesisPool` of ``hypotheses`` poses; the pose is the one
    of the pool's poses with at least :data:`MIN_SUPPORT_RATIO` of RANSAC's inliers (and
    RANSAC's own result) that ``verify`` scores highest, e.g. :func:`pair_agreement` with the
    frame. The support floor keeps poses from three chance matches out: verification picks
    among what the correspondences support. With ``extra_sources`` (e.g. each modality's own
    matches), RANSAC also runs on each of them and their hypotheses join the candidates: a
    pose that one modality's matches find but the joined set hides can still be chosen.

    Parameters
    ----------
    src, dst : (m, 3) float64
        Correspondences, metres (what the returned inliers refer to).
    verify : callable
        Hypotheses (b, 4, 4) -> scores (b,), higher = better.
    hypotheses : int, optional
        Pool size (per source).
    margin : float, optional
        Scores within ``margin`` of the best count as equal, and among them the earliest
        candidate wins: RANSAC's result on ``src``/``dst``, then its pool by support, then the
        extra sources' in their order. The frame cannot tell poses related by a symmetry of
        the shape apart (a box turned over explains the depth as well); the support can.
    threshold : float, optional
        Inlier distance, metres.
    extra_sources : sequence of ((k, 3), (k, 3)) float64 pairs, optional
        Further correspondence sets to draw hypotheses from.
    rng : numpy.random.Generator
        Used by every RANSAC run in turn.
    **ransac_options
        Passed to :func:`prose.registration.ransac` (max_iterations, confidence, batch_size,
        local_refits).

    Returns
    -------
    RansacResult
        The chosen pose (refitted on its inliers among ``src``/``dst``, as RANSAC's is), those
        inliers at ``threshold`` and the iterations of all RANSAC runs.
    """
    candidates, iterations = [], 0
    for source, target in [(src, dst), *(s for s in extra_sources if len(s[0]) >= 3)]:
        pool = HypothesisPool(hypotheses, source.mean(axis=0), 2.0 * threshold)
        result = ransac(source, target, threshold=threshold, pool=pool, rng=rng, **ransac_options)
        poses, counts = pool.poses()
        candidates += [result.T[None], poses[counts >= MIN_SUPPORT_RATIO * result.n_inliers]]
        iterations += result.iterations
    candidates = np.concatenate(candidates)
    scores = verify(candidates)
    chosen = int(np.flatnonzero(scores >= scores.max() - margin)[0])
    T, inliers = refit_on_inliers(candidates[chosen], src, dst, threshold)
    return RansacResult(T=T, inliers=inliers, iterations=iterations)
