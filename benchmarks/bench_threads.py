"""PROSE on 1 and on 2 threads side by side: seconds per stage, and the same output bits.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_threads.py [--counts 10 30] [--repeats 3]
        [--threads 1 2] [--config default|paper] [--set FIELD=VALUE ...]

The thread count is ``ProseEstimator(config, threads=K)``, what ``prose estimate --threads K``
gives (its default is every usable core): onnxruntime's intra-op threads, the synchroniser's row
chunks and the registration's pairs (docs/reproducibility.md). For each count N, the frame of
``bench_prose.py`` (N textured boxes, 1280 x 960, f = 1000 px) is estimated by one estimator
per thread count, alternately (``--repeats`` rounds after a 2-instance warm-up of each), and
every estimate's poses, inliers and synchronised C* are checked to be the same bytes as the
first count's. Prints, per N and stage, the median wall seconds at each count and their ratio,
with the process CPU seconds of the estimate (all threads). Run it on a quiet machine: the
second thread is only faster when a second core is free.
"""

from __future__ import annotations

import argparse
import hashlib
import statistics
import sys
import time

import numpy as np
import yaml

from bench_prose import frame
from machine import describe_machine

STAGES = ("appearance", "geometry", "matching", "sync", "registration", "total")


def output_digest(est) -> str:
    """SHA-256 of an estimate's poses, inliers and sync state (what must not depend on the thread count)."""
    h = hashlib.sha256()
    for p in est.poses:
        h.update(np.int64([p.instance, p.inliers]).tobytes() + np.ascontiguousarray(p.T).tobytes())
    sync = est.diagnostics.sync
    if sync is not None:  # the sparse MatchALS's C*, or the spectral solver's eigenvectors
        state = (sync.C.data, sync.C.indices, sync.C.indptr) if hasattr(sync, "C") else (sync.U,)
        h.update(b"".join(np.ascontiguousarray(a).tobytes() for a in state))
    return h.hexdigest()


def measure(n: int, thread_counts: list[int], repeats: int, preset: str, overrides: dict | None = None) -> dict:
    """Per thread count, the stage seconds and CPU seconds of ``repeats`` estimates of the N-box frame
    (the preset's ``ProseConfig`` with ``overrides`` replaced)."""
    import dataclasses

    import prose
    from prose.testing import frames as synth

    config = prose.ProseConfig.paper() if preset == "paper" else prose.ProseConfig()
    unknown = sorted(set(overrides or {}) - {f.name for f in dataclasses.fields(config)})
    if unknown:
        raise SystemExit(f"--set: no ProseConfig field {', '.join(unknown)}")
    config = dataclasses.replace(config, **(overrides or {}))
    estimators = {t: prose.ProseEstimator(config, threads=t) for t in thread_counts}
    for estimator in estimators.values():
        estimator.estimate(frame(synth, 2)[0])  # warm-up: models, compiled kernels
    obs = frame(synth, n)[0]
    seconds = {t: {key: [] for key in (*STAGES, "cpu")} for t in thread_counts}
    digests = set()
    for _ in range(repeats):
        for t, estimator in estimators.items():
            cpu = time.process_time()
            est = estimator.estimate(obs)
            seconds[t]["cpu"].append(time.process_time() - cpu)
            for key in STAGES:
                seconds[t][key].append(est.timings[key])
            digests.add(output_digest(est))
    if len(digests) != 1:
        raise SystemExit(f"N={n}: the estimates differ between thread counts ({len(digests)} distinct outputs)")
    return {t: {key: statistics.median(v) for key, v in by_key.items()} for t, by_key in seconds.items()}


def table(n: int, result: dict) -> str:
    """Markdown rows N | stage | seconds per thread count | ratio of the first count to the last."""
    counts = list(result)
    lines = []
    for key in (*STAGES, "cpu"):
        cells = " | ".join(f"{result[t][key]:.2f}" for t in counts)
        ratio = result[counts[0]][key] / max(result[counts[-1]][key], 1e-9)
        lines.append(f"| {n} | {key} | {cells} | {ratio:.2f}x |")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--counts", type=int, nargs="+", default=[10, 30])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--config", choices=("default", "paper"), default="default")
    parser.add_argument("--set", nargs="+", default=[], metavar="FIELD=VALUE",
                        help="ProseConfig fields to override (values read as YAML), e.g. vit_precision=int8")
    args = parser.parse_args(argv)
    overrides = {}
    for item in args.set:
        field, sep, value = item.partition("=")
        if not sep:
            parser.error(f"--set takes FIELD=VALUE; got {item!r}")
        overrides[field] = yaml.safe_load(value)
    if any(t < 1 for t in args.threads) or len(set(args.threads)) != len(args.threads):
        parser.error(f"--threads must be distinct integers >= 1; got {args.threads}")
    print(describe_machine(("numpy", "onnxruntime", "open3d-cpu", "numba")))
    print(f"settings: {vars(args)}")
    counts = " | ".join(f"{t} thread(s) s" for t in args.threads)
    print(f"\n| N | stage | {counts} | {args.threads[0]} / {args.threads[-1]} |")
    print("| --- | --- |" + " ---: |" * (len(args.threads) + 1))
    for n in args.counts:
        print(table(n, measure(n, args.threads, args.repeats, args.config, overrides)), flush=True)
    print("\n(outputs identical at every thread count: checked)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
