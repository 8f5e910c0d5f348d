"""Seconds per estimate of ``binsim score`` (``score_results``) on N estimates, per worker count, with and without VSD.

The estimates are the GT poses of the dataset's targets (visib_fract >= 0.1), each moved by a
seeded random rotation of up to 10 degrees and translation of up to 10 mm, taken image after
image until N are collected (the targets file is cut to those images, so every estimate is
scored). Writes the CSV next to the timings and prints one line per (N, workers, VSD).

Usage: .venv/bin/python benchmarks/bench_score.py DATASET --estimates 1000 5000 [--workers 1 2] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import describe_machine  # noqa: E402

from binsim.bop.reader import BopScene, load_json  # noqa: E402
from binsim.bop.results_csv import Estimate, format_results_csv  # noqa: E402
from binsim.runner.score_csv import score_results  # noqa: E402


def perturbed_targets(dataset: Path, n: int, *, rng: np.random.Generator) -> tuple[list[Estimate], list[dict]]:
    """N perturbed GT estimates of whole images' targets, and the targets of those images."""
    estimates, targets, scenes = [], [], {}
    for target in load_json(dataset / "test_targets_bop19.json"):
        if len(estimates) >= n:
            break
        scene = scenes.setdefault(target["scene_id"], BopScene(dataset, "test", target["scene_id"]))
        truth = scene.ground_truth(target["im_id"])
        gt_ids = [g for g, o in enumerate(truth.obj_ids) if o == target["obj_id"]]
        best = sorted(gt_ids, key=lambda g: -truth.visib_fract[g])[: target["inst_count"]]
        for g in best:
            pose = truth.poses[g].copy()
            pose[:3, :3] = Rotation.from_rotvec(rng.normal(size=3) * np.radians(5)).as_matrix() @ pose[:3, :3]
            pose[:3, 3] += rng.uniform(-0.01, 0.01, 3)
            estimates.append(Estimate(target["scene_id"], target["im_id"], target["obj_id"], float(rng.uniform()), pose, 1.0))
        targets.append(target)
    return estimates, targets


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dataset", type=Path)
    parser.add_argument("--estimates", type=int, nargs="+", default=[1000])
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--out", type=Path, default=Path("out/bench_score"))
    args = parser.parse_args()
    print(describe_machine(("numpy", "open3d-cpu")))
    args.out.mkdir(parents=True, exist_ok=True)
    print(f"{'estimates':>9s} {'workers':>7s} {'vsd':>5s} {'seconds':>9s} {'s/estimate':>10s} {'AR':>7s}", flush=True)
    for n in args.estimates:
        estimates, targets = perturbed_targets(args.dataset, n, rng=np.random.default_rng(0))
        csv_path = args.out / f"bench_{args.dataset.name.replace('_', '')}-test.csv"
        csv_path.write_text(format_results_csv(estimates))
        targets_path = args.out / f"targets_{n}.json"
        targets_path.write_text(json.dumps(targets))
        for vsd in (False, True):
            for workers in args.workers:
                start = time.perf_counter()
                scores = score_results(args.dataset, "test", estimates, targets_path=targets_path, vsd=vsd, workers=workers)
                seconds = time.perf_counter() - start
                print(f"{len(estimates):9d} {workers:7d} {str(vsd):>5s} {seconds:9.1f} {seconds / len(estimates):10.4f} "
                      f"{100 * scores['AR']:7.2f}", flush=True)


if __name__ == "__main__":
    main()
