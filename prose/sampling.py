"""Farthest point sampling (FPS)."""

from __future__ import annotations

import numba
import numpy as np


def farthest_point_sampling(points: np.ndarray, n_samples: int) -> np.ndarray:
    """Greedy farthest point sampling with a deterministic start.

    The first sample is the point farthest from the centroid (ties: lowest index); each
    further sample is the point farthest from those already chosen (ties: lowest index). The
    start rule does not depend on the order of the points, and moves with the cloud under a
    rigid motion.

    Parameters
    ----------
    points : (n, 3) float64
        Points in metres.
    n_samples : int
        Number of samples W. When ``n <= W`` every point is returned (in FPS order).

    Returns
    -------
    (min(n, W),) int64
        Indices into ``points``, in the order they were chosen.
    """
    n = points.shape[0]
    count = min(n, n_samples)
    if count == 0:
        return np.empty(0, dtype=np.int64)
    centred = points - points.mean(axis=0)
    first = int(np.argmax(np.einsum("ij,ij->i", centred, centred)))
    return _farthest_from(np.ascontiguousarray(points, dtype=np.float64), first, count)


@numba.njit(cache=True, nogil=True)
def _farthest_from(points, first, count):
    """FPS from sample ``first``: (count,) int64. A squared distance is summed as
    ``(dx dx + dz dz) + dy dy``, the order of numpy's ``einsum("ij,ij->i")`` of three columns (its
    two-lane loop) that the samples were first chosen with."""
    n = points.shape[0]
    chosen = np.empty(count, dtype=np.int64)
    chosen[0] = first
    nearest_sq = np.full(n, np.inf)
    for k in range(1, count):
        c0, c1, c2 = points[chosen[k - 1], 0], points[chosen[k - 1], 1], points[chosen[k - 1], 2]
        best, arg = -1.0, 0
        for p in range(n):
            d0, d1, d2 = points[p, 0] - c0, points[p, 1] - c1, points[p, 2] - c2
            d = (d0 * d0 + d2 * d2) + d1 * d1
            if d < nearest_sq[p]:
                nearest_sq[p] = d
            if nearest_sq[p] > best:
                best, arg = nearest_sq[p], p
        chosen[k] = arg
    return chosen
