"""Rigid registration from correspondences: Kabsch and seeded RANSAC.

The pool of distinct hypotheses: :mod:`prose.hypothesis_pool`; ICP: :mod:`prose.icp`.

All poses are 4x4 float64 matrices T with ``dst ≈ R src + t`` (metres).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._ransac_kernels import column_counts_below, triplet_kabsch
from .hypothesis_pool import HypothesisPool


@dataclass(frozen=True)
class RansacResult:
    """Outcome of a correspondence RANSAC.

    Attributes
    ----------
    T : (4, 4) float64
        Pose mapping source points onto target points.
    inliers : (m,) bool
        Correspondences within the threshold under ``T``.
    iterations : int
        Hypotheses evaluated.
    score : float or None
        The verification score of the chosen candidate
        (:func:`prose.verification.verified_ransac`; None for plain RANSAC).
    """

    T: np.ndarray
    inliers: np.ndarray
    iterations: int
    score: float | None = None

    @property
    def n_inliers(self) -> int:
        """Number of inlier correspondences."""
        return int(np.count_nonzero(self.inliers))

    @property
    def inlier_ratio(self) -> float:
        """Inliers / correspondences, in [0, 1] (0 without correspondences)."""
        return self.n_inliers / self.inliers.shape[0] if self.inliers.shape[0] else 0.0


def kabsch_batch(
    src: np.ndarray, dst: np.ndarray, weights: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares rigid transforms for a batch of point sets (Kabsch / Umeyama, no scale).

    Parameters
    ----------
    src, dst : (b, m, 3) float64
        Corresponding points, m >= 3 (metres).
    weights : (b, m) float64, optional
        Non-negative weight per correspondence (e.g. a 0/1 inlier mask; at least 3 positive
        per set); uniform when omitted.

    Returns
    -------
    R : (b, 3, 3) float64
        Proper rotations (det = +1).
    t : (b, 3) float64
        Translations, ``dst ≈ src @ R^T + t``.
    """
    if weights is None:
        mu_s = src.mean(axis=1)
        mu_d = dst.mean(axis=1)
        H = np.einsum("bmi,bmj->bij", src - mu_s[:, None], dst - mu_d[:, None])
    else:
        w = weights / weights.sum(axis=1, keepdims=True)
        mu_s = np.einsum("bm,bmi->bi", w, src)
        mu_d = np.einsum("bm,bmi->bi", w, dst)
        H = np.einsum("bm,bmi,bmj->bij", w, src - mu_s[:, None], dst - mu_d[:, None])
    U, _, Vt = np.linalg.svd(H)
    sign = np.sign(np.linalg.det(np.einsum("bij,bjk->bik", U, Vt)))
    sign[sign == 0] = 1.0
    D = np.ones((src.shape[0], 3))
    D[:, 2] = sign
    R = np.einsum("bji,bj,bkj->bik", Vt, D, U)
    t = mu_d - np.einsum("bij,bj->bi", R, mu_s)
    return R, t


