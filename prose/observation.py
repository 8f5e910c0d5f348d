"""The input of PROSE: one RGB-D (or gray-D) frame, intrinsics and instance masks."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ._checks import as_intrinsics
from .limits import MAX_INSTANCES


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a


def masks_from_input(masks, shape: tuple[int, int]) -> np.ndarray:
    """Normalise instance masks to an (N, H, W) bool stack.

    Parameters
    ----------
    masks : (H, W) integer array, (N, H, W) bool array, or sequence of (H, W) bool arrays
        An id map (0 = background, k = instance k, 1-based; N = the largest id) or one
        boolean mask per instance. Instance index i (0-based) is id i + 1 or the i-th mask.
    shape : (H, W)
        Expected image shape.

    Returns
    -------
    (N, H, W) bool
    """
    if isinstance(masks, np.ndarray) and masks.ndim == 2:
        if not np.issubdtype(masks.dtype, np.integer):
            raise ValueError(f"masks as an id map must have an integer dtype (int32); got {masks.dtype}")
        if masks.shape != shape:
            raise ValueError(f"masks must have the depth's shape {shape}; got {masks.shape}")
        if masks.size and masks.min() < 0:
            raise ValueError(f"masks id map must be >= 0 (0 = background); got minimum {int(masks.min())}")
        n = int(masks.max()) if masks.size else 0
        return masks[None] == np.arange(1, n + 1)[:, None, None]
    if isinstance(masks, np.ndarray) and masks.ndim != 3:
        raise ValueError(f"masks must be an (H, W) id map or a list of (H, W) bool masks; got shape {masks.shape}")
    out = []
    for i, m in enumerate(masks):
        m = np.asarray(m)
        if m.dtype != bool:
            raise ValueError(f"masks[{i}] must be a bool array; got dtype {m.dtype}")
        if m.shape != shape:
            raise ValueError(f"masks[{i}] must have the depth's shape {shape}; got {m.shape}")
        out.append(m)
    return np.stack(out) if out else np.zeros((0, *shape), dtype=bool)


@dataclass(frozen=True)
class Observation:
    """One frame with N >= 2 instances of the same object. Validated on construction.

    Attributes
    ----------
    image : (H, W, 3) or (H, W) uint8
        RGB or gray image.
    depth : (H, W) float32
        Depth in metres along the optical axis; 0 = missing. NaN/inf are rejected.
    K : (3, 3) float64
        Camera matrix (OpenCV axes: x right, y down, z forward).
    masks : (N, H, W) bool
        Visible instance masks, 2 <= N <= :data:`prose.limits.MAX_INSTANCES` (200). Accepts an (H, W) int id map (0 = background, k = instance
        k, 1-based) or a list of (H, W) bool masks; stored as a stack. Instance ids used
        everywhere in prose are 0-based indices into this stack (id-map value - 1).
    anchor : int or None
        0-based index of the anchor instance; None = the one with the most mask pixels.
    """

    image: np.ndarray
    depth: np.ndarray
    K: np.ndarray
    masks: np.ndarray
    anchor: int | None = None

    def __post_init__(self):
        depth = np.asarray(self.depth)
        if depth.ndim != 2:
            raise ValueError(f"depth must be a 2-D array (H, W) in metres; got shape {depth.shape}")
        if not np.issubdtype(depth.dtype, np.floating):
            raise ValueError(f"depth must be float32 metres (0 = missing); got dtype {depth.dtype}")
        bad_nan, bad_inf = int(np.isnan(depth).sum()), int(np.isinf(depth).sum())
        if bad_nan or bad_inf:
            raise ValueError(
                f"depth must be finite, 0 marking missing values; got {bad_nan} NaN and {bad_inf} inf values "
                "(replace them with 0)"
            )
        if depth.size and depth.min() < 0:
            raise ValueError(f"depth must be >= 0 metres; got minimum {float(depth.min())}")
        image = np.asarray(self.image)
        if image.dtype != np.uint8:
            raise ValueError(f"image must be uint8; got dtype {image.dtype}")
        if not (image.ndim == 2 or (image.ndim == 3 and image.shape[2] == 3)):
            raise ValueError(f"image must be (H, W, 3) RGB or (H, W) gray; got shape {image.shape}")
        if image.shape[:2] != depth.shape:
            raise ValueError(f"image and depth must have the same H, W; got {image.shape[:2]} and {depth.shape}")
        masks = masks_from_input(self.masks, depth.shape)
        if not 2 <= masks.shape[0] <= MAX_INSTANCES:
            raise ValueError(f"masks must describe between 2 and {MAX_INSTANCES} instances "
                             f"(prose.limits.MAX_INSTANCES); got {masks.shape[0]}")
        if self.anchor is not None and (
            not isinstance(self.anchor, (int, np.integer)) or not 0 <= self.anchor < masks.shape[0]
        ):
            raise ValueError(f"anchor must be an instance index in [0, {masks.shape[0] - 1}]; got {self.anchor!r}")
        object.__setattr__(self, "image", _readonly(image))
        object.__setattr__(self, "depth", _readonly(depth.astype(np.float32)))
        object.__setattr__(self, "K", _readonly(as_intrinsics(self.K)))
        object.__setattr__(self, "masks", _readonly(masks))
        object.__setattr__(self, "anchor", None if self.anchor is None else int(self.anchor))

    @property
    def n_instances(self) -> int:
        """N, the number of instances."""
        return self.masks.shape[0]

    def visible_pixels(self) -> np.ndarray:
        """Mask pixel count per instance, (N,) int64."""
        return self.masks.reshape(self.n_instances, -1).sum(axis=1)


def choose_anchor(visible: np.ndarray, candidates: Sequence[int]) -> int:
    """The candidate with the most visible pixels (ties: lowest index)."""
    return max(candidates, key=lambda i: (visible[i], -i))
