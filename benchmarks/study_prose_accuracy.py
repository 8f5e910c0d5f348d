"""Where PROSE loses accuracy: per-stage correspondence precision and whole-scene AR per variant.

    .venv/bin/python benchmarks/study_prose_accuracy.py DATASET [DATASET ...] \
        --variant paper-coarse default-coarse ... [--scenes 0 1 2] [--max-pairs-per-image 12] \
        [--vsd] [--out results.json]

For every image and object of a BOP dataset (binsim-generated, with PRENCH metadata) every
variant of PROSE (a ProseConfig override set, table ``VARIANTS``) is run on the visible
masks, and for every anchor -> instance pair, with ground truth:

- precision of the matches of each stage (single-modality nearest neighbours "appearance" and
  "geometry", fused nearest neighbours "coarse", synchronised "sync", what registration
  received "reg_input", its inliers "inliers"): a match (s, t) is right when sample t of
  instance j lies within 0.05 x diameter of where the GT relative pose maps anchor sample s
  (minimum over the object's symmetries; ``binsim.eval.correspondences``);
- "chance": the expected precision of a uniformly random target;
- "ceiling": the fraction of anchor samples that have any sample of j within 0.05 d of their
  true counterpart (co-visibility: no matcher can be right on the others);
- "gt_wins": whether the best single GT-equivalent pose (``best_pose_support``: one symmetry
  at a time) has more inliers (5 mm) among the registration input than the estimate had
  (registration, not matching, lost the pair);
- the BOP errors of the pose: AR (without VSD unless ``--vsd``), ADD(S) < 0.1 d, RE, TE;
- per object, and with ``--turns OBJ:N``, also the AR (MSSD and MSPD) that the estimates would
  score if the object's symmetries also held its N turns about the model z axis (a gear whose
  only asymmetry is a small keyway: how much of its loss is the keyway alone).

Prints one Markdown table (dataset x variant) and writes every figure to ``--out``.
Choose settings on one set of seeds and report on another: pass datasets generated with
different ``--seed``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
from pathlib import Path

import numpy as np

from binsim.bop.models import DatasetModel, DatasetModels
from binsim.bop.reader import BopScene, scene_ids
from binsim.eval.correspondences import best_pose_support, covisibility_ceiling, right_targets, stage_precision
from binsim.eval.target_errors import TargetErrors
from binsim.eval.scoring import summarize, summarize_by
from binsim.runner.pair_errors import pair_errors
from binsim.runner.problems import image_problems
from machine import describe_machine
from prose.config import PAPER_SETTINGS, ProseConfig
from prose.observation import Observation
from prose.pipeline import ProseEstimator

PAPER = dict(PAPER_SETTINGS)
SHIPPED_FPFH = dict(fpfh_normal_max_nn=30, fpfh_feature_max_nn=100, fpfh_voxel=0.0)
#: The registration of the defaults before LO and view verification (stop 17).
PREVIOUS_REGISTRATION = dict(ransac_local_refits=0, verification="inliers")

#: The defaults of stop 18 (before the 128-hypothesis pool).
STOP18 = dict(verification_hypotheses=32)

#: The defaults of stop 20 (before refine + photometric + gate + flips became defaults in stop 21, and before
#: RANSAC on Pi^0 joined the synchronised hypotheses in stop 25).
STOP20 = dict(verification_refine_iterations=0, verification_photometric_weight=0.0, verification_photometric_gate=0.0,
              verification_flips=0, hypothesis_sources="input")

#: The defaults of stop 24 (before RANSAC on the coarse matches joined the synchronised ones in stop 25).
STOP24 = dict(hypothesis_sources="input")


def paper_plus(**settings) -> dict:
    """The paper's settings without sync, with ``settings`` (one of the defaults' changes) on top."""
    return {**PAPER, "sync": False, **settings}


#: Variant name -> ProseConfig overrides.
VARIANTS = {
    "shipped-coarse": {**PAPER, **SHIPPED_FPFH, "sync": False},
    "paper-coarse": {**PAPER, "sync": False},
    "paper": {**PAPER},
    "+centred-coarse": {**PAPER, "sync": False, "fusion": "centred"},
    "+rot8-coarse": {**PAPER, "sync": False, "appearance_rotations": 8},
    "+top5-coarse": {**PAPER, "sync": False, "match_candidates": 5},
    "+consistent-coarse": {**PAPER, "sync": False, "registration": "consistent"},
    "stop20-default-coarse": {**STOP20, "sync": False},
    "stop20-default": {**STOP20},
    "stop18-default-coarse": {**STOP18, "sync": False},
    "stop18-default": {**STOP18},
    "prev-default-coarse": {**PREVIOUS_REGISTRATION, "sync": False},
    "prev-default": {**PREVIOUS_REGISTRATION},
    "default-geometry-coarse": {"sync": False, "features": "geometry"},
    "default-appearance-coarse": {"sync": False, "features": "appearance"},
    "default-consistent-coarse": {**PREVIOUS_REGISTRATION, "sync": False, "registration": "consistent"},
    "default-consistent5mm-coarse": {**PREVIOUS_REGISTRATION, "sync": False, "registration": "consistent",
                                     "consistency_tolerance": 0.005},
    "default-top3-consistent5mm-coarse": {**PREVIOUS_REGISTRATION, "sync": False, "match_candidates": 3,
                                          "registration": "consistent",
                                          "consistency_tolerance": 0.005},
    "default-union-coarse": {"sync": False, "match_union": True},
    "default-rot4-coarse": {"sync": False, "appearance_rotations": 4},
    "default-union-block6-coarse": {"sync": False, "match_union": True, "vit_block": 6},
    "default-union-block8-coarse": {"sync": False, "match_union": True, "vit_block": 8},
    "default-union-crop336-coarse": {"sync": False, "match_union": True, "crop_size": 336},
    "default-union-consistent5mm-coarse": {**PREVIOUS_REGISTRATION, "sync": False, "match_union": True,
                                           "registration": "consistent",
                                           "consistency_tolerance": 0.005},
    "default-geometry-consistent5mm-coarse": {**PREVIOUS_REGISTRATION, "sync": False, "features": "geometry",
                                              "registration": "consistent",
                                              "consistency_tolerance": 0.005},
    "default-union": {"match_union": True},
    "default-union-sync-top": {"match_union": True, "sync_readout": "top"},
    "default-union-sync-threshold": {"match_union": True, "sync_readout": "threshold"},
    "default-sync-top": {"sync_readout": "top"},
    "default-sync-threshold": {"sync_readout": "threshold"},
    # registration options, measured against the previous defaults (feature inliers, no LO)
    "prev-default-icp-coarse": {**PREVIOUS_REGISTRATION, "sync": False, "icp": True},
    "prev-default-lo-coarse": {**PREVIOUS_REGISTRATION, "sync": False, "ransac_local_refits": 5},
    "prev-default-view10mm-coarse": {**PREVIOUS_REGISTRATION, "sync": False, "verification": "view",
                                     "verification_tolerance": 0.01},
    "default-view10mm-coarse": {"sync": False, "verification_tolerance": 0.01},
    "default-modalities-coarse": {"sync": False, "hypothesis_sources": "modalities"},
    "default-modalities": {"hypothesis_sources": "modalities"},
    **{f"default-feat{w}-coarse": {"sync": False, "verification_feature_weight": w} for w in (0.5, 1, 2, 4, 8)},
    **{f"default-feat{w}": {"verification_feature_weight": w} for w in (0.5, 1, 2, 4, 8)},
    "default-debias-coarse": {"sync": False, "appearance_debias": True},
    "default-debias-rectplane-coarse": {"sync": False, "appearance_debias": True, "crop_rectification": "plane"},
    "default-debias-top3-hyp128-coarse": {"sync": False, "appearance_debias": True, "match_candidates": 3,
                                          "verification_hypotheses": 128},
    "default-sift-coarse": {"sync": False, "appearance_descriptor": "vit+sift"},
    "default-sift-debias-coarse": {"sync": False, "appearance_descriptor": "vit+sift", "appearance_debias": True},
    **{f"default-sift-top{k}-hyp{h}-coarse": {"sync": False, "appearance_descriptor": "vit+sift", "match_candidates": k,
                                              "verification_hypotheses": h} for k in (1, 3) for h in (32, 128)},
    **{f"default-icp{it}-coarse": {"sync": False, "verification_refine_iterations": it} for it in (10, 20)},
    **{f"default-icp20-{mm}mm-photo{w}-coarse": {"sync": False, "verification_refine_iterations": 20,
                                                 "verification_refine_distance": mm / 1000,
                                                 "verification_photometric_weight": w}
       for mm in (5, 20) for w in (0.5,)},
    **{f"default-icp20-photo{w}-coarse": {"sync": False, "verification_refine_iterations": 20,
                                          "verification_photometric_weight": w} for w in (0.25, 0.5, 1, 2)},
    "default-icp20-photo0.5-modalities-coarse": {"sync": False, "verification_refine_iterations": 20,
                                                 "verification_photometric_weight": 0.5,
                                                 "hypothesis_sources": "modalities"},
    "default-icp20-photo0.5-hyp256-coarse": {"sync": False, "verification_refine_iterations": 20,
                                             "verification_photometric_weight": 0.5, "verification_hypotheses": 256},
    **{f"default-icp20-photo0.5-flips{n}-coarse": {"sync": False, "verification_refine_iterations": 20,
                                                   "verification_photometric_weight": 0.5, "verification_flips": n}
       for n in (8, 16)},
    **{f"default-icp20-photo0.5-gate{g}-flips8-coarse": {"sync": False, "verification_refine_iterations": 20,
                                                         "verification_photometric_weight": 0.5,
                                                         "verification_photometric_gate": g, "verification_flips": 8}
       for g in (0.5, 0.6)},
    **{f"default-icp20-photo0.5-gate0.6-flips8-relay{k}-coarse": {
        "sync": False, "verification_refine_iterations": 20, "verification_photometric_weight": 0.5,
        "verification_photometric_gate": 0.6, "verification_flips": 8, "relay_instances": k} for k in (1, 3)},
    **{f"default-icp20-photo0.5-sigma{px}-coarse": {"sync": False, "verification_refine_iterations": 20,
                                                    "verification_photometric_weight": 0.5,
                                                    "verification_photometric_sigma_px": px} for px in (1, 4)},
    **{f"default-photo{w}-coarse": {"sync": False, "verification_photometric_weight": w} for w in (0.25, 0.5, 1)},
    "default-rectplane-coarse": {"sync": False, "crop_rectification": "plane"},
    "default-rectsearch-coarse": {"sync": False, "crop_rectification": "search"},
    **{f"default-top{k}-hyp{h}-coarse": {"sync": False, "match_candidates": k, "verification_hypotheses": h}
       for k in (1, 2, 3, 5) for h in (32, 128)},
    **{f"default-view{tol}mm-margin{margin}-conf5-coarse": {
        "sync": False, "ransac_confidence": 0.99999, "verification_tolerance": tol / 1000,
        "verification_margin": margin / 100}
       for tol in (5, 10) for margin in (0, 10, 25, 50)},
}

# Every variant above but the paper's is relative to the defaults of stop 20 (or, explicitly,
# earlier), so the figures docs/prose_accuracy.md gives for them reproduce.
VARIANTS = {name: {**STOP20, **overrides} for name, overrides in VARIANTS.items()}
VARIANTS.update({
    # relative to the current defaults ("current-": the "default-" names of these are taken by stop-20 variants;
    # those with sync and measured before stop 25, relative to stop 24's)
    "default": {},
    "default-coarse": {"sync": False},
    "default-plane-coarse": {"sync": False, "verification_refine_metric": "plane"},
    "default-plane": {**STOP24, "verification_refine_metric": "plane"},
    "default-icp-coarse": {"sync": False, "icp": True},
    **{f"default-refine{mm}mm-coarse": {"sync": False, "verification_refine_distance": mm / 1000} for mm in (3, 5)},
    "default-refine-size-coarse": {"sync": False, "verification_refine_size_fraction": 0.055},
    "default-keep-unrefined-coarse": {"sync": False, "verification_refine_keep_unrefined": True},
    "default-icp-refine-size-coarse": {"sync": False, "icp": True, "verification_refine_size_fraction": 0.055},
    "current-geometry-coarse": {"sync": False, "features": "geometry"},
    "current-appearance-coarse": {"sync": False, "features": "appearance"},
    "current-modalities-coarse": {"sync": False, "hypothesis_sources": "modalities"},
    "stop24-default": STOP24,
    "default-keep-pi0": {**STOP24, "sync_keep_coarse": True},
    # each default setting of stop 25 alone on top of the paper's, without sync (with +centred-coarse and
    # +rot8-coarse above: the defaults' ablation)
    "+block6-coarse": paper_plus(vit_block=6),
    "+union-coarse": paper_plus(match_union=True),
    "+lo-coarse": paper_plus(ransac_local_refits=5),
    "+view-coarse": paper_plus(verification="view", verification_refine_iterations=20,
                               verification_photometric_weight=0.5, verification_photometric_gate=0.6,
                               verification_flips=8),
    # the XFeat backend (needs --xfeat-model) against the ViT without the crop rotation search XFeat cannot use
    "current-rot1-coarse": {"sync": False, "appearance_rotations": 1},
    "current-xfeat-coarse": {"sync": False, "appearance_descriptor": "xfeat", "appearance_rotations": 1},
})

STAGES = ("appearance", "geometry", "coarse", "sync", "reg_input", "inliers")


def pair_stages(est, j, samples_args, diameter_m, threshold_m):
    """Per-stage figures of pair (anchor, j) from PROSE's diagnostics (binsim.eval.correspondences)."""
    d = est.diagnostics
    modal = d.modality_matches.get(j, {})
    stages = {
        "appearance": modal.get("appearance"),
        "geometry": modal.get("geometry"),
        "coarse": d.coarse.get(j),
        "sync": d.refined.get(j),
        "reg_input": d.registration_input.get(j),
        "inliers": d.registration_inliers.get(j),
    }
    right = right_targets(*samples_args, tol_m=0.05 * diameter_m)
    pairs = {name: np.stack([c.source, c.target], axis=1) for name, c in stages.items() if c is not None}
    row = {name: (None if name not in pairs or not len(pairs[name])
                  else stage_precision(right, pairs[name]).precision) for name in stages}
    row["chance"] = float(right.mean())
    row["ceiling"] = covisibility_ceiling(right)
    if len(pairs.get("reg_input", ())):
        gt_support = best_pose_support(samples_args[0], samples_args[1], pairs["reg_input"], *samples_args[2:],
                                       tol_m=threshold_m)
        row["gt_wins"] = gt_support > len(stages["inliers"] or ())
    return row


