"""Pose verification against the frame: how well does a relative pose explain the depth image?

Registration scores a hypothesis by its feature inliers, so a wrong pose that many wrong
matches agree on (symmetric faces, repeated teeth, a label seen on two faces) beats the right
one. The frame itself offers a check that no feature enters: move the anchor's observed
points by the hypothesis into instance j; where the camera sees them, they must land on
instance j's observed surface, and none may float in front of what the camera saw (free
space). The same holds from j back to the anchor under the inverse pose.

The depth cannot tell apart poses related by a symmetry of the shape (a box turned over, a
cup turned about its axis). :func:`photometric_agreement` compares the image itself, pixel by
pixel, where a pose makes two instances coincide (option ``verification_photometric_weight``);
it needs poses aligned to a few pixels, which ICP of every candidate before scoring gives
(``refine`` of :func:`verified_ransac`, option ``verification_refine_iterations``). Measured
(docs/prose_accuracy.md), the two together chose better on printed objects and worse on metal,
which the gate of :func:`pair_score` answers.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numba
import numpy as np
from scipy.ndimage import gaussian_filter, map_coordinates

from .lift import lift_mask
from .hypothesis_pool import HypothesisPool
from .registration import RansacResult, inlier_mask, ransac, refit_on_inliers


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
    gray : (H, W) float32 or None
        Intensity in [0, 255] (the mean of RGB), for :func:`photometric_agreement`; None when
        no image was given.

    The pixels of each instance (:func:`instance_pixels`) are lifted once per view and kept
    with it, so the view's arrays must not change after it is made.
    """

    depth_m: np.ndarray
    K: np.ndarray
    labels: np.ndarray
    gray: np.ndarray | None = None
    _pixels: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    @classmethod
    def from_masks(
        cls, depth_m: np.ndarray, K: np.ndarray, masks: np.ndarray, image: np.ndarray | None = None
    ) -> "FrameView":
        """Build from an (N, H, W) bool mask stack (the first mask wins where two overlap) and,
        optionally, the (H, W, 3) RGB or (H, W) gray uint8 image."""
        labels = np.full(depth_m.shape, -1, dtype=np.int32)
        for i in range(len(masks) - 1, -1, -1):  # last to first, so the first mask is written last
            labels[masks[i]] = i
        gray = None
        if image is not None:
            image = np.asarray(image, dtype=np.float32)
            gray = image.mean(axis=2) if image.ndim == 3 else image
        return cls(depth_m=depth_m, K=K, labels=labels, gray=gray)

    def smoothed(self, sigma_px: float) -> "FrameView":
        """The same view with its gray image blurred by a Gaussian of ``sigma_px`` pixels."""
        if self.gray is None:
            raise ValueError("the view has no image: build it with FrameView.from_masks(..., image=...)")
        return dataclasses.replace(self, gray=gaussian_filter(self.gray, sigma_px).astype(np.float32))


def _moved_and_projected(T: np.ndarray, points: np.ndarray, K: np.ndarray):
    """Points moved by each hypothesis and projected.

    Parameters
    ----------
    T : (b, 4, 4) float64
        Hypotheses, metres.
    points : (n, 3) float64
        Points, metres.
    K : (3, 3) float64
        Camera intrinsics.

    Returns
    -------
    z, u, v : (b, n) float64
        Depth in metres and pixel coordinates, unrounded (NaN where z = 0).
    """
    T = np.ascontiguousarray(T, dtype=np.float64)
    points = np.ascontiguousarray(points, dtype=np.float64)
    K = np.ascontiguousarray(K, dtype=np.float64)
    if T.ndim != 3 or T.shape[1:] != (4, 4) or points.ndim != 2 or points.shape[1] != 3 or K.shape != (3, 3):
        raise ValueError(f"poses must be (b, 4, 4), points (n, 3) and K (3, 3); got {T.shape}, {points.shape}, {K.shape}")
    z, u, v = (np.empty((T.shape[0], points.shape[0])) for _ in range(3))
    _project(T, points, K, z, u, v)
    return z, u, v


