"""The method plug-in seam: what a relative-pose method is given and what it returns.

A method sees one image, the visible masks of the N instances of one object and the anchor
index; it returns, for every other instance j, the relative pose T_aj (4x4, metres) that maps
the anchor's points onto instance j's points in the camera frame (X_j = T_aj X_a). Methods
may return a :class:`MethodOutput` or a mapping with the same keys (so that plug-ins such as
``prose`` need not import binsim).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Protocol

import numpy as np

from binsim.eval.geometry import is_rigid
from binsim.eval.params import ROTATION_ATOL


@dataclass(frozen=True, eq=False)
class MethodInput:
    """One multi-instance problem.

    Attributes
    ----------
    image : (H, W, 3) uint8 rgb or (H, W) uint8 gray
    depth_m : (H, W) float32, metres, 0 = missing
    K : (3, 3) float64
    masks : (N, H, W) bool
        Visible mask of each instance of the object.
    anchor : int
        Index (into ``masks``) of the reference instance.
    gt_poses : (N, 4, 4) float64 or None
        Ground-truth model-to-camera poses. Only sanity methods (``oracle``) read them;
        a real method must not.
    """

    image: np.ndarray
    depth_m: np.ndarray
    K: np.ndarray
    masks: np.ndarray
    anchor: int
    gt_poses: np.ndarray | None = None


@dataclass(frozen=True)
class MethodOutput:
    """Relative poses from the anchor.

    Attributes
    ----------
    poses : mapping instance index -> (4, 4) float64 T_aj
    confidence : mapping instance index -> float in [0, 1]
    failed : mapping instance index -> reason
    timings_s : mapping stage -> seconds
    diagnostics : Any
    """

    poses: Mapping[int, np.ndarray]
    confidence: Mapping[int, float] = field(default_factory=dict)
    failed: Mapping[int, str] = field(default_factory=dict)
    timings_s: Mapping[str, float] = field(default_factory=dict)
    diagnostics: Any = None


class Method(Protocol):
    """A relative-pose method: ``name`` and ``estimate(MethodInput) -> MethodOutput``."""

    name: str

    def estimate(self, problem: MethodInput) -> MethodOutput | Mapping[str, Any]:
        ...


def as_output(result: MethodOutput | Mapping[str, Any], *, method: str, n_instances: int, anchor: int) -> MethodOutput:
    """Validate a method's result; a malformed one raises naming the method and the field."""
    if isinstance(result, Mapping):
        unknown = set(result) - {"poses", "confidence", "failed", "timings_s", "diagnostics"}
        if unknown or "poses" not in result:
            raise ValueError(f"method {method!r} returned keys {sorted(result)}; expected 'poses' and optional "
                             "'confidence', 'failed', 'timings_s', 'diagnostics'")
        result = MethodOutput(**result)
    poses = {}
    for key, pose in result.poses.items():
        index = int(key)
        if not 0 <= index < n_instances or index == anchor:
            raise ValueError(f"method {method!r} returned a pose for instance {key!r}; expected 0..{n_instances - 1} except the anchor {anchor}")
        pose = np.asarray(pose, dtype=np.float64)
        if pose.shape != (4, 4) or not np.all(np.isfinite(pose)):
            raise ValueError(f"method {method!r}: pose of instance {index} must be a finite 4x4 matrix; got shape {pose.shape}")
        if not is_rigid(pose):
            raise ValueError(f"method {method!r}: pose of instance {index} is not a rigid transform "
                             f"(rotation block R R^T = I, det 1, last row [0, 0, 0, 1], tolerance {ROTATION_ATOL})")
        poses[index] = pose
    return MethodOutput(
        poses=poses,
        confidence={int(k): float(v) for k, v in result.confidence.items()},
        failed={int(k): str(v) for k, v in result.failed.items()},
        timings_s={str(k): float(v) for k, v in result.timings_s.items()},
        diagnostics=result.diagnostics,
    )
