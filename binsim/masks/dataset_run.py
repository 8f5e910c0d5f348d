"""A mask source over a whole BOP dataset: predicted masks for every image, the folder, the report.

``binsim segment`` runs either source, image by image, each image with its own generator
``numpy.random.default_rng([seed, scene_id, im_id])`` (so a scene's masks do not depend on
which other scenes are run):

- ``noise``: :func:`binsim.masks.noise.noisy_masks` of the GT visible masks;
- ``segmenter``: :func:`binsim.masks.segmenter.segment` of the image and its depth;
- ``onnx``: a user's model by path (:class:`binsim.masks.onnx_segmenter.OnnxSegmenter`).

Quality is measured against every non-empty GT visible mask (:class:`binsim.masks.quality.MaskQuality`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Iterable

import numpy as np

from binsim.bop.reader import BopScene, Observation, scene_ids
from binsim.masks import files
from binsim.masks.noise import MaskNoise, noisy_masks
from binsim.masks.onnx_segmenter import OnnxSegmenter
from binsim.masks.predicted import PredictedMasks
from binsim.masks.quality import MaskQuality
from binsim.masks.segmenter import SegmenterSettings, segment

#: What a mask source computes from one image and its generator.
MaskSource = Callable[[Observation, np.random.Generator], PredictedMasks]


def noise_source(noise: MaskNoise) -> MaskSource:
    """The noise model as a mask source."""
    return lambda obs, rng: noisy_masks(obs.masks_visib, obs.visib_fract, obs.obj_ids, noise, rng=rng)


def segmenter_source(settings: SegmenterSettings) -> MaskSource:
    """The segmenter as a mask source."""
    return lambda obs, rng: segment(obs.image, obs.depth_m, obs.K, settings, rng=rng)


def onnx_source(model: OnnxSegmenter) -> MaskSource:
    """A user's ONNX segmentation model as a mask source (its generator is not used)."""
    return lambda obs, rng: model.segment(obs.image)


def write_masks(
    dataset: Path, out: Path, source: MaskSource, *, name: str, settings: dict[str, Any], seed: int = 0,
    split: str = "test", sensor: str | None = None, scenes: Iterable[int] | None = None,
    progress: Callable[[int], Any] | None = None,
) -> MaskQuality:
    """Write the predicted masks of ``source`` for (some) scenes of ``dataset`` into ``out``.

    ``name`` and ``settings`` are recorded in ``mask_source.json`` with ``seed``; ``progress``
    is called with 1 per scene. Returns the quality pooled over the images written.
    """
    out = files.check_mask_folder(out, dataset)
    quality = MaskQuality()
    for scene_id in sorted(scenes) if scenes is not None else scene_ids(Path(dataset), split):
        scene = BopScene(Path(dataset), split, scene_id, sensor=sensor)
        predictions = {}
        for im_id in scene.image_ids():
            obs = scene.observation(im_id)
            pred = source(obs, np.random.default_rng([seed, scene_id, im_id]))
            quality.add(pred.masks, pred.scores, obs.masks_visib)
            predictions[im_id] = pred
        files.write_scene(out, split, scene_id, predictions)
        if progress:
            progress(1)
    files.write_source(out, source=name, settings={**settings, "seed": seed}, dataset=dataset, split=split,
                       quality=quality.as_dict())
    return quality
