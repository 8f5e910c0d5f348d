"""PROSE's registration stage (RANSAC + view verification) of this checkout against a git revision's, side by side.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_registration.py --base REV
        [--counts 10 30] [--repeats 3 1] [--dataset BOP_DIR --scenes 0 1]

For each instance count N: the benchmark frame of ``bench_prose.py`` (N synthetic boxes,
1280x960, default ``ProseConfig``), or with ``--dataset`` the first image of each of ``--scenes``
of a BOP dataset (its first anchor entry, ground-truth masks, e.g. a ``binsim generate`` folder);
its features, matches and synchronisation computed once by this checkout; then the registration alone (``prose.backend.poses_from_matches`` with the
sync's result handed back, so that only registration runs) by REV's ``prose`` package
(extracted with ``git archive`` into a temporary folder and imported under another name) and by
this checkout's, alternately (REV first in even repeats), on the same frame and matches.
Prints the stage's wall seconds (``timings["registration"]``) and CPU seconds
(``time.process_time``, steadier on a shared machine) of every run, their medians and the ratio
REV / this, and whether the two give the same poses and inliers bit for bit. The first
registration of each side (numba kernels loaded, caches warmed) runs before the timed ones.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path
from unittest import mock

import numpy as np

from bench_prose import frame

BASE_PACKAGE = "prose_base"


def import_revision(rev: str, folder: Path):
    """REV's ``prose`` package, extracted into ``folder`` and imported as :data:`BASE_PACKAGE`:
    its ``backend`` and ``verification`` modules."""
    root = Path(__file__).resolve().parent.parent
    archive = folder / "prose.tar"
    subprocess.run(["git", "-C", str(root), "archive", "-o", str(archive), rev, "prose"], check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(folder, filter="data")
    (folder / "prose").rename(folder / BASE_PACKAGE)
    sys.path.insert(0, str(folder))
    return importlib.import_module(f"{BASE_PACKAGE}.backend"), importlib.import_module(f"{BASE_PACKAGE}.verification")


@dataclasses.dataclass(frozen=True)
class Problem:
    """One frame's inputs to registration: samples, features, clouds, matches, the sync's result and the observation."""

    samples: dict
    features: dict
    clouds: dict
    matches: object
    sync: object
    obs: object


def problem(obs) -> Problem:
    """An observation's inputs to registration, up to the sync, by this checkout."""
    import prose
    from prose.pipeline import frame_matches

    estimator = prose.ProseEstimator(prose.ProseConfig())
    features = estimator.frame_features(obs)
    matches = frame_matches(features)
    sync = estimator.estimate_from_features(features, matches=matches).diagnostics.sync
    return Problem(features.samples, features.features, features.clouds, matches, sync, obs)


def synthetic_frames(counts: list[int]):
    """(label, observation) of the benchmark frame at each instance count."""
    from prose.testing import frames as synth

    for n in counts:
        yield f"N={n}", frame(synth, n)[0]


def dataset_frames(dataset: Path, scenes: list[int]):
    """(label, observation) of the first image of each scene: its first anchor entry's instances, ground-truth masks."""
    from binsim.runner.method_problems import gt_problem
    from probe_sync_iterations import problems
    from prose.plugin import observation_of

    for scene in scenes:
        for scene_id, im_id, obs, entry, _ in problems(dataset, scenes=[scene], images=1, entries=1):
            given = gt_problem(obs, entry).method_input
            yield f"scene {scene_id} image {im_id} (N={len(given.masks)})", observation_of(given)


def register(backend, verification, p: Problem):
    """``backend.poses_from_matches`` on ``p`` with the sync replaced by its known result: (wall s, CPU s, estimate)."""
    view = verification.FrameView.from_masks(p.obs.depth, p.obs.K, p.obs.masks, image=p.obs.image)
    config = backend.ProseConfig()
    with mock.patch.object(backend, "sparse_similarity", lambda *args: None), \
            mock.patch.object(backend, "_synchronise", lambda *args: p.sync):
        cpu = time.process_time()
        est = backend.poses_from_matches(p.samples, p.features, p.matches, config, clouds=p.clouds, view=view)
        return est.timings["registration"], time.process_time() - cpu, est


def same_result(a, b) -> bool:
    """Whether two estimates have the same poses, inlier counts and inlier sets, bit for bit."""
    if [p.instance for p in a.poses] != [p.instance for p in b.poses]:
        return False
    inliers_a, inliers_b = a.diagnostics.registration_inliers, b.diagnostics.registration_inliers
    return all(np.array_equal(p.T, q.T) and p.inliers == q.inliers for p, q in zip(a.poses, b.poses)) and all(
        np.array_equal(inliers_a[j].source, inliers_b[j].source) and np.array_equal(inliers_a[j].target, inliers_b[j].target)
        for j in inliers_a
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--base", required=True, help="git revision to compare with")
    parser.add_argument("--counts", type=int, nargs="+", default=[10, 30])
    parser.add_argument("--repeats", type=int, nargs="+", default=[3, 1], help="timed runs per side, per frame")
    parser.add_argument("--dataset", type=Path, help="a BOP dataset whose images to use instead of the synthetic frames")
    parser.add_argument("--scenes", type=int, nargs="+", default=[0], help="with --dataset: the scenes (first image of each)")
    args = parser.parse_args(argv)
    count = len(args.scenes) if args.dataset else len(args.counts)
    if len(args.repeats) == 1:
        args.repeats = args.repeats * count
    if len(args.repeats) != count:
        raise SystemExit(f"--repeats needs one value per frame ({count}) or one for all; got {len(args.repeats)}")
    from prose import backend, verification

    frames = dataset_frames(args.dataset, args.scenes) if args.dataset else synthetic_frames(args.counts)
    with tempfile.TemporaryDirectory() as folder:
        sides = {args.base: import_revision(args.base, Path(folder)), "this": (backend, verification)}
        for (label, obs), repeats in zip(frames, args.repeats):
            p = problem(obs)
            results = {side: register(*modules, p)[2] for side, modules in sides.items()}  # warm-up
            wall, cpu = {side: [] for side in sides}, {side: [] for side in sides}
            for r in range(repeats):
                for side in (list(sides) if r % 2 == 0 else list(sides)[::-1]):
                    w, c, results[side] = register(*sides[side], p)
                    wall[side].append(w)
                    cpu[side].append(c)
                    print(f"{label} run {r} {side}: registration {w:.2f} s wall, {c:.2f} s CPU", flush=True)
            for side in sides:
                print(f"{label} {side}: median {statistics.median(wall[side]):.2f} s wall, "
                      f"{statistics.median(cpu[side]):.2f} s CPU ({repeats} runs)")
            ratio_wall = statistics.median(wall[args.base]) / statistics.median(wall["this"])
            ratio_cpu = statistics.median(cpu[args.base]) / statistics.median(cpu["this"])
            print(f"{label} {args.base} / this: {ratio_wall:.2f}x wall, {ratio_cpu:.2f}x CPU; "
                  f"same poses and inliers bit for bit: {same_result(*results.values())}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
