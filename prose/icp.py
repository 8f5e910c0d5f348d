"""ICP: a chosen pose refined on the full clouds (Open3D), and many hypotheses at once (numpy).

All poses are 4x4 float64 matrices T with ``target ≈ R source + t`` (metres).
"""

from __future__ import annotations

import numpy as np

from ._neighbours import NeighbourGrid
from .registration import kabsch_batch


def icp(
    source: np.ndarray,
    target: np.ndarray,
    T_init: np.ndarray,
    *,
    max_distance: float = 0.005,
    max_iterations: int = 30,
) -> np.ndarray:
    """Point-to-point ICP (Open3D) of the full instance clouds, starting from ``T_init``.

    Parameters
    ----------
    source, target : (n, 3), (p, 3) float64
        Instance clouds in metres.
    T_init : (4, 4) float64
        Initial pose (e.g. the RANSAC result).
    max_distance : float, optional
        Correspondence distance in metres.
    max_iterations : int, optional
        ICP iteration cap.

    Returns
    -------
    (4, 4) float64
        Refined pose.
    """
    import open3d as o3d

    reg = o3d.pipelines.registration
    result = reg.registration_icp(
        o3d.geometry.PointCloud(o3d.utility.Vector3dVector(source)),
        o3d.geometry.PointCloud(o3d.utility.Vector3dVector(target)),
        max_distance,
        T_init,
        reg.TransformationEstimationPointToPoint(False),
        reg.ICPConvergenceCriteria(max_iteration=max_iterations),
    )
    return np.asarray(result.transformation, dtype=np.float64).copy()


#: Matched pairs a hypothesis needs in an ICP step to be moved (below: kept as it is).
MIN_ICP_PAIRS = 3


def icp_batch(
    T_init: np.ndarray,
    source: np.ndarray,
    target: np.ndarray,
    *,
    max_distance: float,
    iterations: int,
    coarse_iterations: int = 0,
    coarse_points: int = 0,
) -> np.ndarray:
    """Point-to-point ICP of many hypotheses at once (numpy, the pairs found by
    :class:`~prose._neighbours.NeighbourGrid`; deterministic).

    Each step pairs every moved source point with its nearest target point, keeps the pairs
    closer than ``max_distance`` and replaces each hypothesis by the least-squares transform of
    its pairs (:func:`kabsch_batch`). A hypothesis with fewer than :data:`MIN_ICP_PAIRS` pairs
    stays where it is. A hypothesis that a step leaves bit for bit as it was would be left so
    by every later step (a step is a function of the hypothesis alone), so it is not stepped
    again.

    Parameters
    ----------
    T_init : (b, 4, 4) float64
        Hypotheses, ``target ≈ R source + t``.
    source : (n, 3) float64
        Points to move, metres.
    target : (m, 3) float64
        Points to move them onto, metres.
    max_distance : float
        Pairing distance, metres.
    iterations : int
        ICP steps (a fixed count: no early stop but for the hypotheses that no longer move).
    coarse_iterations : int, optional
        Of those steps, how many come first on ``source[:coarse_points]`` alone (for farthest-point
        samples, an even subset of the same points): each of them costs that share of a full step,
        and the last ``iterations - coarse_iterations`` steps pair every point. 0 = every step on
        every point.
    coarse_points : int, optional
        Source points of the coarse steps (>= MIN_ICP_PAIRS; all of them when larger than n).

    Returns
    -------
    (b, 4, 4) float64
        Refined hypotheses.
    """
    if not 0 <= coarse_iterations <= iterations:
        raise ValueError(f"coarse_iterations must be in [0, iterations = {iterations}]; got {coarse_iterations}")
    if coarse_iterations and coarse_points < MIN_ICP_PAIRS:
        raise ValueError(f"coarse_points must be at least {MIN_ICP_PAIRS} for coarse steps; got {coarse_points}")
    T = np.array(T_init, dtype=np.float64, copy=True)
    grid = NeighbourGrid(target, max_distance)
    for points, steps in ((source[:coarse_points], coarse_iterations), (source, iterations - coarse_iterations)):
        moving = np.arange(len(T))  # a hypothesis at rest on the subset may move again on every point
        for _ in range(steps):
            if not moving.size:
                break
            before = T[moving]
            T[moving] = _icp_step(before, points, grid)
            moving = moving[np.any(T[moving] != before, axis=(1, 2))]
    return T


def _icp_step(T: np.ndarray, source: np.ndarray, grid: NeighbourGrid) -> np.ndarray:
    """One step of :func:`icp_batch`: hypotheses (b, 4, 4) -> stepped hypotheses (b, 4, 4) (a new array),
    the source points (n, 3) paired with the points of ``grid`` (metres)."""
    T = T.copy()
    b, n = len(T), len(source)
    moved = np.matmul(source, T[:, :3, :3].transpose(0, 2, 1)) + T[:, None, :3, 3]
    nearest = grid.nearest(moved.reshape(-1, 3)).reshape(b, n)
    paired = nearest >= 0
    movable = paired.sum(axis=1) >= MIN_ICP_PAIRS
    if movable.any():
        weights = paired[movable].astype(np.float64)
        matched = grid.points[np.where(paired, nearest, 0)[movable]]
        R, t = kabsch_batch(np.broadcast_to(source, (b, n, 3))[movable], matched, weights)
        T[movable, :3, :3], T[movable, :3, 3] = R, t
    return T
