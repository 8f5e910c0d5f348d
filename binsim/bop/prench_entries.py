"""PRENCH metadata of BOP images: the anchor per (image, object) and each pair's difficulty.

Works the same on binsim datasets (with the ideal depth) and on real BOP datasets (with the
measured depth). The annotation itself (``binsim.eval.prench``) is a pure function; this
module gathers its inputs from observations and shapes ``prench.json``::

    {"<im_id>": [{"obj_id": 1, "gt_ids": [0, 1, 2], "anchor": 1,
                  "pairs": [{"gt_id": 0, "overlap": 0.41, "difficulty": "medium"}, ...]}]}

Instances of an object that are not targets (distractors) are left out; an object with a
single instance in an image has no pairs and is left out too.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from binsim.eval.prench import annotate, sample_surface

#: Surface samples per model used to measure overlaps.
SURFACE_SAMPLES = 3000


@dataclass(frozen=True, eq=False)
class ModelSamples:
    """Surface samples (n, 3) metres and diameter (m) of one model."""

    samples_m: np.ndarray
    diameter_m: float


def model_samples(vertices_m: np.ndarray, faces: np.ndarray, diameter_m: float, *, obj_id: int) -> ModelSamples:
    """Samples drawn with a generator seeded by the obj_id, so every tool gets the same ones."""
    rng = np.random.default_rng(obj_id)
    return ModelSamples(sample_surface(vertices_m, faces, SURFACE_SAMPLES, rng=rng), float(diameter_m))


def annotate_image(
    obj_ids: Sequence[int],
    poses: np.ndarray,
    K: np.ndarray,
    visible_masks: np.ndarray,
    depth_m: np.ndarray,
    visib_fract: Sequence[float],
    models: Mapping[int, ModelSamples],
    *,
    target: Sequence[bool] | None = None,
) -> list[dict]:
    """PRENCH entries of one image, one per object with at least two (target) instances.

    Parameters
    ----------
    obj_ids : (N,) ints, gt order
    poses : (N, 4, 4) model-to-camera, metres
    K : (3, 3)
    visible_masks : (N, H, W) bool
    depth_m : (H, W) float32, metres
    visib_fract : (N,) floats
    models : obj_id -> ModelSamples
    target : (N,) bools, optional
        Which instances are targets (default: all).
    """
    obj_ids = np.asarray(obj_ids)
    target = np.ones(len(obj_ids), bool) if target is None else np.asarray(target, bool)
    entries = []
    for obj_id in sorted(set(obj_ids[target].tolist())):
        gt_ids = np.flatnonzero((obj_ids == obj_id) & target)
        if len(gt_ids) < 2:
            continue
        model = models[int(obj_id)]
        result = annotate(
            model.samples_m, np.asarray(poses)[gt_ids], K, np.asarray(visible_masks)[gt_ids], depth_m,
            np.asarray(visib_fract, float)[gt_ids], diameter_m=model.diameter_m,
        )
        pairs = [
            {"gt_id": int(gt), "overlap": float(result.overlaps[k]), "difficulty": result.difficulty[k]}
            for k, gt in enumerate(gt_ids)
            if k != result.anchor
        ]
        entries.append({
            "obj_id": int(obj_id),
            "gt_ids": [int(g) for g in gt_ids],
            "anchor": int(gt_ids[result.anchor]),
            "pairs": pairs,
        })
    return entries
