"""The best mutually distinct poses met during a registration, for verification by other evidence than inliers."""

from __future__ import annotations

import numba
import numpy as np


class HypothesisPool:
    """The best mutually distinct poses met during a registration, by inlier count.

    Two poses are the same hypothesis when they move the source centroid to within
    ``separation_m`` of each other and differ by less than ``separation_deg`` in rotation;
    the one with more inliers is kept (the first met on ties).

    Parameters
    ----------
    size : int
        Poses kept.
    centre : (3,) float64
        Source centroid, metres.
    separation_m : float
        Translation separation at the centroid, metres.
    separation_deg : float, optional
        Rotation separation, degrees.
    """

    def __init__(self, size: int, centre: np.ndarray, separation_m: float, separation_deg: float = 10.0):
        if isinstance(size, bool) or not isinstance(size, (int, np.integer)) or size < 1:
            raise ValueError(f"size must be an integer >= 1; got {size!r}")
        self.size = int(size)
        self.centre = np.ascontiguousarray(centre, dtype=np.float64)
        if self.centre.shape != (3,):
            raise ValueError(f"centre must be (3,); got shape {self.centre.shape}")
        self.separation_m = float(separation_m)
        self.min_cos = float(np.cos(np.radians(separation_deg)))
        # the kept poses, most inliers first, in the first self._kept slots
        self._T = np.zeros((self.size, 4, 4))
        self._moved = np.zeros((self.size, 3))  # where each kept pose moves the centre
        self._counts = np.zeros(self.size, dtype=np.int64)
        self._kept = 0

    def offer(self, T: np.ndarray, inliers: np.ndarray) -> None:
        """Add poses ``T`` (b, 4, 4) with their inlier counts (b,), most-supported first."""
        inliers = np.ascontiguousarray(inliers, dtype=np.int64)
        T = np.ascontiguousarray(T, dtype=np.float64)
        if inliers.ndim != 1 or T.shape != (inliers.shape[0], 4, 4):
            raise ValueError(f"offer takes poses (b, 4, 4) and counts (b,); got {T.shape} and {inliers.shape}")
        order = np.argsort(-inliers, kind="stable")
        self._kept = _offer(T, inliers, order, self.centre, self.separation_m, self.min_cos,
                            self._T, self._moved, self._counts, self._kept)

    def poses(self) -> tuple[np.ndarray, np.ndarray]:
        """The kept poses, most inliers first: (h, 4, 4) float64, and their inlier counts (h,) int64."""
        return self._T[:self._kept].copy(), self._counts[:self._kept].copy()


@numba.njit(cache=True, nogil=True)
def _offer(T, inliers, order, centre, separation_m, min_cos, kept_T, kept_moved, kept_counts, n):
    """The offers in ``order``, one after another, into the ``n`` kept slots; returns how many are
    kept then. The slots stay sorted by count, stably (a pose that gains inliers, or a new one,
    moves up past the poses with fewer only)."""
    size = kept_counts.shape[0]
    moved = np.empty(3)
    for k in order:
        count = inliers[k]
        if n == size and count <= kept_counts[n - 1]:
            return n  # the rest have no more inliers than the weakest kept pose
        for r in range(3):
            moved[r] = T[k, r, 0] * centre[0] + T[k, r, 1] * centre[1] + T[k, r, 2] * centre[2] + T[k, r, 3]
        slot = -1
        for h in range(n):
            d0, d1, d2 = kept_moved[h, 0] - moved[0], kept_moved[h, 1] - moved[1], kept_moved[h, 2] - moved[2]
            trace = 0.0
            for r in range(3):
                for c in range(3):
                    trace += kept_T[h, r, c] * T[k, r, c]
            if np.sqrt(d0 * d0 + d1 * d1 + d2 * d2) < separation_m and (trace - 1.0) / 2.0 > min_cos:
                slot = h
                break
        if slot >= 0 and count <= kept_counts[slot]:
            continue  # the same hypothesis is kept with at least as many inliers
        if slot < 0:
            slot = n if n < size else size - 1  # a new pose: appended, or in place of the weakest
            n = min(n + 1, size)
        kept_T[slot] = T[k]
        kept_moved[slot] = moved
        kept_counts[slot] = count
        while slot > 0 and kept_counts[slot - 1] < count:
            for r in range(4):
                for c in range(4):
                    kept_T[slot - 1, r, c], kept_T[slot, r, c] = kept_T[slot, r, c], kept_T[slot - 1, r, c]
            for r in range(3):
                kept_moved[slot - 1, r], kept_moved[slot, r] = kept_moved[slot, r], kept_moved[slot - 1, r]
            kept_counts[slot - 1], kept_counts[slot] = kept_counts[slot], kept_counts[slot - 1]
            slot -= 1
    return n