def z_turns(count: int) -> np.ndarray:
    """(count, 4, 4): the turns by 2 pi k / count, k = 0 .. count - 1, about the model z axis."""
    angles = 2 * np.pi * np.arange(count) / count
    turns = np.tile(np.eye(4), (count, 1, 1))
    turns[:, 0, 0], turns[:, 0, 1] = np.cos(angles), -np.sin(angles)
    turns[:, 1, 0], turns[:, 1, 1] = np.sin(angles), np.cos(angles)
    return turns


def turned_model(model: DatasetModel, turns: int) -> DatasetModel:
    """``model`` whose symmetries also hold its ``turns`` turns about the model z axis (with the declared ones)."""
    group = np.einsum("aij,bjk->abik", z_turns(turns), model.eval_model.symmetries).reshape(-1, 4, 4)
    return dataclasses.replace(model, symmetries=group)


def run_variants(dataset: Path, names, scenes, max_pairs: int, vsd: bool, turns: dict[int, int],
                 xfeat_model: str | None = None):
    """Per-pair rows, TargetErrors, seconds per image and turned-symmetry TargetErrors of every variant on one dataset.

    Features are computed once per image for all variants that share their feature settings; the
    variants with ``appearance_descriptor = "xfeat"`` get ``xfeat_model``.
    """
    def config_of(name):
        overrides = VARIANTS[name]
        if overrides.get("appearance_descriptor") == "xfeat":
            if xfeat_model is None:
                raise SystemExit(f"variant {name} needs --xfeat-model PATH (benchmarks/export_xfeat_onnx.py writes one)")
            overrides = {**overrides, "xfeat_model": xfeat_model}
        return ProseConfig(**overrides)

    configs = {name: config_of(name) for name in names}
    extractors = {}
    for name, config in configs.items():
        key = repr(sorted(config.feature_settings().items()))
        extractors.setdefault(key, (ProseEstimator(config), []))[1].append(name)
    models = DatasetModels(dataset)
    turned = {obj_id: turned_model(models[obj_id], n) for obj_id, n in turns.items() if obj_id in models}
    out = {name: ([], [], [], []) for name in names}
    for problem in anchor_problems(dataset, scenes, models):
        for estimator, group in extractors.values():
            frame = estimator.frame_features(problem.frame_obs)
            for name in group:
                est = estimator.estimate_from_features(frame, configs[name])
                rows, targets, turned_targets = pair_results(
                    est, problem.entry, problem.gt_ids, problem.obs, problem.model, configs[name], vsd,
                    problem.scene_id, problem.im_id, max_pairs, turned.get(problem.entry["obj_id"]))
                out[name][0].extend(rows)
                out[name][1].extend(targets)
                out[name][2].append(est.timings["total"])
                out[name][3].extend(turned_targets)
    return out


