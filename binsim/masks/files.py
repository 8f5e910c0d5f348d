"""The folder of one mask source: predicted masks in BOP's scene layout, beside (not in) the dataset.

::

    DIR/mask_source.json                       {"source": "noise" | "segmenter", "settings": {...},
                                                "dataset": NAME, "split": SPLIT}
    DIR/mask_quality.json                      the report against the GT (binsim.masks.quality)
    DIR/SPLIT/SCENE_ID/mask_pred.json          {"IM_ID": [{"pred_id": 0, "obj_id": 1 | null, "score": 1.0}, ...]}
    DIR/SPLIT/SCENE_ID/mask_pred/IM_ID_PRED_ID.png    0/255, as BOP's mask_visib/

``obj_id`` null marks a class-agnostic prediction. Each scene folder is staged and renamed into
place whole (:func:`binsim.io.atomic.staged_folder`); the JSON files are written atomically.
A dataset's own ``mask_visib/`` is never written: ``DIR`` must not be the dataset.
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path
from typing import Any, Mapping

import cv2
import numpy as np

from assets_procedural.export import json_bytes
from binsim.bop.images import encode_png
from binsim.bop.layout import mask_name, scene_dir
from binsim.bop.reader import BopFormatError, load_image_table, load_json
from binsim.io.atomic import staged_folder, write_bytes_atomic
from binsim.io.messages import shorten
from binsim.masks.predicted import PredictedMasks

SOURCE_FILE = "mask_source.json"
QUALITY_FILE = "mask_quality.json"
TABLE_FILE = "mask_pred.json"
MASK_FOLDER = "mask_pred"


def check_mask_folder(out: Path, dataset: Path) -> Path:
    """``out`` as a mask folder of ``dataset``: refused when it is the dataset itself."""
    if Path(out).resolve() == Path(dataset).resolve():
        raise IsADirectoryError(f"--out {out} is the dataset; predicted masks go to a folder of their own")
    return Path(out)


def write_scene(root: Path, split: str, scene_id: int, images: Mapping[int, PredictedMasks]) -> None:
    """Write the predicted masks of one scene (image id -> predictions), replacing the old ones whole."""
    final = scene_dir(root, split, scene_id)
    with staged_folder(final) as staging:
        folder = staging / MASK_FOLDER
        folder.mkdir()
        table = {}
        for im_id, pred in sorted(images.items()):
            table[str(im_id)] = [{"pred_id": k, "obj_id": pred.obj_ids[k], "score": float(pred.scores[k])}
                                 for k in range(len(pred))]
            for k, mask in enumerate(pred.masks):
                (folder / mask_name(im_id, k)).write_bytes(encode_png(mask.astype(np.uint8) * 255))
        (staging / TABLE_FILE).write_bytes(json_bytes(table))


def write_source(root: Path, *, source: str, settings: Mapping[str, Any], dataset: Path, split: str,
                 quality: Mapping[str, Any]) -> None:
    """Write ``mask_source.json`` and ``mask_quality.json`` (last, once every scene is written)."""
    write_bytes_atomic(Path(root) / QUALITY_FILE, json_bytes(dict(quality)))
    write_bytes_atomic(Path(root) / SOURCE_FILE, json_bytes(
        {"source": source, "settings": dict(settings), "dataset": Path(dataset).resolve().name, "split": split}))


class MaskFolder:
    """A mask folder opened for reading; ``mask_source.json`` must be there (a finished write)."""

    def __init__(self, root: Path):
        self.root = Path(root)
        info = load_json(self.root / SOURCE_FILE)
        if not isinstance(info, dict) or not isinstance(info.get("source"), str):
            raise BopFormatError(f"{self.root / SOURCE_FILE}: field 'source' must be a string; got {shorten(info)}")
        self.info = info
        self._tables: dict[tuple[str, int], dict] = {}

    def identity(self) -> dict[str, Any]:
        """What an evaluation run records of the folder: ``mask_source.json`` and the sha256 of
        every scene's ``mask_pred.json`` (in path order)."""
        digest = hashlib.sha256()
        for path in sorted(self.root.glob(f"*/*/{TABLE_FILE}")):
            digest.update(str(path.relative_to(self.root)).encode() + b"\0" + path.read_bytes() + b"\0")
        return {"source": self.info, "tables_sha256": digest.hexdigest()}

    def image(self, split: str, scene_id: int, im_id: int, shape: tuple[int, int]) -> PredictedMasks:
        """The predicted masks of one image of size ``shape`` (H, W); none when the table lists none."""
        folder = scene_dir(self.root, split, scene_id)
        key = (split, scene_id)
        if key not in self._tables:
            self._tables[key] = load_image_table(folder / TABLE_FILE)
        source = f"{folder / TABLE_FILE} image {im_id}"
        entries = self._tables[key].get(str(im_id), [])
        if not isinstance(entries, list):
            raise BopFormatError(f"{source}: must be a list of predicted instances; got {shorten(entries)}")
        masks, obj_ids, scores = [], [], []
        for k, entry in enumerate(entries):
            where = f"{source} entry {k}"
            if not isinstance(entry, dict) or entry.get("pred_id") != k:
                raise BopFormatError(f"{where}: must be a mapping with pred_id {k}; got {shorten(entry)}")
            obj_id, score = entry.get("obj_id"), entry.get("score", 1.0)
            if obj_id is not None and (isinstance(obj_id, bool) or not isinstance(obj_id, int)):
                raise BopFormatError(f"{where}: field 'obj_id' must be an integer or null; got {shorten(obj_id)}")
            if (isinstance(score, bool) or not isinstance(score, (int, float)) or not math.isfinite(score)
                    or not 0.0 <= score <= 1.0):
                raise BopFormatError(f"{where}: field 'score' must be a number in [0, 1]; got {shorten(score)}")
            masks.append(_read_mask(folder / MASK_FOLDER / mask_name(im_id, k), shape))
            obj_ids.append(obj_id)
            scores.append(float(score))
        if not masks:
            return PredictedMasks.empty(shape)
        return PredictedMasks(np.stack(masks), tuple(obj_ids), np.array(scores))


def _read_mask(path: Path, shape: tuple[int, int]) -> np.ndarray:
    mask = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    if mask is None:
        raise BopFormatError(f"cannot read predicted mask {path}")
    if mask.shape != tuple(shape):
        raise BopFormatError(f"{path}: mask size {mask.shape} differs from image size {tuple(shape)}")
    return mask > 127