@numba.njit(cache=True, nogil=True)
def _project(T, points, K, z, u, v):
    for b in range(T.shape[0]):
        r00, r01, r02, t0 = T[b, 0, 0], T[b, 0, 1], T[b, 0, 2], T[b, 0, 3]
        r10, r11, r12, t1 = T[b, 1, 0], T[b, 1, 1], T[b, 1, 2], T[b, 1, 3]
        r20, r21, r22, t2 = T[b, 2, 0], T[b, 2, 1], T[b, 2, 2], T[b, 2, 3]
        for n in range(points.shape[0]):
            p0, p1, p2 = points[n, 0], points[n, 1], points[n, 2]
            m0 = r00 * p0 + r01 * p1 + r02 * p2 + t0
            m1 = r10 * p0 + r11 * p1 + r12 * p2 + t1
            m2 = r20 * p0 + r21 * p1 + r22 * p2 + t2
            z[b, n] = m2
            if m2 == 0.0:
                u[b, n] = v[b, n] = np.nan
            else:
                u[b, n] = (K[0, 0] * m0 + K[0, 1] * m1 + K[0, 2] * m2) / m2
                v[b, n] = (K[1, 0] * m0 + K[1, 1] * m1 + K[1, 2] * m2) / m2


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
    z, u, v = _moved_and_projected(T, points, view.K)
    u, v = np.rint(u), np.rint(v)
    height, width = view.depth_m.shape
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


#: Pixels of an instance a photometric check moves at most (an even stride over its mask).
PHOTOMETRIC_MAX_PIXELS = 3000
#: Co-visible pixels below which a hypothesis's photometric score is 0 (too few to correlate).
PHOTOMETRIC_MIN_PIXELS = 30


