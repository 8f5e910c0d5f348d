"""The problems of an image: its observation and PRENCH entries (anchor, pairs, difficulty).

Also annotates a whole (real) BOP dataset, ``binsim prench``.
"""

from __future__ import annotations

from pathlib import Path

from assets_procedural.export import json_bytes
from binsim.atomic import write_bytes_atomic
from binsim.bop.models import DatasetModels
from binsim.bop.prench_entries import annotate_image
from binsim.bop.reader import BopScene, Observation, load_json, scene_ids
from binsim.eval.params import PRENCH_DIFFICULTIES


def image_problems(
    scene: BopScene, im_id: int, *, models: DatasetModels, recompute: bool = False
) -> tuple[Observation, list[dict]]:
    """The observation of an image and its PRENCH entries (from prench.json unless ``recompute``).

    Computed entries use the image's own depth (measured, for real data), the exact id-buffer
    visible fractions where the dataset has them (:attr:`Observation.visib_fract_exact`), and
    treat every GT instance as a target.
    """
    obs = scene.observation(im_id)
    prench_path = scene.folder / "prench.json"
    if prench_path.exists() and not recompute:
        entries = load_json(prench_path).get(str(im_id), [])
    else:
        sampled = {int(o): models[int(o)].samples for o in set(obs.obj_ids.tolist())}
        entries = annotate_image(obs.obj_ids, obs.poses, obs.K, obs.masks_visib, obs.depth_m, obs.visib_fract_exact, sampled)
    return obs, entries


def annotate_dataset(dataset: Path, split: str = "test", *, sensor: str | None = None) -> dict[str, int]:
    """Write ``prench.json`` into every scene of a BOP dataset from its own (measured) depth.

    Every GT instance counts as a target. Returns the number of pairs per difficulty bin.
    """
    models = DatasetModels(Path(dataset))
    counts = dict.fromkeys(PRENCH_DIFFICULTIES, 0)
    for scene_id in scene_ids(Path(dataset), split):
        scene = BopScene(Path(dataset), split, scene_id, sensor=sensor)
        out = {}
        for im_id in scene.image_ids():
            _, entries = image_problems(scene, im_id, models=models, recompute=True)
            out[str(im_id)] = entries
            for entry in entries:
                for pair in entry["pairs"]:
                    counts[pair["difficulty"]] += 1
        write_bytes_atomic(scene.folder / "prench.json", json_bytes(out))
    return counts
