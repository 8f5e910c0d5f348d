"""The synchroniser's readout after t iterations, on the PRENCH problems of a dataset: how many of the
anchor's matches are right, against the coarse matches Pi^0.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/probe_sync_iterations.py DATASET --out OUT \\
        [--images 3] [--entries 1] [--iterations 1 5 10 15 20 25 30 40]

For the first ``--entries`` PRENCH entries of the first ``--images`` images (GT masks), prose's
defaults compute the features and Pi^0 once; then, for every budget t, the
sparse synchroniser runs t iterations from the same seed (a run of t iterations is the first t of
a longer one) and its readout Pi (the row argmax of the anchor's blocks of C*) is scored: matches
right at 0.05 x the diameter (:mod:`binsim.eval.correspondences`), summed over the anchor's pairs,
and the share of Pi equal to Pi^0. Choose with tuning seeds; the held-out sets decide.

Writes ``OUT/sync_iterations.json``, ``OUT/sync_iterations.md`` (the table, also printed) and
``OUT/sync_iterations.png`` (right matches of Pi / of Pi^0 against t, one line per problem;
problems with fewer than 10 right matches in Pi^0 only in the table).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from binsim.bop.models import DatasetModels
from binsim.bop.reader import BopScene, scene_ids
from binsim.eval.correspondences import right_targets
from binsim.eval.params import CORRESPONDENCE_TOL_DIAMETER_FRACTION
from binsim.io.atomic import write_bytes_atomic
from binsim.runner.method_problems import gt_problem
from binsim.runner.problems import image_problems
from machine import describe_machine
from prose.matching import block_offsets, sparse_similarity
from prose.plugin import ProseMethod
from prose.config import ProseConfig
from prose.sync import synchronise


def problems(dataset: Path, *, scenes=None, images: int | None = None, entries: int | None = None):
    """(scene id, image id, observation, PRENCH entry, object model) of a dataset's test split: the
    first ``entries`` entries (default all) of the first ``images`` images (default all) of ``scenes``
    (default all)."""
    models = DatasetModels(dataset)
    seen = 0
    for scene_id in scene_ids(dataset, "test") if scenes is None else scenes:
        scene = BopScene(dataset, "test", scene_id)
        for im_id in scene.image_ids():
            if seen == images:
                return
            seen += 1
            obs, found = image_problems(scene, im_id, models=models)
            for entry in found[:entries]:
                yield scene_id, im_id, obs, entry, models[entry["obj_id"]]


def readout_scores(frame, S, coarse, right, config: ProseConfig, iterations: int) -> dict:
    """Right matches of Pi after ``iterations``, and Pi's share equal to Pi^0
    (``S``: the frame's similarity matrix)."""
    instances = tuple(sorted(frame.samples))
    result = synchronise(S, block_offsets([len(frame.samples[i]) for i in instances]), solver="sparse",
                         alpha=config.alpha, lambda_=config.lambda_, max_iterations=iterations, tol=config.sync_tol,
                         mu=config.sync_mu, rank=config.sync_rank, threads=1,
                         rng=np.random.default_rng([config.seed, 0]))
    a = instances.index(frame.anchor)
    n_right = n_same = n_rows = 0
    for j, pi0 in coarse.items():
        pi = result.correspondences(a, instances.index(j))
        n_right += int(np.count_nonzero(right[j][pi.source, pi.target]))
        target = dict(zip(pi.source.tolist(), pi.target.tolist()))
        n_same += sum(target.get(s) == t for s, t in zip(pi0.source.tolist(), pi0.target.tolist()))
        n_rows += len(pi0)
    return {"right": n_right, "same_as_coarse": n_same / max(n_rows, 1), "iterations_run": result.iterations}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("dataset", type=Path)
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--images", type=int, default=3)
    parser.add_argument("--entries", type=int, default=1)
    parser.add_argument("--iterations", type=int, nargs="+", default=[1, 5, 10, 15, 20, 25, 30, 40])
    args = parser.parse_args(argv)
    print(describe_machine(("numpy", "scipy", "numba", "onnxruntime")), flush=True)
    method = ProseMethod("prose", ProseConfig())
    config = method.config
    rows = []
    for scene_id, im_id, obs, entry, model in problems(args.dataset, images=args.images, entries=args.entries):
        t0 = time.perf_counter()
        frame, matches = method.shared_work(gt_problem(obs, entry).method_input)
        gt_ids = list(entry["gt_ids"])
        pose = {i: obs.poses[gt_ids[i]] for i in frame.samples}
        tol_m = CORRESPONDENCE_TOL_DIAMETER_FRACTION * model.diameter_m
        right = {j: right_targets(frame.samples[frame.anchor], frame.samples[j], pose[frame.anchor], pose[j],
                                  model.eval_model.symmetries, tol_m=tol_m) for j in matches.coarse}
        coarse_right = sum(int(np.count_nonzero(right[j][c.source, c.target])) for j, c in matches.coarse.items())
        with threadpool_limits(limits=1, user_api="blas"):
            S = sparse_similarity([frame.features[i] for i in sorted(frame.samples)])
        row = {"scene_id": scene_id, "im_id": im_id, "instances": len(frame.samples), "coarse_right": coarse_right,
               "runs": {str(t): readout_scores(frame, S, matches.coarse, right, config, t) for t in args.iterations}}
        rows.append(row)
        print(f"scene {scene_id} image {im_id}: {len(frame.samples)} instances, {time.perf_counter() - t0:.0f} s", flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    write_bytes_atomic(args.out / "sync_iterations.json", json.dumps(rows, indent=1).encode())
    table = markdown(rows, args.iterations)
    write_bytes_atomic(args.out / "sync_iterations.md", table.encode())
    plot(rows, args.iterations, args.out / "sync_iterations.png")
    print(table)
    return 0


def markdown(rows, iterations) -> str:
    """Right matches of Pi per problem and t (Pi^0's beside), and the share of Pi equal to Pi^0."""
    lines = ["| image | N | " + " | ".join(f"t = {t}" for t in iterations) + " | Pi^0 |",
             "|" + " --- |" * (len(iterations) + 3)]
    for row in rows:
        cells = [f"{row['runs'][str(t)]['right']} ({row['runs'][str(t)]['same_as_coarse']:.2f})" for t in iterations]
        lines.append(f"| {row['scene_id']}/{row['im_id']} | {row['instances']} | " + " | ".join(cells)
                     + f" | {row['coarse_right']} |")
    return "\n".join(lines) + "\n\nCells: right matches of Pi summed over the anchor's pairs (share of Pi equal to Pi^0).\n"


#: Problems whose Pi^0 has fewer right matches are left out of the plot (their ratios swing by 2-3x).
PLOT_MIN_RIGHT = 10


def plot(rows, iterations, path: Path) -> None:
    """Right matches of Pi / of Pi^0 against t: one line per problem with >= PLOT_MIN_RIGHT right in Pi^0."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=120)
    for row in rows:
        if row["coarse_right"] >= PLOT_MIN_RIGHT:
            ratio = [row["runs"][str(t)]["right"] / row["coarse_right"] for t in iterations]
            ax.plot(iterations, ratio, marker="o", ms=3, label=f"{row['scene_id']}/{row['im_id']} (N = {row['instances']})")
    ax.axhline(1.0, color="0.5", lw=0.8)
    ax.set_xlabel("sync iterations t")
    ax.set_ylabel("right matches of Pi / of Pi^0")
    ax.set_title(f"Readout Pi against Pi^0 (problems with >= {PLOT_MIN_RIGHT} right in Pi^0)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