def kabsch(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """Least-squares rigid transform between two corresponding point sets.

    Parameters
    ----------
    src, dst : (m, 3) float64
        Corresponding points, m >= 3 (metres).

    Returns
    -------
    (4, 4) float64
        T with ``dst ≈ R src + t``.
    """
    R, t = kabsch_batch(src[None], dst[None])
    return to_matrix(R[0], t[0])


def to_matrix(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Stack a rotation (3, 3) and a translation (3,) into a 4x4 pose."""
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


def _sample_triplets(m: int, count: int, rng: np.random.Generator) -> np.ndarray:
    """``count`` uniformly drawn triplets of distinct indices in [0, m), shape (count, 3)."""
    i0 = rng.integers(0, m, size=count)
    i1 = rng.integers(0, m - 1, size=count)
    i1 += i1 >= i0
    i2 = rng.integers(0, m - 2, size=count)
    lo, hi = np.minimum(i0, i1), np.maximum(i0, i1)
    i2 += i2 >= lo
    i2 += i2 >= hi
    return np.stack([i0, i1, i2], axis=1)


def required_iterations(inlier_ratio: float, confidence: float, sample_size: int = 3) -> float:
    """Hypotheses needed to draw one all-inlier sample with probability ``confidence``.

    ``log(1 - confidence) / log(1 - w^s)`` for inlier ratio w and sample size s; infinite
    for ``confidence = 1`` or w = 0, 1 when w = 1 (the rule Open3D uses).
    """
    p_good = inlier_ratio**sample_size
    if confidence >= 1.0 or p_good <= 0.0:
        return float("inf")
    if p_good >= 1.0:
        return 1.0
    return float(np.log(1.0 - confidence) / np.log(1.0 - p_good))


def ransac(
    src: np.ndarray,
    dst: np.ndarray,
    *,
    threshold: float = 0.005,
    max_iterations: int = 100_000,
    confidence: float = 0.999,
    batch_size: int = 1000,
    pool: HypothesisPool | None = None,
    rng: np.random.Generator,
) -> RansacResult:
    """Correspondence RANSAC with batched 3-point Kabsch hypotheses.

    Hypotheses are drawn in batches of ``batch_size`` triplets of distinct
    correspondences, solved by least squares (:func:`prose._ransac_kernels.triplet_kabsch`, the
    optimum :func:`kabsch_batch` finds, compiled) and scored by the number of
    correspondences with ``||R src + t - dst|| < threshold``; the best (first on ties)
    is kept. After each batch the run stops early once the iterations done reach
    :func:`required_iterations` for the best inlier ratio so far and ``confidence`` (as
    Open3D does); ``confidence = 1.0`` runs exactly ``max_iterations`` hypotheses, the
    paper's fixed 100k. Finally the pose is refitted by least squares on the inliers of the
    best hypothesis, kept if it has at least as many inliers. Same inputs and same ``rng`` state -> identical output.

    Parameters
    ----------
    src, dst : (m, 3) float64
        Corresponding points in metres, m >= 3.
    threshold : float, optional
        Inlier distance in metres (paper: 5 mm).
    max_iterations : int, optional
        Hypothesis cap (paper: 100k).
    confidence : float, optional
        Early-stop confidence in (0, 1]; 1.0 disables early stopping.
    batch_size : int, optional
        Hypotheses per vectorised batch.
    pool : HypothesisPool, optional
        Receives the :data:`POOL_OFFERS_PER_BATCH` most-supported hypotheses of every batch,
        for verification by other evidence than inliers.
    rng : numpy.random.Generator
        Source of the samples.

    Returns
    -------
    RansacResult
    """
    m = src.shape[0]
    if m < 3:
        raise ValueError(f"ransac needs at least 3 correspondences; got {m}")
    # Centred coordinates keep the expanded residuals below well conditioned.
    src_mean, dst_mean = src.mean(axis=0), dst.mean(axis=0)
    src_c, dst_c = src - src_mean, dst - dst_mean
    point_terms = _point_terms(src_c, dst_c)
    best_count, best_R, best_t = -1, np.eye(3), np.zeros(3)
    done = 0
    while done < max_iterations:
        count = min(batch_size, max_iterations - done)
        idx = _sample_triplets(m, count, rng)
        R, t = triplet_kabsch(src_c, dst_c, idx)
        scores = column_counts_below(_squared_residuals(point_terms, R, t), threshold**2)
        if pool is not None:
            offered = np.argsort(-scores, kind="stable")[:POOL_OFFERS_PER_BATCH]
            T_batch = np.tile(np.eye(4), (len(offered), 1, 1))
            T_batch[:, :3, :3] = R[offered]
            T_batch[:, :3, 3] = t[offered] + dst_mean - R[offered] @ src_mean
            pool.offer(T_batch, scores[offered])
        top = int(np.argmax(scores))
        if scores[top] > best_count:
            best_count, best_R, best_t = int(scores[top]), R[top], t[top]
        done += count
        if done >= required_iterations(best_count / m, confidence):
            break
    T, inliers = refit_on_inliers(to_matrix(best_R, best_t + dst_mean - best_R @ src_mean), src, dst, threshold)
    return RansacResult(T=T, inliers=inliers, iterations=done)


#: Most-supported hypotheses per RANSAC batch offered to a :class:`HypothesisPool`.
POOL_OFFERS_PER_BATCH = 256


def refit_on_inliers(T: np.ndarray, src: np.ndarray, dst: np.ndarray, threshold: float) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares refit of a hypothesis on its inliers, kept if it has at least as many.

    Parameters
    ----------
    T : (4, 4) float64
        Hypothesis.
    src, dst : (m, 3) float64
        Correspondences, metres.
    threshold : float
        Inlier distance, metres.

    Returns
    -------
    T : (4, 4) float64
    inliers : (m,) bool
    """
    inliers = inlier_mask(T, src, dst, threshold)
    if np.count_nonzero(inliers) >= 3:
        refit = kabsch(src[inliers], dst[inliers])
        refit_inliers = inlier_mask(refit, src, dst, threshold)
        if np.count_nonzero(refit_inliers) >= np.count_nonzero(inliers):
            T, inliers = refit, refit_inliers
    return T, inliers


def _point_terms(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """Per-correspondence factors of the expanded squared residual, (m, 17) float64.

    ``||R s + t - d||^2 = ||s||^2 + ||d||^2 + ||t||^2 + 2 s.(R^T t) - 2 vec(d s^T).vec(R) - 2 d.t``,
    so the residuals of all hypotheses are one matrix product (see :func:`_squared_residuals`).
    """
    outer = np.einsum("mi,mj->mij", dst, src).reshape(-1, 9)
    norms = np.einsum("ij,ij->i", src, src) + np.einsum("ij,ij->i", dst, dst)
    return np.column_stack([src, outer, dst, np.ones(len(src)), norms])


def _squared_residuals(point_terms: np.ndarray, R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Squared residuals ``||R_b s_p + t_b - d_p||^2`` of all hypotheses, (m, b) float64."""
    u = np.einsum("bji,bj->bi", R, t)  # R^T t
    hyp = np.column_stack([2.0 * u, -2.0 * R.reshape(-1, 9), -2.0 * t, np.einsum("bi,bi->b", t, t), np.ones(len(t))])
    return point_terms @ hyp.T


def inlier_mask(T: np.ndarray, src: np.ndarray, dst: np.ndarray, threshold: float) -> np.ndarray:
    """Correspondences with ``||T src - dst|| < threshold``, (m,) bool."""
    residual = src @ T[:3, :3].T + T[:3, 3] - dst
    return np.einsum("ij,ij->i", residual, residual) < threshold**2