@dataclasses.dataclass(frozen=True)
class AnchorProblem:
    """One object of one image: its PRENCH entry, the image's ground truth and PROSE's input.

    ``frame_obs`` holds the visible masks of the entry's instances in ``gt_ids`` order and the
    entry's anchor (``anchor``, an index into ``gt_ids``).
    """

    scene_id: int
    im_id: int
    obs: object
    entry: dict
    gt_ids: list
    anchor: int
    model: DatasetModel
    frame_obs: Observation


def anchor_problems(dataset: Path, scenes, models: DatasetModels):
    """Every :class:`AnchorProblem` of ``scenes`` of a binsim (PRENCH) dataset, scene by scene."""
    for scene_id in scenes:
        scene = BopScene(dataset, "test", scene_id)
        for im_id in scene.image_ids():
            obs, entries = image_problems(scene, im_id, models=models)
            for entry in entries:
                gt_ids = list(entry["gt_ids"])
                anchor = gt_ids.index(entry["anchor"])
                frame_obs = Observation(image=obs.image, depth=obs.depth_m, K=obs.K,
                                        masks=list(obs.masks_visib[gt_ids]), anchor=anchor)
                yield AnchorProblem(scene_id, im_id, obs, entry, gt_ids, anchor, models[entry["obj_id"]], frame_obs)


