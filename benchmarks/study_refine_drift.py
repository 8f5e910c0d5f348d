"""Does the verification's ICP keep a right pose right, and can the view score tell a gear's tooth turn?

    .venv/bin/python benchmarks/study_refine_drift.py DATASET [DATASET ...] [--distances-mm 10 5 3] \
        [--size-fractions 0.055] [--max-pairs-per-image 10] [--turns OBJ:N] [--out drift.json]

PROSE's view verification (defaults: point-to-point) first refines every candidate pose by ICP of the anchor's samples
onto instance j's samples (``verification_refine_iterations`` steps within the pairing distance
``verification_refine_distance`` or ``verification_refine_size_fraction`` x the object size).
With ground truth, for every anchor -> instance pair of a binsim (PRENCH) dataset:

- **drift**: the GT relative pose, and it perturbed (``--perturbations`` copies, 5 deg about a
  random axis through the target's centroid and 3 mm), refined by that ICP at each pairing
  distance; the share still right (MSSD < 0.1 d) and the median MSSD / d. "none" is no refinement.
- **turns** (``--turns OBJ:N``, a gear whose only asymmetry is a small keyway): the GT pose and
  its N - 1 turns about the model z axis, each refined, scored by the default view score
  (``prose.verification.pair_score``); the share of pairs whose best-scored turn is right (ties
  at the top shared out) and the median rank of the GT turn (ties counted half; chance
  (N - 1) / 2: the score cannot see the keyway). This is the ceiling
  of a turn search that would put every turn into the candidate pool.

Prints Markdown tables and writes the figures to ``--out``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from binsim.bop.models import DatasetModels
from binsim.bop.reader import scene_ids
from binsim.runner.pair_errors import pair_errors
from machine import describe_machine
from prose.config import ProseConfig
from prose.features.geometry import object_size
from prose.pipeline import ProseEstimator
from prose.registration import icp_batch
from prose.verification import pair_score
from study_prose_accuracy import anchor_problems, obj_turns, z_turns

#: The perturbation of the GT pose: rotation about a random axis, degrees; translation, metres.
PERTURBATION_DEG, PERTURBATION_M = 5.0, 0.003
#: A pose is right when its MSSD is below this share of the object diameter.
RIGHT_MSSD_DIAMETERS = 0.1


def perturbed(T: np.ndarray, centre_m: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    """(count, 4, 4): ``T`` moved by a 5 deg turn about a random axis through ``centre_m`` and a 3 mm shift."""
    axes = rng.normal(size=(count, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    shifts = rng.normal(size=(count, 3))
    shifts *= PERTURBATION_M / np.linalg.norm(shifts, axis=1, keepdims=True)
    moves = np.tile(np.eye(4), (count, 1, 1))
    moves[:, :3, :3] = Rotation.from_rotvec(np.radians(PERTURBATION_DEG) * axes).as_matrix()
    moves[:, :3, 3] = centre_m - moves[:, :3, :3] @ centre_m + shifts
    return moves @ T


def neutral_rank(scores: np.ndarray) -> float:
    """0-based rank of ``scores[0]`` among (n,) scores, ties counted half (a tie is no evidence either way)."""
    others = scores[1:]
    return float((others > scores[0]).sum() + 0.5 * (others == scores[0]).sum())


def study(dataset: Path, refinements: dict[str, ProseConfig | None], max_pairs: int, perturbations: int,
          turns: dict[int, int], scenes=None):
    """Per pair: MSSD / d of the GT and perturbed poses after each refinement, and the turn ranks.

    ``refinements`` maps a label to the config whose pairing distance
    (:meth:`prose.config.ProseConfig.refine_distance_m`) the ICP uses, or to None for no refinement.
    """
    config = ProseConfig(sync=False)
    estimator = ProseEstimator(config)
    models = DatasetModels(dataset)
    rng = np.random.default_rng(0)
    drift, turn_rows = [], []
    for problem in anchor_problems(dataset, scenes or scene_ids(dataset, "test"), models):
        obs, entry, gt_ids, a, model = problem.obs, problem.entry, problem.gt_ids, problem.anchor, problem.model
        frame = estimator.frame_features(problem.frame_obs)
        size_m = object_size(list(frame.samples.values()))
        view = frame.view.smoothed(config.verification_photometric_sigma_px)
        anchor_pose_inv = np.linalg.inv(obs.poses[entry["anchor"]])

        def refine(T, j, refinement):
            if refinement is None:
                return T
            return icp_batch(T, frame.samples[a], frame.samples[j], max_distance=refinement.refine_distance_m(size_m),
                             iterations=config.verification_refine_iterations)

        def mssd_d(T, pair):
            return [pair_errors(t, obs, entry["anchor"], pair["gt_id"], model, vsd=False).mssd_m / model.diameter_m
                    for t in T]

        for pair in entry["pairs"][:max_pairs]:
            j = gt_ids.index(pair["gt_id"])
            if j not in frame.samples or a not in frame.samples:
                continue
            T_gt = obs.poses[pair["gt_id"]] @ anchor_pose_inv
            start = np.concatenate([T_gt[None], perturbed(T_gt, frame.samples[j].mean(axis=0), perturbations, rng)])
            drift.append({"obj_id": entry["obj_id"], "difficulty": pair["difficulty"],
                          **{label: mssd_d(refine(start, j, r), pair) for label, r in refinements.items()}})
            if entry["obj_id"] not in turns:
                continue
            turned = obs.poses[pair["gt_id"]] @ z_turns(turns[entry["obj_id"]]) @ anchor_pose_inv
            row = {"obj_id": entry["obj_id"]}
            for label, refinement in refinements.items():
                T = refine(turned, j, refinement)
                scores = pair_score(
                    T, frame.samples[a], frame.samples[j], a, j, view, config.verification_tolerance,
                    photometric_weight=config.verification_photometric_weight,
                    photometric_gate=config.verification_photometric_gate)
                row[label] = {"gt_rank": neutral_rank(scores),
                              "best_right": float(np.mean(np.array(mssd_d(T[scores == scores.max()], pair))
                                                          < RIGHT_MSSD_DIAMETERS)),
                              "gt_right": bool(mssd_d(T[:1], pair)[0] < RIGHT_MSSD_DIAMETERS)}
            turn_rows.append(row)
    return drift, turn_rows


def drift_table(name: str, drift, labels) -> list[str]:
    lines = []
    if not drift:
        return [f"| {name} | (no pairs) | 0 | - | - | - | - |"]
    for label in labels:
        errors = np.array([row[label] for row in drift])
        lines.append(f"| {name} | {label} | {len(errors)} | {100 * np.mean(errors[:, 0] < RIGHT_MSSD_DIAMETERS):.0f} | "
                     f"{np.median(errors[:, 0]):.3f} | {100 * np.mean(errors[:, 1:] < RIGHT_MSSD_DIAMETERS):.0f} | "
                     f"{np.median(errors[:, 1:]):.3f} |")
    return lines


def turn_table(name: str, turn_rows, labels, turns) -> list[str]:
    lines = []
    for obj_id in sorted({row["obj_id"] for row in turn_rows}):
        rows = [row for row in turn_rows if row["obj_id"] == obj_id]
        for label in labels:
            lines.append(
                f"| {name} | {obj_id} ({turns[obj_id]} turns) | {label} | {len(rows)} | "
                f"{100 * np.mean([r[label]['gt_right'] for r in rows]):.0f} | "
                f"{100 * np.mean([r[label]['best_right'] for r in rows]):.0f} | "
                f"{np.median([r[label]['gt_rank'] for r in rows]):.1f} | {(turns[obj_id] - 1) / 2:.1f} |")
    return lines


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("datasets", nargs="+", type=Path)
    parser.add_argument("--distances-mm", nargs="*", type=float, default=[10.0, 5.0, 3.0])
    parser.add_argument("--size-fractions", nargs="*", type=float, default=[0.055])
    parser.add_argument("--scenes", nargs="+", type=int)
    parser.add_argument("--max-pairs-per-image", type=int, default=10)
    parser.add_argument("--perturbations", type=int, default=8)
    parser.add_argument("--turns", nargs="+", type=obj_turns, default=[], metavar="OBJ:N",
                        help="also rank the GT among the N turns about the model z axis of object OBJ "
                             "(in every dataset)")
    parser.add_argument("--out", type=Path)
    args = parser.parse_args(argv)
    refinements = {"none": None,
                   **{f"{mm:g} mm": ProseConfig(verification_refine_distance=mm / 1000) for mm in args.distances_mm},
                   **{f"{f:g} x size": ProseConfig(verification_refine_size_fraction=f) for f in args.size_fractions}}
    turns = dict(args.turns)
    print(describe_machine())
    drift_lines = ["| dataset | refinement | pairs | from GT: right % | median MSSD / d | perturbed: right % "
                   "| median MSSD / d |",
                   "|---|---|---|---|---|---|---|"]
    turn_lines = ["| dataset | object | refinement | pairs | GT turn right after it % | best-scored turn right % | "
                  "GT turn rank (median) | chance rank |", "|---|---|---|---|---|---|---|---|"]
    results = {}
    for dataset in args.datasets:
        drift, turn_rows = study(dataset, refinements, args.max_pairs_per_image, args.perturbations, turns, args.scenes)
        results[dataset.name] = {"drift": drift, "turns": turn_rows}
        drift_lines += drift_table(dataset.name, drift, refinements)
        turn_lines += turn_table(dataset.name, turn_rows, refinements, turns)
    print("\n".join(drift_lines))
    if turns:
        print("\n" + "\n".join(turn_lines))
    if args.out:
        args.out.write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
