"""best_rotation (one GEMM per rotation) against its einsum form on every PRENCH problem of datasets:
do they choose the same crop rotation, and by what margin?

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/check_best_rotation.py DATASET[:SCENE,SCENE...] ...

For every PRENCH entry (GT masks), prose's defaults lift and sample the instances and run the
appearance stage; at each instance's rotation search the scores are also computed by
``np.einsum("nc,rmc->rnm")`` (the form before 2026-12-24). Prints per dataset: instances searched,
choices that differ and the smallest margin between the best and second-best einsum score.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

from binsim.runner.method_problems import gt_problem
from machine import describe_machine
from probe_sync_iterations import problems
from prose import ProseConfig, ProseEstimator, frontend
from prose.features import appearance
from prose.plugin import observation_of


def einsum_scores(reference: np.ndarray, candidates: np.ndarray) -> np.ndarray:
    """The rotation scores as einsum computed them, (R,) float32."""
    ref = reference / np.maximum(np.linalg.norm(reference, axis=1, keepdims=True), 1e-12)
    cand = candidates / np.maximum(np.linalg.norm(candidates, axis=2, keepdims=True), 1e-12)
    return np.einsum("nc,rmc->rnm", ref, cand).max(axis=2).mean(axis=1)


def main(argv=None) -> int:
    specs = sys.argv[1:] if argv is None else argv
    if not specs:
        print(__doc__, file=sys.stderr)
        return 2
    print(describe_machine(("numpy", "onnxruntime")), flush=True)
    searches: list[tuple[int, int, float]] = []  # (chosen, einsum's choice, einsum's margin)

    def checked(reference, candidates):
        chosen = appearance.best_rotation(reference, candidates)
        scores = einsum_scores(reference, candidates)
        ranked = np.sort(scores)
        searches.append((chosen, int(np.argmax(scores)), float(ranked[-1] - ranked[-2])))
        return chosen

    frontend.best_rotation = checked
    # the defaults' front end up to the appearance features (no geometry: nothing here needs it)
    config = dataclasses.replace(ProseConfig(), features="appearance")
    vit = ProseEstimator(config, threads=1).appearance_model()
    for spec in specs:
        path, _, listed = spec.partition(":")
        dataset = Path(path)
        scenes = [int(s) for s in listed.split(",")] if listed else None
        t0, first = time.perf_counter(), len(searches)
        for *_, obs, entry, _model in problems(dataset, scenes=scenes):
            frame = observation_of(gt_problem(obs, entry).method_input)
            try:
                frontend.frame_features(frame, config, vit=vit)
            except ValueError:
                continue  # fewer than two instances with enough points: no rotation search either
        mine = searches[first:]
        print(f"{dataset.name}: {len(mine)} instances searched, {sum(a != b for a, b, _ in mine)} choices differ, "
              f"smallest margin {min((m for *_, m in mine), default=float('nan')):.2e}, "
              f"{time.perf_counter() - t0:.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
