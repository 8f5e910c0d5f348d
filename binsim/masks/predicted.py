"""The predicted instance masks of one image, the type every mask source returns."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from binsim.eval._checks import read_only


@dataclass(frozen=True, eq=False)
class PredictedMasks:
    """Instance masks of one image from a mask source (noise model, segmenter, a user's model).

    Attributes
    ----------
    masks : (P, H, W) bool, read-only
        One mask per predicted instance; masks may overlap.
    obj_ids : tuple of (int or None), length P
        The object each instance is predicted to show; None for a class-agnostic source.
    scores : (P,) float64 in [0, 1], read-only
        Confidence of each instance (ranks the predictions for AP).
    """

    masks: np.ndarray
    obj_ids: tuple
    scores: np.ndarray

    def __post_init__(self):
        masks = np.asarray(self.masks, dtype=bool)
        if masks.ndim != 3:
            raise ValueError(f"`masks` must be (P, H, W) bool; got shape {masks.shape}")
        scores = np.asarray(self.scores, dtype=np.float64).reshape(-1)
        obj_ids = tuple(None if o is None else int(o) for o in self.obj_ids)
        if len(obj_ids) != len(masks) or len(scores) != len(masks):
            raise ValueError(f"`obj_ids` ({len(obj_ids)}) and `scores` ({len(scores)}) must have one entry per mask "
                             f"({len(masks)})")
        if not np.all((scores >= 0.0) & (scores <= 1.0)):
            raise ValueError(f"`scores` must lie in [0, 1]; got {scores.min()}..{scores.max()}")
        object.__setattr__(self, "masks", read_only(masks))
        object.__setattr__(self, "obj_ids", obj_ids)
        object.__setattr__(self, "scores", read_only(scores))

    @classmethod
    def empty(cls, shape: tuple[int, int]) -> "PredictedMasks":
        """No instance in an image of ``shape`` (H, W)."""
        return cls(np.zeros((0, *shape), dtype=bool), (), np.zeros(0))

    def __len__(self) -> int:
        return len(self.masks)

    def for_object(self, obj_id: int) -> np.ndarray:
        """(Q,) int64 indices of the instances a problem of ``obj_id`` receives: those predicted
        as ``obj_id`` and the class-agnostic ones (obj_id None)."""
        return np.array([k for k, o in enumerate(self.obj_ids) if o is None or o == obj_id], dtype=np.int64)
