"""Compiled (numba) FPFH: Open3D's ``compute_fpfh_feature``, the same float64 bits, in less work.

Open3D (0.20, ``pipelines/registration/Feature.cpp``) describes a point by its simplified
point feature histogram (SPFH: 3 x 11 bins of the pair features of the point with each of its
neighbours, each neighbour adding 100 / (neighbours) to a bin) plus the SPFHs of its
neighbours weighted by 1 / squared distance and normalised per 11-bin block to 100. The
neighbours are those strictly within the radius (its hybrid search, at most ``max_nn`` of the
nearest, the point itself first).

This module computes the same numbers, in the same floating-point operations, so that the
descriptors are bit for bit Open3D's (test: ``tests/prose/test_prose_fpfh_kernels.py``; where
two neighbours of a point are at exactly the same distance, as on a regular grid, Open3D sums
them in its tree's order, so the last bits can differ there):

- the neighbours are found once per point in a uniform grid of cells one radius wide
  (:func:`prose._neighbours.bin_points`) and kept as lists (CSR);
- a pair feature is computed once for both of its points: Open3D's ``ComputePairFeatures``
  gives the same three values for (p, q) and (q, p) unless the two normals make exactly the
  same angle with the line through the points (then both directions are computed), and an
  SPFH bin is a count of equal increments, whatever their order;
- the 1 / d^2-weighted sums of the descriptor run over each point's neighbours sorted by
  squared distance, the order of Open3D's search.

When a point has more neighbours than ``max_nn`` (the cap truncates them to the nearest, which
is no longer symmetric) every point's SPFH is computed from its own truncated list, as Open3D does.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .._neighbours import bin_points

#: Bins per pair-feature angle (Open3D's FPFH: 3 x 11 = 33 values).
BINS = 11
#: Two cosines in [0, 1] further apart than this have acos values in the same order, computed:
#: acos falls at least as fast as its argument, its values in [0, pi / 2] have ulps of at most
#: 2.2e-16 and libm's acos is within one ulp, so a true gap of 4e-15 cannot round away.
_ACOS_SEPARATION = 4e-15


@numba.njit(cache=True, nogil=True)
def _radius_lists(points, radius, max_nn):
    """Neighbours strictly within ``radius`` of every point (the point itself included), nearest
    ``max_nn`` when more: CSR start (n + 1,) int64, indices (nnz,) int64, squared distances (nnz,)
    float64 (each list in grid order unless truncated, then by distance), and whether any list was
    truncated."""
    n = points.shape[0]
    cell = radius * (1.0 + 1e-6)  # a margin, so that rounding cannot put a neighbour two cells away
    r2 = radius * radius
    lo = np.empty(3)
    for k in range(3):
        lo[k] = points[:, k].min()
    dims, order, start = bin_points(points, lo, cell)
    counts = np.zeros(n + 1, dtype=np.int64)
    for sweep in range(2):  # count, then fill
        if sweep == 1:
            for i in range(n):
                counts[i + 1] += counts[i]
            index = np.empty(counts[n], dtype=np.int64)
            dist2 = np.empty(counts[n])
        for i in range(n):
            x0, x1, x2 = points[i, 0], points[i, 1], points[i, 2]
            c0 = int(np.floor((x0 - lo[0]) / cell))
            c1 = int(np.floor((x1 - lo[1]) / cell))
            c2 = int(np.floor((x2 - lo[2]) / cell))
            m = 0
            for a in range(max(c0 - 1, 0), min(c0 + 2, dims[0])):
                for b in range(max(c1 - 1, 0), min(c1 + 2, dims[1])):
                    for e in range(max(c2 - 1, 0), min(c2 + 2, dims[2])):
                        cid = (a * dims[1] + b) * dims[2] + e
                        for s in range(start[cid], start[cid + 1]):
                            p = order[s]
                            # nanoflann's squared L2 of three coordinates: ((d0 d0 + d1 d1) + d2 d2)
                            d0 = x0 - points[p, 0]
                            d1 = x1 - points[p, 1]
                            d2 = x2 - points[p, 2]
                            d = d0 * d0 + d1 * d1 + d2 * d2
                            if d < r2:
                                if sweep == 1:
                                    index[counts[i] + m] = p
                                    dist2[counts[i] + m] = d
                                m += 1
            if sweep == 0:
                counts[i + 1] = m
    truncated = False
    for i in range(n):
        if counts[i + 1] - counts[i] > max_nn:
            truncated = True
    if not truncated:
        return counts, index, dist2, False
    kept = np.zeros(n + 1, dtype=np.int64)
    for i in range(n):
        kept[i + 1] = kept[i] + min(counts[i + 1] - counts[i], max_nn)
    kept_index = np.empty(kept[n], dtype=np.int64)
    kept_dist2 = np.empty(kept[n])
    for i in range(n):
        lo_i, hi_i = counts[i], counts[i + 1]
        nearest = np.argsort(dist2[lo_i:hi_i], kind="mergesort")[: kept[i + 1] - kept[i]]
        for k in range(nearest.shape[0]):
            kept_index[kept[i] + k] = index[lo_i + nearest[k]]
            kept_dist2[kept[i] + k] = dist2[lo_i + nearest[k]]
    return kept, kept_index, kept_dist2, True


@numba.njit(cache=True, nogil=True)
def _pair_bins(p1, n1, p2, n2):
    """Open3D's ``ComputePairFeatures`` of (p1, n1) and (p2, n2), binned as its SPFH bins them:
    the three bin indices in [0, 11), and whether the pair is symmetric (the normals' angles with
    the line through the points differ, so (p2, n2), (p1, n1) gives the same bins)."""
    dx, dy, dz = p2[0] - p1[0], p2[1] - p1[1], p2[2] - p1[2]
    d = math.sqrt(dx * dx + dy * dy + dz * dz)
    f0, f1, f2, symmetric = 0.0, 0.0, 0.0, True
    if d != 0.0:
        a1 = (n1[0] * dx + n1[1] * dy + n1[2] * dz) / d
        a2 = (n2[0] * dx + n2[1] * dy + n2[2] * dz) / d
        m0, m1, m2, q0, q1, q2 = n1[0], n1[1], n1[2], n2[0], n2[1], n2[2]
        x1, x2 = abs(a1), abs(a2)
        if x1 <= 1.0 and x2 <= 1.0 and abs(x1 - x2) > _ACOS_SEPARATION:
            swap, symmetric = x1 < x2, True  # acos is decreasing: the order of the angles, without them
        else:
            angle1, angle2 = math.acos(x1), math.acos(x2)  # NaN above 1: neither order, as in Open3D
            swap = angle1 > angle2
            symmetric = swap or angle1 < angle2
        if swap:
            m0, m1, m2, q0, q1, q2 = n2[0], n2[1], n2[2], n1[0], n1[1], n1[2]
            dx, dy, dz = -dx, -dy, -dz
            f2 = -a2
        else:
            f2 = a1
        v0, v1, v2 = dy * m2 - dz * m1, dz * m0 - dx * m2, dx * m1 - dy * m0
        v_norm = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
        if v_norm == 0.0:
            f2 = 0.0
        else:
            v0, v1, v2 = v0 / v_norm, v1 / v_norm, v2 / v_norm
            w0, w1, w2 = m1 * v2 - m2 * v1, m2 * v0 - m0 * v2, m0 * v1 - m1 * v0
            f1 = v0 * q0 + v1 * q1 + v2 * q2
            f0 = math.atan2(w0 * q0 + w1 * q1 + w2 * q2, m0 * q0 + m1 * q1 + m2 * q2)
    h0 = min(max(int(math.floor(BINS * (f0 + math.pi) / (2.0 * math.pi))), 0), BINS - 1)
    h1 = min(max(int(math.floor(BINS * (f1 + 1.0) * 0.5)), 0), BINS - 1)
    h2 = min(max(int(math.floor(BINS * (f2 + 1.0) * 0.5)), 0), BINS - 1)
    return h0, h1, h2, symmetric


@numba.njit(cache=True, nogil=True)
def _add_pair(spfh, i, p, points, normals, increment):
    """Add the pair (i, p)'s bins to point i's SPFH; returns whether the pair is symmetric."""
    h0, h1, h2, symmetric = _pair_bins(points[i], normals[i], points[p], normals[p])
    spfh[i, h0] += increment
    spfh[i, BINS + h1] += increment
    spfh[i, 2 * BINS + h2] += increment
    return h0, h1, h2, symmetric


@numba.njit(cache=True, nogil=True)
def _spfh(points, normals, start, index, need, per_point):
    """(n, 33) SPFH of the points marked in ``need`` (others: partial or 0)."""
    n = points.shape[0]
    spfh = np.zeros((n, 3 * BINS))
    increment = np.zeros(n)
    for i in range(n):
        if start[i + 1] - start[i] > 1:
            increment[i] = 100.0 / (start[i + 1] - start[i] - 1)
    for i in range(n):
        if start[i + 1] - start[i] <= 1:
            continue
        for s in range(start[i], start[i + 1]):
            p = index[s]
            if p == i:
                continue
            if per_point:
                if need[i]:
                    _add_pair(spfh, i, p, points, normals, increment[i])
                continue
            if p < i or not (need[i] or need[p]):
                continue  # each unordered pair once, from its lower index
            h0, h1, h2, symmetric = _add_pair(spfh, i, p, points, normals, increment[i])
            if symmetric:
                spfh[p, h0] += increment[p]
                spfh[p, BINS + h1] += increment[p]
                spfh[p, 2 * BINS + h2] += increment[p]
            else:
                _add_pair(spfh, p, i, points, normals, increment[p])
    return spfh


@numba.njit(cache=True, nogil=True)
def fpfh_at(points, normals, radius, max_nn, described):
    """FPFH of the points ``described`` of a cloud with normals, as Open3D's
    ``compute_fpfh_feature(cloud, KDTreeSearchParamHybrid(radius, max_nn), described)``.

    Parameters
    ----------
    points, normals : (n, 3) float64
        The cloud (metres) and its unit normals.
    radius : float
        Neighbourhood radius, metres.
    max_nn : int
        Neighbour cap (the point itself counted).
    described : (m,) int64
        Indices of the points to describe.

    Returns
    -------
    (m, 33) float64
        Row k describes ``points[described[k]]`` (Open3D returns its rows in increasing index
        order: the same rows when ``described`` is sorted).
    """
    start, index, dist2, truncated = _radius_lists(points, radius, max_nn)
    need = np.zeros(points.shape[0], dtype=np.bool_)
    for q in range(described.shape[0]):
        for s in range(start[described[q]], start[described[q] + 1]):
            need[index[s]] = True
    spfh = _spfh(points, normals, start, index, need, truncated)
    out = np.zeros((described.shape[0], 3 * BINS))
    for q in range(described.shape[0]):
        i = described[q]
        lo_i, hi_i = start[i], start[i + 1]
        if hi_i - lo_i <= 1:
            continue
        sums = np.zeros(3)
        for k in np.argsort(dist2[lo_i:hi_i], kind="mergesort"):  # Open3D's order: nearest first
            p, d = index[lo_i + k], dist2[lo_i + k]
            if p == i or d == 0.0:
                continue
            for block in range(3):
                for j in range(block * BINS, (block + 1) * BINS):
                    value = spfh[p, j] / d
                    sums[block] += value
                    out[q, j] += value
        for block in range(3):
            scale = 100.0 / sums[block] if sums[block] != 0.0 else 0.0
            for j in range(block * BINS, (block + 1) * BINS):
                out[q, j] = out[q, j] * scale + spfh[i, j]
    return out