def pair_results(est, entry, gt_ids, obs, model, config, vsd, scene_id, im_id, max_pairs, turned=None):
    """Stage figures (one row per pair), the BOP errors (TargetErrors) of one estimate and, with
    ``turned`` (the model with more symmetries, :func:`turned_model`), the same targets scored
    without VSD against those symmetries."""
    d = est.diagnostics
    anchor = gt_ids.index(entry["anchor"])
    rows, targets, turned_targets = [], [], []
    for pair in entry["pairs"][:max_pairs]:
        j = gt_ids.index(pair["gt_id"])
        row = {"scene_id": scene_id, "im_id": im_id, "gt_id": pair["gt_id"], "inst_count": len(gt_ids),
               "difficulty": pair["difficulty"]}
        if j in d.samples and anchor in d.samples:
            samples_args = (d.samples[anchor], d.samples[j], obs.poses[entry["anchor"]], obs.poses[pair["gt_id"]],
                            model.eval_model.symmetries)
            row.update(pair_stages(est, j, samples_args, model.diameter_m, config.ransac_threshold))
        pose = est.pose(j) if any(p.instance == j for p in est.poses) else None
        errors = pair_errors(pose, obs, entry["anchor"], pair["gt_id"], model, vsd=vsd)
        row["re_deg"] = errors.re_deg if errors.estimated else None
        rows.append(row)
        targets.append(TargetErrors(
            scene_id=scene_id, im_id=im_id, obj_id=entry["obj_id"], gt_id=pair["gt_id"], errors=errors,
            diameter_m=model.diameter_m, im_width_px=int(obs.depth_m.shape[1]),
            symmetric=bool(model.eval_model.symmetric), difficulty=pair["difficulty"], inst_count=len(gt_ids),
        ))
        if turned is not None:
            errors = pair_errors(pose, obs, entry["anchor"], pair["gt_id"], turned, vsd=False)
            turned_targets.append(dataclasses.replace(targets[-1], errors=errors, symmetric=True))
    return rows, targets, turned_targets


