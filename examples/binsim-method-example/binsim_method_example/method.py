"""``centred-nn``: a deliberately simple relative-pose method, written as a binsim plug-in.

For each instance it lifts the visible mask to camera-frame points and keeps ``n_samples`` of
them; for each other instance j it matches the anchor's samples to j's after centring both
clouds (stage ``nearest``), keeps the mutual nearest neighbours (stage ``mutual``) and fits the
rigid transform of those pairs (Kabsch). It declares the stages it matched through
``MethodOutput.samples`` / ``matches``, so binsim scores their correspondence precision and
draws them. It is a template, not a good method: centring ignores occlusion and the matching
ignores appearance.
"""

from __future__ import annotations

import time

import numpy as np

from binsim.methods.base import MethodInput, MethodOutput


def lift(depth_m: np.ndarray, K: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Camera-frame points of the mask's pixels with depth.

    Parameters
    ----------
    depth_m : (H, W) float32, metres, 0 = missing
    K : (3, 3) float64
    mask : (H, W) bool

    Returns
    -------
    (P, 3) float64, metres, OpenCV camera axes (x right, y down, z forward)
    """
    v, u = np.nonzero(mask & (depth_m > 0))
    z = depth_m[v, u].astype(np.float64)
    return np.column_stack([(u - K[0, 2]) * z / K[0, 0], (v - K[1, 2]) * z / K[1, 1], z])


def subsample(points: np.ndarray, n: int) -> np.ndarray:
    """At most ``n`` rows of ``points`` (P, 3), evenly spaced in pixel order (deterministic)."""
    if len(points) <= n:
        return points
    return points[np.linspace(0, len(points) - 1, n).round().astype(int)]


def nearest(source: np.ndarray, target: np.ndarray) -> np.ndarray:
    """(len(source),) int64: index of each source point's nearest target point (both (P, 3))."""
    distances = ((source[:, None, :] - target[None, :, :]) ** 2).sum(axis=2)
    return distances.argmin(axis=1)


def kabsch(source: np.ndarray, target: np.ndarray) -> np.ndarray:
    """(4, 4) rigid transform T minimising sum ||T source_k - target_k||^2 over (M, 3) pairs, M >= 3."""
    cs, ct = source.mean(axis=0), target.mean(axis=0)
    u, _, vt = np.linalg.svd((source - cs).T @ (target - ct))
    d = np.sign(np.linalg.det(vt.T @ u.T))
    rotation = vt.T @ np.diag([1.0, 1.0, d]) @ u.T
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = rotation, ct - rotation @ cs
    return pose


class CentredNearestNeighbours:
    """The ``centred-nn`` method (see the module docstring); ``n_samples`` points per instance."""

    name = "centred-nn"

    def __init__(self, n_samples: int):
        self.n_samples = n_samples

    def estimate(self, problem: MethodInput) -> MethodOutput:
        started = time.perf_counter()
        samples = {i: subsample(lift(problem.depth_m, problem.K, mask), self.n_samples)
                   for i, mask in enumerate(problem.masks)}
        lifted = time.perf_counter()
        anchor = samples[problem.anchor]
        poses, confidence, failed, matches = {}, {}, {}, {}
        for j, points in samples.items():
            if j == problem.anchor:
                continue
            if len(anchor) < 3 or len(points) < 3:
                failed[j] = f"fewer than 3 points with depth (anchor {len(anchor)}, instance {len(points)})"
                continue
            forward = nearest(anchor - anchor.mean(axis=0), points - points.mean(axis=0))
            backward = nearest(points - points.mean(axis=0), anchor - anchor.mean(axis=0))
            pairs = np.column_stack([np.arange(len(anchor)), forward])
            mutual = pairs[backward[forward] == pairs[:, 0]]
            matches[j] = {"nearest": pairs, "mutual": mutual}
            if len(mutual) < 3:
                failed[j] = f"{len(mutual)} mutual matches; 3 needed"
                continue
            poses[j] = kabsch(anchor[mutual[:, 0]], points[mutual[:, 1]])
            confidence[j] = len(mutual) / len(anchor)
        return MethodOutput(poses=poses, confidence=confidence, failed=failed, samples=samples, matches=matches,
                            timings_s={"lift": lifted - started, "match": time.perf_counter() - lifted})


def make_method(*, n_samples: int = 200) -> CentredNearestNeighbours:
    """The entry point's factory; binsim reads its keyword options (``n_samples``) from this signature."""
    if not isinstance(n_samples, int) or n_samples < 3:
        raise ValueError(f"centred-nn: n_samples must be an integer >= 3; got {n_samples!r}")
    return CentredNearestNeighbours(n_samples)
