"""``binsim score``: score a BOP19 results CSV (absolute poses) like bop_toolkit's eval_bop19_pose.py.

Same error definitions (``binsim.eval``), thresholds and pooling: for every target of
``test_targets_bop19.json`` the ``inst_count`` most visible GT instances are valid, the
``inst_count`` best-scored estimates of that object in that image are matched greedily per
error type and threshold, and recall pools all valid GT instances of the dataset. Models come
from ``models_eval/`` when the dataset has it (as bop_toolkit), else ``models/``. Scoring reads
only depth, K, GT poses and ``scene_gt_info.json``: a split without images or masks scores.

The work is a map over scenes (``workers`` processes); within an image each estimate and each GT
pose is rendered once for VSD (:mod:`binsim.eval.image_errors`).
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from binsim.bop.layout import MODELS_EVAL_FOLDER, MODELS_FOLDER, suffixed
from binsim.bop.models import DatasetModels
from binsim.bop.reader import BopFormatError, BopScene, load_json
from binsim.bop.results_csv import Estimate, duplicate_warnings, filename_warning
from binsim.eval.image_errors import image_error_matrices
from binsim.eval.matching import match_correct, valid_gt_mask
from binsim.eval.params import (
    DATASETS_WITHOUT_VSD,
    MSPD_THRESHOLDS_PX,
    MSSD_THRESHOLDS,
    VSD_DELTA_M,
    VSD_DELTA_M_BY_DATASET,
    VSD_TAUS,
    VSD_THRESHOLDS,
)
from binsim.io.messages import shorten
from binsim.scaleout.executors import make_executor

#: Warnings of one kind listed one by one before they are summarised.
WARNINGS_LISTED = 5


@dataclass(frozen=True)
class ScoreOptions:
    """How one scene is scored: split, file-name sensor suffix, VSD on/off and its delta, model folder."""

    split: str = "test"
    sensor: str | None = None
    vsd: bool = True
    delta_m: float = VSD_DELTA_M
    models_folder: str = MODELS_FOLDER


def default_models_folder(dataset: Path) -> str:
    """``models_eval`` when the dataset has it (bop_toolkit scores with it), else ``models``."""
    return MODELS_EVAL_FOLDER if (Path(dataset) / MODELS_EVAL_FOLDER / "models_info.json").exists() else MODELS_FOLDER


@lru_cache(maxsize=2)
def _models(dataset: str, folder: str) -> DatasetModels:
    """One lazy model cache per process (a worker scores many scenes of one dataset)."""
    return DatasetModels(Path(dataset), models_folder=folder)


def _target_ids(target: Any, index: int, path: Path) -> tuple[int, int, int, int]:
    """(scene_id, im_id, obj_id, inst_count) of entry ``index`` of a targets file: integers >= 0."""
    if not isinstance(target, dict):
        raise BopFormatError(f"{path} entry {index}: expected a mapping with scene_id, im_id, obj_id, inst_count; "
                             f"got {shorten(target)}")
    out = []
    for key in ("scene_id", "im_id", "obj_id", "inst_count"):
        if key not in target:
            raise BopFormatError(f"{path} entry {index}: missing field {key!r}")
        value = target[key]
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise BopFormatError(f"{path} entry {index}, field {key!r}: expected an integer >= 0; got {shorten(value)}")
        out.append(value)
    return tuple(out)


def score_scene(
    dataset: str, scene_id: int, targets: list[tuple[int, int, int]], estimates: list[Estimate], options: ScoreOptions
) -> list[dict[str, Any]]:
    """Correctness of the valid GT instances of each target (im_id, obj_id, inst_count) of one scene.

    Returns one dict per target: ``correct`` maps "mssd", "mspd" to (n_valid, 10) bool and
    "vsd" to (n_valid, n_taus, 10) bool (when VSD is on); ``per_target`` lists the best
    MSSD / MSPD of each valid GT instance.
    """
    models = _models(dataset, options.models_folder)
    scene = BopScene(Path(dataset), options.split, scene_id, sensor=options.sensor)
    by_target = defaultdict(list)
    for est in estimates:
        by_target[(est.im_id, est.obj_id)].append(est)
    out, truths = [], {}
    for im_id, obj_id, inst_count in targets:
        if im_id not in truths:  # an image may hold targets of several objects
            truths[im_id] = scene.ground_truth(im_id)
        truth = truths[im_id]
        if not truth.gt_info:
            raise BopFormatError(f"{scene.folder / suffixed('scene_gt_info', options.sensor)}.json: needed to score "
                                 f"(visib_fract of image {im_id}); missing or without that image")
        gt_ids = [g for g, o in enumerate(truth.obj_ids) if o == obj_id]
        valid = valid_gt_mask(truth.visib_fract[gt_ids], inst_count)
        chosen = sorted(by_target.get((im_id, obj_id), []), key=lambda e: -e.score)[:inst_count]
        model = models[obj_id]
        vsd_inputs = {"depth_test_m": truth.depth_m, "renderer": model.renderer, "delta_m": options.delta_m}
        matrices = image_error_matrices(
            [e.pose for e in chosen], truth.poses[gt_ids], model.eval_model, truth.K,
            width_px=truth.depth_m.shape[1], **(vsd_inputs if options.vsd else {}),
        )
        scores = np.array([e.score for e in chosen])
        kw = {"gt_valid": valid, "max_estimates": inst_count}
        correct = {
            "mssd": match_correct(matrices["mssd"], scores, MSSD_THRESHOLDS, **kw)[valid],
            "mspd": match_correct(matrices["mspd"], scores, MSPD_THRESHOLDS_PX, **kw)[valid],
        }
        if options.vsd:
            per_tau = [match_correct(matrices["vsd"][..., t], scores, VSD_THRESHOLDS, **kw)[valid] for t in range(len(VSD_TAUS))]
            correct["vsd"] = np.stack(per_tau, axis=1)
        per_target = [
            {
                "scene_id": scene_id, "im_id": im_id, "obj_id": obj_id, "gt_id": gt_id,
                "best_mssd_rel": float(matrices["mssd"][:, g].min()) if chosen else None,
                "best_mspd_px_640": float(matrices["mspd"][:, g].min()) if chosen else None,
            }
            for g, gt_id in enumerate(gt_ids) if valid[g]
        ]
        out.append({"correct": correct, "per_target": per_target})
    return out


def _summarised(lines: list[str], what: str) -> list[str]:
    if len(lines) <= WARNINGS_LISTED:
        return lines
    return lines[:WARNINGS_LISTED] + [f"... and {len(lines) - WARNINGS_LISTED} more {what}"]


def estimate_warnings(estimates: Iterable[Estimate], targets: set, models: DatasetModels, source: Path) -> list[str]:
    """What bop_toolkit scores silently that a user should hear of: estimates of images or
    objects that are not targets (ignored, as bop_toolkit ignores them), of objects the dataset
    lacks, and duplicated rows (scored twice, as bop_toolkit does)."""
    estimates = list(estimates)
    unknown_obj = [f"{source} line {e.line}: obj_id {e.obj_id} is not in {models.info_path}; ignored"
                   for e in estimates if e.obj_id not in models]
    not_target = [f"{source} line {e.line}: scene {e.scene_id} image {e.im_id} obj_id {e.obj_id} is not a target "
                  f"of the dataset; ignored" for e in estimates
                  if e.obj_id in models and (e.scene_id, e.im_id, e.obj_id) not in targets]
    return (_summarised(unknown_obj, "estimates of unknown objects")
            + _summarised(not_target, "estimates that are not targets")
            + _summarised(duplicate_warnings(estimates, source), "duplicated estimates"))


def score_results(
    dataset: Path, split: str, results: list[Estimate], *, targets_path: Path | None = None,
    sensor: str | None = None, vsd: bool | None = None, models_folder: str | None = None, workers: int = 1,
    source: Path | None = None,
) -> dict[str, Any]:
    """AR, AR_VSD, AR_MSSD, AR_MSPD (fractions), per-target errors and warnings of a results list.

    ``vsd=None`` follows bop_toolkit's dataset table by folder name: datasets BOP scores without
    VSD (``xyzibd``, ``ipd``, ...) get AR = (AR_MSSD + AR_MSPD) / 2, the others all three; the VSD
    visibility tolerance delta is the dataset's (5 mm for ``itodd``, else 15 mm).
    ``models_folder`` defaults to :func:`default_models_folder`. ``source`` names the CSV in warnings.
    """
    dataset = Path(dataset)
    name = dataset.name.lower()
    folder = models_folder or default_models_folder(dataset)
    if not (dataset / folder).is_dir():
        raise BopFormatError(f"no models folder {dataset / folder} (--models names a folder of the dataset)")
    options = ScoreOptions(
        split=split, sensor=sensor, vsd=name not in DATASETS_WITHOUT_VSD if vsd is None else bool(vsd),
        delta_m=VSD_DELTA_M_BY_DATASET.get(name, VSD_DELTA_M), models_folder=folder,
    )
    targets_file = Path(targets_path or dataset / "test_targets_bop19.json")
    by_scene: dict[int, list[tuple[int, int, int]]] = defaultdict(list)
    targets = load_json(targets_file)
    if not isinstance(targets, list):
        raise BopFormatError(f"{targets_file}: expected a list of targets (test_targets_bop19.json); "
                             f"got {type(targets).__name__}")
    for i, target in enumerate(targets):
        scene_id, im_id, obj_id, inst_count = _target_ids(target, i, targets_file)
        by_scene[scene_id].append((im_id, obj_id, inst_count))
    target_keys = {(s, im, o) for s, items in by_scene.items() for im, o, _ in items}
    models = _models(str(dataset), folder)
    for obj_id in sorted({o for _, _, o in target_keys}):
        models[obj_id]  # fail before any work on a target object the models lack
    estimates_by_scene = defaultdict(list)
    for est in results:
        estimates_by_scene[est.scene_id].append(est)
    pool = make_executor(workers)
    try:
        futures = [pool.submit(score_scene, str(dataset), s, by_scene[s], estimates_by_scene.get(s, []), options)
                   for s in sorted(by_scene)]
        scored = [item for future in futures for item in future.result()]
    finally:
        pool.shutdown(cancel_futures=True)
    correct = {k: [item["correct"][k] for item in scored] for k in (("mssd", "mspd", "vsd") if options.vsd else ("mssd", "mspd"))}
    ar_mssd, ar_mspd = _ar(correct["mssd"]), _ar(correct["mspd"])
    out: dict[str, Any] = {"AR_MSSD": ar_mssd, "AR_MSPD": ar_mspd, "AR_without_VSD": (ar_mssd + ar_mspd) / 2}
    if options.vsd:
        out["AR_VSD"] = _ar(correct["vsd"])
        out["AR"] = float(np.mean([out["AR_VSD"], ar_mssd, ar_mspd]))
    else:
        out["AR_VSD"] = None
        out["AR"] = out["AR_without_VSD"]
    out["n_targets"] = int(sum(len(c) for c in correct["mssd"]))
    out["vsd_evaluated"] = options.vsd
    out["models_folder"] = folder
    named = filename_warning(source, dataset.resolve().name, split) if source is not None else None
    out["warnings"] = [named] * (named is not None) + estimate_warnings(results, target_keys, models,
                                                                        source or Path("results"))
    out["per_target"] = [row for item in scored for row in item["per_target"]]
    return out


def _ar(parts: list[np.ndarray]) -> float:
    """Mean recall over thresholds (and taus) of the pooled valid GT instances; 0 without any."""
    if not parts or not sum(len(p) for p in parts):
        return 0.0
    return float(np.mean(np.concatenate(parts).mean(axis=0)))