def mean_of(rows, key):
    values = [r[key] for r in rows if r.get(key) is not None]
    return float(np.mean(values)) if values else None


#: PRENCH difficulty bins, by the pair's overlap with the anchor (easy > 0.6 >= medium >= 0.3 > hard).
DIFFICULTIES = ("easy", "medium", "hard")


def summary_row(rows, targets, seconds, vsd: bool, turned=()):
    s = summarize(targets)
    out = {key: mean_of(rows, key) for key in (*STAGES, "chance", "ceiling", "gt_wins")}
    out.update(
        pairs=len(rows), ar=s.ar if vsd else s.ar_without_vsd, adds=s.adds_accuracy,
        re_median_deg=s.re_median_deg, te_median_mm=1000 * s.te_median_m,
        s_per_image=statistics.median(seconds) if seconds else None,
    )
    by_difficulty = summarize_by(targets, "difficulty")
    for name in DIFFICULTIES:
        group = by_difficulty.get(name)
        out[f"pairs_{name}"] = group.n_targets if group else 0
        out[f"ar_{name}"] = (group.ar if vsd else group.ar_without_vsd) if group else None
    out["by_object"] = {str(obj_id): {"pairs": group.n_targets, "ar": group.ar if vsd else group.ar_without_vsd,
                                      "adds": group.adds_accuracy}
                        for obj_id, group in summarize_by(targets, "obj_id").items()}
    for obj_id, group in summarize_by(turned, "obj_id").items():
        out["by_object"][str(obj_id)]["ar_turns"] = group.ar_without_vsd
    return out