def instance_pixels(view: FrameView, index: int, max_pixels: int = PHOTOMETRIC_MAX_PIXELS):
    """Pixels of instance ``index`` with depth (:func:`prose.lift.lift_mask`), thinned to at most
    ``max_pixels`` by an even stride; lifted on the first call for the view, then read from it.

    Returns
    -------
    pixels : (n, 2) int64, read-only
        Column u and row v of each pixel.
    points : (n, 3) float64, read-only
        Their back-projected points, camera frame, metres.
    """
    key = (index, max_pixels)
    if key not in view._pixels:
        cloud = lift_mask(view.depth_m, view.K, view.labels == index)
        step = max(1, -(-len(cloud) // max_pixels))
        pixels, points = cloud.pixels[::step].astype(np.int64), cloud.points[::step]
        pixels.flags.writeable = points.flags.writeable = False
        view._pixels[key] = pixels, points
    return view._pixels[key]


def photometric_agreement(T: np.ndarray, source: int, target: int, view: FrameView, tolerance_m: float) -> np.ndarray:
    """Normalised cross-correlation of the image where a hypothesis makes two instances coincide.

    The pixels of instance ``source`` (with depth; :func:`instance_pixels`) are moved by each
    hypothesis and projected; where they land on instance ``target`` within ``tolerance_m``
    of its measured depth (co-visible), the gray value at the source pixel is paired with
    the (bilinear) gray value where it lands. The score is the correlation of the pairs:
    robust to a gain and offset of the shading between the two instances, near 0 for a pose
    that puts one print on an unrelated part of the other (a box turned over puts its front
    on the other's back).

    Parameters
    ----------
    T : (b, 4, 4) float64
        Hypotheses ``X_target ≈ T X_source``, metres.
    source, target : int
        Instance indices in ``view.labels``.
    view : FrameView
        With ``gray`` (typically :meth:`FrameView.smoothed`).
    tolerance_m : float
        Depth agreement band, metres.

    Returns
    -------
    (b,) float64
        In [-1, 1]; 0 where fewer than :data:`PHOTOMETRIC_MIN_PIXELS` pixels are co-visible.
    """
    if view.gray is None:
        raise ValueError("photometric_agreement needs view.gray: build the view with FrameView.from_masks(..., image=...)")
    pixels, points = instance_pixels(view, source)
    z, u, v = _moved_and_projected(T, points, view.K)
    height, width = view.depth_m.shape
    inside = (z > 0) & (u >= 0) & (u <= width - 1) & (v >= 0) & (v <= height - 1)
    u, v = np.where(inside, u, 0.0), np.where(inside, v, 0.0)
    ui, vi = np.rint(u).astype(np.int64), np.rint(v).astype(np.int64)
    measured = view.depth_m[vi, ui]
    weight = (inside & (view.labels[vi, ui] == target) & (measured > 0) & (np.abs(z - measured) < tolerance_m)).astype(np.float64)
    landed = map_coordinates(view.gray, [v.ravel(), u.ravel()], order=1).reshape(u.shape).astype(np.float64)
    here = np.broadcast_to(view.gray[pixels[:, 1], pixels[:, 0]].astype(np.float64), landed.shape)
    count = weight.sum(axis=1)
    safe = np.maximum(count, 1.0)[:, None]
    da = here - (weight * here).sum(axis=1, keepdims=True) / safe
    db = landed - (weight * landed).sum(axis=1, keepdims=True) / safe
    cov = (weight * da * db).sum(axis=1)
    spread = np.sqrt((weight * da * da).sum(axis=1) * (weight * db * db).sum(axis=1))
    with np.errstate(divide="ignore", invalid="ignore"):
        ncc = np.where(spread > 0, cov / spread, 0.0)
    return np.where(count >= PHOTOMETRIC_MIN_PIXELS, ncc, 0.0)


#: Hypotheses per photometric batch of :func:`pair_score` with ``best_only``.
PHOTOMETRIC_BATCH = 32
#: Slack of the bound that lets :func:`pair_score` skip a hypothesis: a mean correlation is at
#: most 1, give or take the rounding of the correlation.
_CORRELATION_SLACK = 1e-9


def pair_score(
    T: np.ndarray, source_points: np.ndarray, target_points: np.ndarray, source: int, target: int,
    view: FrameView, tolerance_m: float, photometric_weight: float = 0.0, photometric_gate: float = 0.0,
    *, best_only: bool = False,
) -> np.ndarray:
    """:func:`pair_agreement` plus ``photometric_weight`` x the mean :func:`photometric_agreement`
    of both directions.

    Parameters as :func:`pair_agreement`; ``view.gray`` is needed when ``photometric_weight > 0``.
    With ``photometric_gate`` > 0 the photometric term is left out of all ``b`` scores when none
    of the hypotheses reaches that mean correlation: no pose makes the two instances look alike,
    so the image (untextured, or specular metal whose shading moves with the pose) cannot judge.

    With ``best_only``, for a caller that wants the best hypothesis alone, the photometric term
    is computed in batches of :data:`PHOTOMETRIC_BATCH` hypotheses, highest depth agreement
    first, until the rest cannot reach the best score so far whatever their correlation (their
    agreement + ``photometric_weight`` is below it; while the gate is shut, none is skipped).
    Skipped hypotheses score -inf; the highest score and the first hypothesis with it are those
    of the full scores, bit for bit (each hypothesis's score is computed alone).

    Returns
    -------
    (b,) float64
        Higher = better explained, in [-2 - photometric_weight, 2 + photometric_weight] (and
        -inf where skipped).
    """
    agreement = pair_agreement(T, source_points, target_points, source, target, view, tolerance_m)
    if photometric_weight <= 0:
        return agreement
    if best_only:
        order, batch = np.argsort(-agreement, kind="stable"), PHOTOMETRIC_BATCH
    else:
        order, batch = np.arange(len(T)), max(len(T), 1)
    photometric, done, gate_open = np.zeros(len(T)), 0, photometric_gate <= 0
    while done < len(T):
        k = order[done:done + batch]
        photometric[k] = _mean_photometric(T[k], source, target, view, tolerance_m)
        done += len(k)
        gate_open = gate_open or photometric[order[:done]].max() >= photometric_gate
        if gate_open and done < len(T):
            best = np.max(agreement[order[:done]] + photometric_weight * photometric[order[:done]])
            if agreement[order[done]] + photometric_weight * (1.0 + _CORRELATION_SLACK) < best:
                break
    if not gate_open:
        return agreement
    score = np.full(len(T), -np.inf)
    scored = order[:done]
    score[scored] = agreement[scored] + photometric_weight * photometric[scored]
    return score


def _mean_photometric(T: np.ndarray, source: int, target: int, view: FrameView, tolerance_m: float) -> np.ndarray:
    """The mean :func:`photometric_agreement` of source -> target under T and back under T^-1, (b,) float64."""
    return 0.5 * (
        photometric_agreement(T, source, target, view, tolerance_m)
        + photometric_agreement(np.linalg.inv(T), target, source, view, tolerance_m)
    )


def principal_flips(T: np.ndarray, target_points: np.ndarray) -> np.ndarray:
    """Each hypothesis turned by half a turn about each principal axis of the target's points.

    A box, a can or a carton seen in part is nearly unchanged by these turns about its own
    axes through its centre, so its depth fits both a pose and its turned copies; the image can
    still tell them apart (:func:`photometric_agreement`).

    Parameters
    ----------
    T : (b, 4, 4) float64
        Hypotheses ``X_target ≈ T X_source``.
    target_points : (m, 3) float64, m >= 3
        Observed points of the target instance, metres.

    Returns
    -------
    (3 b, 4, 4) float64
        ``F_k T`` for the three half-turns ``F_k`` about the principal axes through the
        points' centroid, axis by axis.
    """
    centre = target_points.mean(axis=0)
    axes = np.linalg.svd(target_points - centre, full_matrices=False)[2]
    turns = []
    for axis in axes:
        F = np.eye(4)
        F[:3, :3] = 2.0 * np.outer(axis, axis) - np.eye(3)
        F[:3, 3] = centre - F[:3, :3] @ centre
        turns.append(F @ T)
    return np.concatenate(turns)


#: Inliers a pooled hypothesis needs, as a share of RANSAC's best, to be verified.
MIN_SUPPORT_RATIO = 0.25


def verified_ransac(
    src: np.ndarray,
    dst: np.ndarray,
    verify: Callable[[np.ndarray], np.ndarray],
    *,
    hypotheses: int = 32,
    threshold: float = 0.005,
    extra_sources: Sequence[tuple[np.ndarray, np.ndarray]] = (),
    refine: Callable[[np.ndarray], np.ndarray] | None = None,
    expand: Callable[[np.ndarray], np.ndarray] | None = None,
    expand_count: int = 16,
    rng: np.random.Generator,
    **ransac_options,
) -> RansacResult:
    """RANSAC whose pose is chosen by ``verify`` among its most-supported distinct hypotheses.

    :func:`prose.registration.ransac` runs as usual and fills a
    :class:`~prose.hypothesis_pool.HypothesisPool` of ``hypotheses`` poses; the pose is the one
    of the pool's poses with at least :data:`MIN_SUPPORT_RATIO` of RANSAC's inliers (and
    RANSAC's own result) that ``verify`` scores highest, e.g. :func:`pair_agreement` with the
    frame; the earliest wins a tie (RANSAC's result on ``src``/``dst``, then its pool by support,
    then the extra sources' in their order). The support floor keeps poses from three chance
    matches out: verification picks among what the correspondences support. With
    ``extra_sources`` (e.g. the pair's coarse matches Pi^0), RANSAC also runs on each of them and
    their hypotheses join the candidates: a pose that those matches find but the input hides can
    still be chosen.

    Parameters
    ----------
    src, dst : (m, 3) float64
        Correspondences, metres (what the returned inliers refer to).
    verify : callable
        Hypotheses (b, 4, 4) -> scores (b,), higher = better.
    hypotheses : int, optional
        Pool size (per source).
    threshold : float, optional
        Inlier distance, metres.
    extra_sources : sequence of ((k, 3), (k, 3)) float64 pairs, optional
        Further correspondence sets to draw hypotheses from.
    refine : callable, optional
        Hypotheses (b, 4, 4) -> refined hypotheses (b, 4, 4), applied to every candidate
        before ``verify`` (e.g. ICP on the two instances' points,
        :func:`prose.icp.icp_batch`); the chosen refined pose is returned as it is.
    expand : callable, optional
        Hypotheses (b, 4, 4) -> further hypotheses (c, 4, 4), applied to the first
        ``expand_count`` candidates (RANSAC's result, then the pool by support) and appended
        before ``refine`` (e.g. :func:`principal_flips`).
    expand_count : int, optional
    rng : numpy.random.Generator
        Used by every RANSAC run in turn.
    **ransac_options
        Passed to :func:`prose.registration.ransac` (max_iterations, confidence, batch_size).

    Returns
    -------
    RansacResult
        The chosen pose (refitted on its inliers among ``src``/``dst``, as RANSAC's is, unless
        ``refine`` is given), its inliers at ``threshold``, the iterations of all RANSAC runs and
        the chosen candidate's score (before that refit).
    """
    candidates, iterations = [], 0
    for source, target in [(src, dst), *(s for s in extra_sources if len(s[0]) >= 3)]:
        pool = HypothesisPool(hypotheses, source.mean(axis=0), 2.0 * threshold)
        result = ransac(source, target, threshold=threshold, pool=pool, rng=rng, **ransac_options)
        poses, counts = pool.poses()
        candidates += [result.T[None], poses[counts >= MIN_SUPPORT_RATIO * result.n_inliers]]
        iterations += result.iterations
    candidates = np.concatenate(candidates)
    if expand is not None:
        candidates = np.concatenate([candidates, expand(candidates[:expand_count])])
    if refine is not None:
        candidates = refine(candidates)
    scores = verify(candidates)
    chosen = int(np.argmax(scores))
    score = float(scores[chosen])
    if refine is not None:
        T = candidates[chosen]
        return RansacResult(T=T, inliers=inlier_mask(T, src, dst, threshold), iterations=iterations, score=score)
    T, inliers = refit_on_inliers(candidates[chosen], src, dst, threshold)
    return RansacResult(T=T, inliers=inliers, iterations=iterations, score=score)
