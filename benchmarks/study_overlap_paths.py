"""How many anchor pairs could another instance relay? Overlap paths with ground truth.

For every PRENCH anchor -> instance pair of a binsim (or BOP) dataset, the overlap of every
two instances of the image (IoU of the model surface samples each observes,
``binsim.eval.prench``), and the share of pairs whose best path from the anchor keeps every
step's overlap at or above a threshold: directly, through one other instance, through any
chain (widest path). It bounds what composing poses through other instances
(``ProseConfig.relay_instances``) can reach when a pair overlaps by at least the threshold.

With ``--coverage`` it also prints how much of instance j's observed surface a model of the
object could hold: the anchor's observed samples alone; joined by those of every copy that
overlaps the anchor by at least ``SEED_OVERLAP``; and grown further by every copy whose own
surface that model covers by at least ``JOIN_COVERAGE`` (:func:`grown_model`; j itself never joins). Every copy is
placed by its ground-truth pose, so this bounds registering j against a model built from
correctly posed copies.

    OPENBLAS_NUM_THREADS=1 ../.venv/bin/python study_overlap_paths.py DATASET [DATASET ...] \
        [--threshold 0.3 0.2] [--max-pairs-per-image 20] [--coverage]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from binsim.bop.models import DatasetModels
from binsim.bop.reader import BopScene, scene_ids
from binsim.eval.params import PRENCH_HARD_BELOW
from binsim.eval.prench import depth_tolerance, observed_samples, overlap_iou
from binsim.runner.problems import image_problems


def overlap_matrix(observed: np.ndarray) -> np.ndarray:
    """(N, N) pairwise overlaps of N instances' observed-sample sets (N, n) bool; 1 on the diagonal."""
    n = len(observed)
    overlaps = np.ones((n, n))
    for i in range(n):
        for j in range(i + 1, n):
            overlaps[i, j] = overlaps[j, i] = overlap_iou(observed[i], observed[j])
    return overlaps


#: A copy joins the model when it overlaps the anchor by this much (PRENCH "medium" or easier).
SEED_OVERLAP = PRENCH_HARD_BELOW
#: ... or, later, when the model already covers this share of its own observed surface.
JOIN_COVERAGE = 0.5


def coverage(observed: np.ndarray, model: np.ndarray) -> float:
    """Share of one instance's observed samples (n,) bool that the model's samples (n,) bool hold (0 if none observed)."""
    return float((observed & model).sum() / max(observed.sum(), 1))


def grown_model(observed: np.ndarray, anchor: int, instance: int, overlaps: np.ndarray):
    """The model samples (n,) bool of the anchor and the other copies that join it, seeded and grown, for one pair.

    The seeded model joins every copy that overlaps the anchor by :data:`SEED_OVERLAP`; the grown
    one then joins, round by round until none joins, every copy that the model covers by
    :data:`JOIN_COVERAGE`. The pair's own ``instance`` never joins.

    Parameters
    ----------
    observed : (N, n) bool
        Observed model samples per instance.
    anchor, instance : int
        The pair (indices into ``observed``).
    overlaps : (N, N) float
        :func:`overlap_matrix` of ``observed``.

    Returns
    -------
    seeded, grown : (n,) bool
    """
    members = overlaps[anchor] >= SEED_OVERLAP
    members[instance] = False
    seeded = grown = observed[members].any(axis=0)
    candidates = np.ones(len(observed), dtype=bool)
    candidates[instance] = False
    while True:
        joining = candidates & ~members & np.array([coverage(o, grown) >= JOIN_COVERAGE for o in observed])
        if not joining.any():
            return seeded, grown
        members |= joining
        grown = grown | observed[joining].any(axis=0)


def widest_paths(overlaps: np.ndarray) -> np.ndarray:
    """(N, N) the largest bottleneck overlap over all chains between two instances (Floyd-Warshall)."""
    widest = overlaps.copy()
    for k in range(len(widest)):
        widest = np.maximum(widest, np.minimum(widest[:, k:k + 1], widest[k:k + 1, :]))
    return widest


def pair_paths(dataset: Path, max_pairs: int) -> np.ndarray:
    """(P, 6) per anchor pair: direct overlap, best path through one other instance, best chain; and the
    share of j's observed samples that the anchor, the seeded and the grown model (:func:`grown_model`) hold."""
    models = DatasetModels(dataset)
    rows = []
    for scene_id in scene_ids(dataset, "test"):
        scene = BopScene(dataset, "test", scene_id)
        for im_id in scene.image_ids():
            obs, entries = image_problems(scene, im_id, models=models)
            for entry in entries:
                model = models[entry["obj_id"]]
                gt_ids = list(entry["gt_ids"])
                tolerance = depth_tolerance(model.diameter_m)
                observed = np.stack([
                    observed_samples(model.samples.samples_m, obs.poses[g], obs.K, obs.masks_visib[g], obs.depth_m,
                                     depth_tol_m=tolerance)
                    for g in gt_ids
                ])
                overlaps = overlap_matrix(observed)
                widest = widest_paths(overlaps)
                a = gt_ids.index(entry["anchor"])
                for pair in entry["pairs"][:max_pairs]:
                    j = gt_ids.index(pair["gt_id"])
                    seeded, grown = grown_model(observed, a, j, overlaps)
                    relayed = max([min(overlaps[a, c], overlaps[c, j]) for c in range(len(gt_ids)) if c not in (a, j)],
                                  default=0.0)
                    rows.append((overlaps[a, j], max(overlaps[a, j], relayed), widest[a, j],
                                 *(coverage(observed[j], surface) for surface in (observed[a], seeded, grown))))
    return np.array(rows).reshape(-1, 6)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("datasets", nargs="+", type=Path)
    parser.add_argument("--threshold", nargs="+", type=float, default=[0.3])
    parser.add_argument("--max-pairs-per-image", type=int, default=1000)
    parser.add_argument("--coverage", action="store_true",
                        help="also print the share of pairs whose surface a model from the other copies covers")
    args = parser.parse_args(argv)
    print("| dataset | pairs | threshold | direct | one relay | any chain |")
    print("|---|---|---|---|---|---|")
    tables = []
    for dataset in args.datasets:
        paths = pair_paths(dataset, args.max_pairs_per_image)
        tables.append((dataset.name, paths))
        for threshold in args.threshold:
            shares = " | ".join(f"{100 * np.mean(paths[:, k] >= threshold):.1f} %" for k in range(3))
            print(f"| {dataset.name} | {len(paths)} | {threshold} | {shares} |", flush=True)
    if args.coverage:
        print(f"\nShare of pairs whose instance shows at least {JOIN_COVERAGE:.0%} of its observed surface to the model")
        print("| dataset | pairs | overlap with the anchor | anchor | + copies overlapping it | grown |")
        print("|---|---|---|---|---|---|")
        for name, paths in tables:
            for label, rows in (("all", paths), (f"< {PRENCH_HARD_BELOW} (hard)", paths[paths[:, 0] < PRENCH_HARD_BELOW]),
                                ("< 0.1", paths[paths[:, 0] < 0.1])):
                shares = " | ".join(f"{100 * np.mean(rows[:, k] >= JOIN_COVERAGE):.1f} %" if len(rows) else "-"
                                    for k in range(3, 6))
                print(f"| {name} | {len(rows)} | {label} | {shares} |")


if __name__ == "__main__":
    main()