def fmt(value, pct=True):
    if value is None or (isinstance(value, float) and not np.isfinite(value)):
        return "-"
    return f"{100 * value:.1f}" if pct else f"{value:.1f}"


def obj_turns(text: str) -> tuple[int, int]:
    """``"OBJ:N"`` -> (obj_id, N), N >= 2."""
    try:
        obj_id, turns = (int(part) for part in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--turns takes OBJ:N with two integers (e.g. 2:30); got {text!r}") from None
    if turns < 2:
        raise argparse.ArgumentTypeError(f"--turns needs N >= 2 turns; got {text!r}")
    return obj_id, turns


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("datasets", nargs="+", type=Path)
    parser.add_argument("--variant", nargs="+", default=["paper-coarse", "default-coarse"], choices=sorted(VARIANTS))
    parser.add_argument("--scenes", nargs="+", type=int)
    parser.add_argument("--max-pairs-per-image", type=int, default=1000)
    parser.add_argument("--vsd", action="store_true", help="score VSD too (AR = BOP19 AR; default: (MSSD+MSPD)/2)")
    parser.add_argument("--turns", nargs="+", type=obj_turns, default=[], metavar="OBJ:N",
                        help="also score object OBJ as if its N turns about the model z axis were symmetries")
    parser.add_argument("--xfeat-model", help="ONNX model of the xfeat variants (benchmarks/export_xfeat_onnx.py)")
    parser.add_argument("--out", type=Path)
    args = parser.parse_args(argv)
    print(describe_machine(("numpy", "onnxruntime", "open3d-cpu")))
    results = {}
    header = ("| dataset | variant | pairs | app | geo | coarse | sync | reg in | inliers | chance | ceiling "
              "| GT wins | AR | ADD(S) | RE med | TE med mm | s/img |")
    lines = [header, "|" + "---|" * (header.count("|") - 1)]
    by_difficulty = ["| dataset | variant | " + " | ".join(f"AR {d} (pairs)" for d in DIFFICULTIES) + " |",
                     "|" + "---|" * (2 + len(DIFFICULTIES))]
    by_object = ["| dataset | variant | obj_id | pairs | AR | ADD(S) | AR (MSSD, MSPD) with --turns |",
                 "|---|---|---|---|---|---|---|"]
    for dataset in args.datasets:
        scenes = args.scenes if args.scenes is not None else scene_ids(dataset, "test")
        per_variant = run_variants(dataset, args.variant, scenes, args.max_pairs_per_image, args.vsd, dict(args.turns),
                                   args.xfeat_model)
        for name, (rows, targets, seconds, turned) in per_variant.items():
            row = summary_row(rows, targets, seconds, args.vsd, turned)
            results[f"{dataset.name}/{name}"] = {"summary": row, "pairs": rows}
            lines.append(
                f"| {dataset.name} | {name} | {row['pairs']} | "
                + " | ".join(fmt(row[k]) for k in (*STAGES, "chance", "ceiling", "gt_wins", "ar", "adds"))
                + f" | {fmt(row['re_median_deg'], False)} | {fmt(row['te_median_mm'], False)}"
                + f" | {fmt(row['s_per_image'], False)} |"
            )
            print(lines[-1], flush=True)
            by_difficulty.append(f"| {dataset.name} | {name} | " + " | ".join(
                f"{fmt(row[f'ar_{d}'])} ({row[f'pairs_{d}']})" for d in DIFFICULTIES) + " |")
            by_object.extend(f"| {dataset.name} | {name} | {obj_id} | {group['pairs']} | {fmt(group['ar'])} "
                             f"| {fmt(group['adds'])} | {fmt(group.get('ar_turns'))} |"
                             for obj_id, group in row["by_object"].items())
    print("\n".join(lines))
    print("\nAR by PRENCH difficulty (overlap with the anchor: easy > 0.6, medium 0.3-0.6, hard < 0.3)")
    print("\n".join(by_difficulty))
    print("\nAR by object (obj_id of the dataset's models_info.json)")
    print("\n".join(by_object))
    if args.out:
        args.out.write_text(json.dumps({"args": vars(args) | {"datasets": [str(d) for d in args.datasets],
                                                                "out": str(args.out)}, "results": results},
                                       indent=1, default=str))


if __name__ == "__main__":
    main()
