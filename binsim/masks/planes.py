"""Support planes of a depth image (the bin floor, its walls, a table) found by RANSAC.

One plane per round among the pixels not yet removed or refused: inliers lie within ``tol_m``
of it with normals within ``normal_deg`` of its normal, in patches of ``min_area_px`` or more
(grown by the rim of on-plane pixels whose normals the smoothing tilted). The plane is a
support when at most ``max_behind_fraction`` of the off-plane pixels around its patches lie
behind it (farther from the camera by more than ``tol_m``): things stand on a support or rise
from it (walls), while around an object's face lies the floor below it.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

#: RANSAC hypotheses per plane and the points each is scored on.
RANSAC_ITERATIONS = 200
RANSAC_SAMPLE_POINTS = 4000


def support_planes(points: np.ndarray, normals: np.ndarray, valid: np.ndarray, *, tol_m: float, normal_deg: float,
                   max_behind_fraction: float, rounds: int, min_area_px: int, reach_px: int,
                   rng: np.random.Generator) -> np.ndarray:
    """(H, W) bool: the pixels of the support planes (module docstring).

    Parameters
    ----------
    points : (H, W, 3) float64
        Camera-frame points of the measured depth, metres.
    normals : (H, W, 3) float64
        Their (smoothed) camera-facing unit normals.
    valid : (H, W) bool
        Pixels with depth.
    tol_m, normal_deg : float
        Inlier distance (metres) and normal angle (degrees).
    max_behind_fraction : float in [0, 1]
    rounds : int
        RANSAC rounds, one plane each.
    min_area_px : int
        Smallest inlier patch kept.
    reach_px : int
        How far (pixels) the smoothing tilted normals: on-plane pixels that near a patch join it,
        and twice that around the patches is where "behind" is counted.
    rng : numpy.random.Generator
    """
    removed = np.zeros(valid.shape, dtype=bool)
    tried = np.zeros(valid.shape, dtype=bool)
    cos_normal = math.cos(math.radians(normal_deg))
    for _ in range(rounds):
        candidates = np.flatnonzero(valid & ~removed & ~tried)
        if len(candidates) < 3:
            break
        plane = _ransac_plane(points.reshape(-1, 3)[candidates], tol_m, rng=rng)
        if plane is None:
            break
        normal, offset = plane
        distance = points @ normal + offset  # positive on the camera's side
        in_play = valid & ~removed
        on_plane = in_play & (np.abs(distance) < tol_m)
        patches, n = ndimage.label(on_plane & (np.abs(normals @ normal) > cos_normal))
        sizes = np.bincount(patches.ravel(), minlength=n + 1)[1:]
        support = np.isin(patches, 1 + np.flatnonzero(sizes >= min_area_px))
        # the rim where smoothing tilted the normals: on the plane, next to the patches
        support |= ndimage.binary_dilation(support, iterations=reach_px) & on_plane
        ring = ndimage.binary_dilation(support, iterations=2 * reach_px) & valid & ~on_plane
        behind = np.count_nonzero(ring & (distance < -tol_m))
        if not support.any() or behind > max_behind_fraction * max(np.count_nonzero(ring), 1):
            tried |= on_plane
            continue
        removed |= support
    return removed


def _ransac_plane(points: np.ndarray, tol_m: float, *, rng: np.random.Generator) -> tuple[np.ndarray, float] | None:
    """The plane (unit normal (3,), offset >= 0: n . x + offset = 0, the camera on the positive
    side) with most points within ``tol_m`` of :data:`RANSAC_ITERATIONS` hypotheses through 3
    random points, refitted to its inliers by least squares; None when every hypothesis is
    degenerate. ``points``: (n, 3) metres."""
    sample = points[rng.choice(len(points), size=min(len(points), RANSAC_SAMPLE_POINTS), replace=False)]
    triples = sample[rng.integers(len(sample), size=(RANSAC_ITERATIONS, 3))]
    normals = np.cross(triples[:, 1] - triples[:, 0], triples[:, 2] - triples[:, 0])
    norm = np.linalg.norm(normals, axis=1)
    good = norm > 1e-9
    if not good.any():
        return None
    normals = normals[good] / norm[good, None]
    offsets = -np.sum(normals * triples[good, 0], axis=1)
    counts = (np.abs(sample @ normals.T + offsets) < tol_m).sum(axis=0)
    best = int(np.argmax(counts))
    inliers = sample[np.abs(sample @ normals[best] + offsets[best]) < tol_m]
    centre = inliers.mean(axis=0)
    normal = np.linalg.svd(inliers - centre, full_matrices=False)[2][-1]
    if normal @ centre > 0:
        normal = -normal
    return normal, float(-normal @ centre)
