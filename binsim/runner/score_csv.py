"""``binsim score``: score a BOP19 results CSV (absolute poses) like bop_toolkit's eval_bop19_pose.py.

Same error definitions (``binsim.eval``), thresholds and pooling: for every target of
``test_targets_bop19.json`` the ``inst_count`` most visible GT instances are valid, the
``inst_count`` best-scored estimates of that object in that image are matched greedily per
error type and threshold, and recall pools all valid GT instances of the dataset.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from binsim.bop.models import DatasetModels
from binsim.bop.reader import BopFormatError, BopScene, load_json
from binsim.bop.results_csv import Estimate
from binsim.eval.estimate_errors import pose_errors
from binsim.eval.matching import match_correct, valid_gt_mask
from binsim.eval.params import (
    MSPD_REFERENCE_WIDTH_PX,
    MSPD_THRESHOLDS_PX,
    MSSD_THRESHOLDS,
    DATASETS_WITHOUT_VSD,
    VSD_DELTA_M,
    VSD_DELTA_M_BY_DATASET,
    VSD_TAUS,
    VSD_THRESHOLDS,
)

def _error_matrices(estimates, obs, gt_ids, model, *, vsd: bool, delta_m: float) -> dict[str, np.ndarray]:
    width = obs.depth_m.shape[1]
    shape = (len(estimates), len(gt_ids))
    out = {"mssd": np.full(shape, np.inf), "mspd": np.full(shape, np.inf)}
    if vsd:
        out["vsd"] = np.full((*shape, len(VSD_TAUS)), np.inf)
    extra = {"depth_test_m": obs.depth_m, "renderer": model.renderer, "delta_m": delta_m} if vsd else {}
    for e, est in enumerate(estimates):
        for g, gt_id in enumerate(gt_ids):
            errors = pose_errors(est.pose, obs.poses[gt_id], model.eval_model, obs.K, **extra)
            out["mssd"][e, g] = errors.mssd_m / model.diameter_m
            out["mspd"][e, g] = errors.mspd_px * MSPD_REFERENCE_WIDTH_PX / width
            if vsd:
                out["vsd"][e, g] = errors.vsd
    return out


def score_results(
    dataset: Path, split: str, results: list[Estimate], *, targets_path: Path | None = None,
    sensor: str | None = None, vsd: bool | None = None,
) -> dict[str, Any]:
    """AR, AR_VSD, AR_MSSD, AR_MSPD (fractions) and per-target errors of a results list.

    ``vsd=None`` follows bop_toolkit's dataset table by folder name: datasets BOP scores without
    VSD (``xyzibd``, ``ipd``, ...) get AR = (AR_MSSD + AR_MSPD) / 2, the others all three; the VSD
    visibility tolerance delta is the dataset's (5 mm for ``itodd``, else 15 mm).
    """
    dataset = Path(dataset)
    name = dataset.name.lower()
    if vsd is None:
        vsd = name not in DATASETS_WITHOUT_VSD
    delta_m = VSD_DELTA_M_BY_DATASET.get(name, VSD_DELTA_M)
    targets = load_json(targets_path or dataset / "test_targets_bop19.json")
    models = DatasetModels(dataset)
    by_image = defaultdict(list)
    for est in results:
        by_image[(est.scene_id, est.im_id, est.obj_id)].append(est)
    correct = {"mssd": [], "mspd": [], "vsd": []}
    per_target = []
    scenes: dict[int, BopScene] = {}
    for i, target in enumerate(targets):
        try:
            scene_id, im_id, obj_id, inst_count = (int(target[k]) for k in ("scene_id", "im_id", "obj_id", "inst_count"))
        except (KeyError, ValueError) as err:
            raise BopFormatError(f"targets entry {i}: needs integer scene_id, im_id, obj_id, inst_count ({err})") from None
        scene = scenes.setdefault(scene_id, BopScene(dataset, split, scene_id, sensor=sensor))
        obs = scene.observation(im_id)
        gt_ids = [g for g, o in enumerate(obs.obj_ids) if o == obj_id]
        visib = obs.visib_fract[gt_ids]
        valid = valid_gt_mask(np.asarray(visib, float), inst_count)
        estimates = sorted(by_image.get((scene_id, im_id, obj_id), []), key=lambda e: -e.score)[:inst_count]
        model = models[obj_id]
        if estimates:
            matrices = _error_matrices(estimates, obs, gt_ids, model, vsd=vsd, delta_m=delta_m)
        else:
            matrices = {k: np.full((0, len(gt_ids)) + ((len(VSD_TAUS),) if k == "vsd" else ()), np.inf)
                        for k in (("mssd", "mspd", "vsd") if vsd else ("mssd", "mspd"))}
        scores = np.array([e.score for e in estimates])
        kw = {"gt_valid": valid, "max_estimates": inst_count}
        correct["mssd"].append(match_correct(matrices["mssd"], scores, MSSD_THRESHOLDS, **kw)[valid])
        correct["mspd"].append(match_correct(matrices["mspd"], scores, MSPD_THRESHOLDS_PX, **kw)[valid])
        if vsd:
            per_tau = [match_correct(matrices["vsd"][..., t], scores, VSD_THRESHOLDS, **kw)[valid] for t in range(len(VSD_TAUS))]
            correct["vsd"].append(np.stack(per_tau, axis=1))
        for g, gt_id in enumerate(gt_ids):
            if valid[g]:
                column = matrices["mssd"][:, g]
                per_target.append({
                    "scene_id": scene_id, "im_id": im_id, "obj_id": obj_id, "gt_id": gt_id,
                    "best_mssd_rel": float(column.min()) if len(column) else None,
                    "best_mspd_px_640": float(matrices["mspd"][:, g].min()) if len(column) else None,
                })
    recall = lambda parts: np.concatenate(parts).mean(axis=0) if parts and sum(len(p) for p in parts) else None
    ar_mssd = float(np.mean(recall(correct["mssd"]))) if recall(correct["mssd"]) is not None else 0.0
    ar_mspd = float(np.mean(recall(correct["mspd"]))) if recall(correct["mspd"]) is not None else 0.0
    out: dict[str, Any] = {"AR_MSSD": ar_mssd, "AR_MSPD": ar_mspd, "AR_without_VSD": (ar_mssd + ar_mspd) / 2}
    if vsd:
        rv = recall(correct["vsd"])
        out["AR_VSD"] = float(np.mean(rv)) if rv is not None else 0.0
        out["AR"] = float(np.mean([out["AR_VSD"], ar_mssd, ar_mspd]))
    else:
        out["AR_VSD"] = None
        out["AR"] = out["AR_without_VSD"]
    out["n_targets"] = int(sum(len(p) for p in correct["mssd"]))
    out["vsd_evaluated"] = bool(vsd)
    out["per_target"] = per_target
    return out
