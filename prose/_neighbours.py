"""Compiled (numba) nearest neighbours within a distance, for the ICP of many hypotheses.

:class:`NeighbourGrid` answers what ``scipy.spatial.cKDTree(points).query(x,
distance_upper_bound=r)`` answers, index for index, in about half its time on ICP's queries
(hundreds of thousands of moved points against an instance's few hundred samples): the points
are binned in a uniform grid of cells no smaller than ``r``, so a query looks at its own cell
and the neighbouring ones that can still hold a nearer point. The squared distance is summed
as cKDTree sums it for three coordinates, ``(dx dx + dy dy) + dz dz``, and a point counts
when it is strictly nearer than ``r``; where two points are exactly as near, cKDTree itself
answers (which one it returns depends on its tree). The binning, :func:`bin_points`, is also the
FPFH's radius search (:mod:`prose.features._fpfh_kernels`).
"""

from __future__ import annotations

import functools

import numba
import numpy as np

#: Cells per axis at most; above, the cells grow beyond the query distance.
MAX_CELLS_PER_AXIS = 64


class NeighbourGrid:
    """The points binned for nearest-neighbour queries within ``max_distance``.

    Parameters
    ----------
    points : (m, 3) float64
        Points to search, metres.
    max_distance : float
        Query distance, metres, > 0 and finite.
    """

    def __init__(self, points: np.ndarray, max_distance: float):
        if not 0 < max_distance < np.inf:
            raise ValueError(f"max_distance must be positive and finite; got {max_distance}")
        self.points = np.ascontiguousarray(points, dtype=np.float64)
        self.max_distance = float(max_distance)
        lo = self.points.min(axis=0)
        extent = float((self.points.max(axis=0) - lo).max())
        # a margin over the distance, so that rounding cannot put a point within it two cells away
        cell = max(self.max_distance * (1.0 + 1e-6), extent / MAX_CELLS_PER_AXIS)
        self._lo, self._cell = lo, cell
        self._dims, self._order, self._start = bin_points(self.points, lo, cell)

    def nearest(self, queries: np.ndarray) -> np.ndarray:
        """Index of the nearest point strictly within ``max_distance`` of each query, -1 where none.

        Parameters
        ----------
        queries : (q, 3) float64
            Metres, finite (as cKDTree requires).

        Returns
        -------
        (q,) int64
            As ``cKDTree(points).query(queries, distance_upper_bound=max_distance)``'s indices
            where its distances are finite.
        """
        queries = np.ascontiguousarray(queries, dtype=np.float64)
        if not np.isfinite(queries).all():
            raise ValueError("queries must be finite; got NaN or infinite coordinates")
        nearest, tied = _nearest(
            self.points, self._lo, self._dims, self._order, self._start, self._cell, queries, self.max_distance
        )
        if tied.any():
            distance, index = self._tree.query(queries[tied], distance_upper_bound=self.max_distance)
            nearest[tied] = np.where(np.isfinite(distance), index, -1)
        return nearest

    @functools.cached_property
    def _tree(self):
        """cKDTree of the points, for the queries with exact ties (built on the first one)."""
        from scipy.spatial import cKDTree

        return cKDTree(self.points)


@numba.njit(cache=True, nogil=True)
def bin_points(points, lo, cell):
    """Cells per axis (3,) int64, the point indices sorted by cell (m,) int64 and where each cell's
    run of them starts (cells + 1,) int64, of a grid of ``cell`` metres from corner ``lo`` (3,)."""
    dims = np.empty(3, dtype=np.int64)
    for k in range(3):
        dims[k] = int(np.floor((points[:, k].max() - lo[k]) / cell)) + 1
    cells = np.empty(points.shape[0], dtype=np.int64)
    for p in range(points.shape[0]):
        c0 = int(np.floor((points[p, 0] - lo[0]) / cell))
        c1 = int(np.floor((points[p, 1] - lo[1]) / cell))
        c2 = int(np.floor((points[p, 2] - lo[2]) / cell))
        cells[p] = (c0 * dims[1] + c1) * dims[2] + c2
    order = np.argsort(cells, kind="mergesort")
    start = np.zeros(dims[0] * dims[1] * dims[2] + 1, dtype=np.int64)
    for p in range(points.shape[0]):
        start[cells[p] + 1] += 1
    for c in range(1, start.shape[0]):
        start[c] += start[c - 1]
    return dims, order, start


@numba.njit(cache=True, nogil=True)
def _scan(points, order, first, last, x, best, arg, tie):
    """The points ``order[first:last]`` against query ``x`` (3,): the best squared distance so far,
    its point (-1 = none) and whether another point is exactly as near."""
    for s in range(first, last):
        p = order[s]
        d0 = points[p, 0] - x[0]
        d1 = points[p, 1] - x[1]
        d2 = points[p, 2] - x[2]
        d = d0 * d0 + d1 * d1 + d2 * d2
        if d < best:
            best, arg, tie = d, p, False
        elif d == best and arg >= 0:
            tie = True
    return best, arg, tie


@numba.njit(cache=True, nogil=True)
def _nearest(points, lo, dims, order, start, cell, queries, max_distance):
    """Nearest point within ``max_distance`` of every query, (q,) int64 (-1 = none), and whether it
    was tied, (q,) bool: the query's own cell first, then each neighbouring cell that is nearer
    than the best point so far."""
    nearest = np.full(queries.shape[0], -1, dtype=np.int64)
    tied = np.zeros(queries.shape[0], dtype=np.bool_)
    gap = np.empty((3, 3))  # squared distance to the neighbouring cells below, level with, above, per axis
    c = np.empty(3, dtype=np.int64)
    for i in range(queries.shape[0]):
        x = queries[i]
        inside = True
        for k in range(3):
            f = np.floor((x[k] - lo[k]) / cell)
            if not -1 <= f <= dims[k]:
                inside = False
                break
            c[k] = int(f)
            below = x[k] - (lo[k] + c[k] * cell)
            above = lo[k] + (c[k] + 1) * cell - x[k]
            gap[k, 0], gap[k, 1], gap[k, 2] = below * below, 0.0, above * above
        if not inside:
            continue
        best, arg, tie = max_distance * max_distance, -1, False
        if 0 <= c[0] < dims[0] and 0 <= c[1] < dims[1] and 0 <= c[2] < dims[2]:
            own = (c[0] * dims[1] + c[1]) * dims[2] + c[2]
            best, arg, tie = _scan(points, order, start[own], start[own + 1], x, best, arg, tie)
        for a in range(max(c[0] - 1, 0), min(c[0] + 2, dims[0])):
            for b in range(max(c[1] - 1, 0), min(c[1] + 2, dims[1])):
                for e in range(max(c[2] - 1, 0), min(c[2] + 2, dims[2])):
                    if a == c[0] and b == c[1] and e == c[2]:
                        continue
                    # the slack keeps a cell whose distance rounding may have overstated
                    if gap[0, a - c[0] + 1] + gap[1, b - c[1] + 1] + gap[2, e - c[2] + 1] > best * (1.0 + 1e-9):
                        continue
                    cell_id = (a * dims[1] + b) * dims[2] + e
                    best, arg, tie = _scan(points, order, start[cell_id], start[cell_id + 1], x, best, arg, tie)
        nearest[i] = arg
        tied[i] = tie
    return nearest, tied
