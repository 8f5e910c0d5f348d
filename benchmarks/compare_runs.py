"""Two evaluations of one dataset side by side: AR and ADD(S) of each, the paired differences with their intervals.

    .venv/bin/python benchmarks/compare_runs.py BEFORE_RUN AFTER_RUN [BEFORE_RUN AFTER_RUN ...] \\
        [--names before after] [--no-vsd] [--pooled] [--stages STAGE ...] [--precision STAGE ...]

Each argument is a run folder of ``binsim eval`` (or of ``study_prose_accuracy.py``'s
``OUT/<dataset>/<variant>/``) holding ``records.jsonl``, and they come in (before, after) pairs of
the same dataset. Per pair of runs: the pairs both scored, BOP AR = mean(AR_VSD, AR_MSSD,
AR_MSPD) of each (``--no-vsd`` or records without VSD: AR (MSSD+MSPD)/2), the difference
after - before with a 95 % bootstrap interval that resamples whole images (paired: the same
pairs on both sides), and the median seconds per image of each, in all and in the stages of ``--stages`` (the
records' ``timings_s``; default sync and registration). A second row gives the same for ADD(S)
accuracy (ADI for symmetric objects, ADD otherwise, right below 0.1 x the diameter; an unestimated
pair is wrong). "holds" is yes when the interval of the difference contains 0 or lies above it,
the adoption rule of a faster default, which both metrics must pass. With ``--pooled``, the
difference of each metric over all the pairs together follows (its interval resamples the images of
every set): a small loss on every set shows there when no single set's interval excludes 0.
``--precision appearance ...`` adds a row per stage for the share of right correspondences of
that stage (the records' ``correspondences``, e.g. to judge a change of the features).
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
from pathlib import Path

import numpy as np

from binsim.eval.scoring import correct_adds
from binsim.runner.records import read_records
from binsim.study.stats import bootstrap_mean, image_of, paired_differences, pair_scores
from sim_to_real import BOOTSTRAP_SAMPLES, BOOTSTRAP_SEED
from study_prose_accuracy import seconds_per_image


def scores_by_pair(records, *, vsd: bool, precision=()) -> dict[str, dict]:
    """Metric ("BOP" or "(MSSD+MSPD)/2", "ADD(S)", and "precision STAGE" for each of ``precision``) ->
    pair key -> the pair's score in [0, 1] (:func:`binsim.study.stats.pair_scores`;
    :func:`binsim.eval.scoring.correct_adds`; the share of right matches of that stage, from the
    records' ``correspondences``, pairs without it left out)."""
    targets = [r.target() for r in records]
    keys = [r.key for r in records]
    scores = {"BOP" if vsd else "(MSSD+MSPD)/2": dict(zip(keys, map(float, pair_scores(targets, vsd=vsd)))),
              "ADD(S)": dict(zip(keys, map(float, correct_adds(targets))))}
    for stage in precision:
        scores[f"precision {stage}"] = {r.key: float(r.correspondences[stage].precision) for r in records
                                        if stage in r.correspondences and math.isfinite(r.correspondences[stage].precision)}
    return scores


def compare(before_dir: Path, after_dir: Path, *, vsd: bool, stages=(), precision=()) -> dict:
    """The figures of one (before, after) pair of run folders (module docstring): per metric, the
    paired differences and their interval; the seconds per image."""
    before, after = (read_records(Path(d) / "records.jsonl") for d in (before_dir, after_dir))
    vsd = vsd and all(r.errors.vsd is not None for r in before + after)
    a, b = scores_by_pair(after, vsd=vsd, precision=precision), scores_by_pair(before, vsd=vsd, precision=precision)
    metrics = {}
    for metric in a:
        keys, diff = paired_differences(a[metric], b[metric])
        if not keys:
            raise SystemExit(f"error: {before_dir} and {after_dir} share no pair with {metric}")
        interval = bootstrap_mean(diff, groups=[image_of(k) for k in keys], samples=BOOTSTRAP_SAMPLES, rng=BOOTSTRAP_SEED)
        metrics[metric] = {
            "keys": keys, "differences": diff,
            "before": 100 * statistics.fmean(b[metric][k] for k in keys),
            "after": 100 * statistics.fmean(a[metric][k] for k in keys),
            "diff": 100 * interval.value, "low": 100 * interval.low, "high": 100 * interval.high,
        }
    keys = metrics["ADD(S)"]["keys"]
    return {
        "metrics": metrics, "pairs": len(keys), "images": len({image_of(k) for k in keys}),
        "s_before": seconds_per_image(before), "s_after": seconds_per_image(after),
        "stages": {stage: (seconds_per_image(before, stage), seconds_per_image(after, stage)) for stage in stages},
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", type=Path, nargs="+", help="(before, after) pairs of run folders")
    parser.add_argument("--names", nargs=2, default=["before", "after"], metavar=("BEFORE", "AFTER"))
    parser.add_argument("--no-vsd", action="store_true", help="AR (MSSD+MSPD)/2 even where the records have VSD")
    parser.add_argument("--pooled", action="store_true",
                        help="also the difference over the pairs of every pair of runs together")
    parser.add_argument("--stages", nargs="*", default=["sync", "registration"],
                        help="stages of the records' timings_s whose seconds per image are shown too")
    parser.add_argument("--precision", nargs="*", default=[], metavar="STAGE",
                        help="also the paired difference of the correspondence precision of these stages "
                             "(the records' correspondences: appearance, geometry, coarse, sync, ...)")
    args = parser.parse_args(argv)
    if len(args.runs) % 2:
        parser.error(f"runs come in (before, after) pairs; got {len(args.runs)} folders")
    b, a = args.names
    columns = "".join(f" {stage} s {b} | {a} |" for stage in args.stages)
    print(f"| runs | pairs (images) | metric | {b} | {a} | {a} - {b} [95 %] | holds | s / image {b} | {a} |{columns}")
    print("|---|---|---|---|---|---|---|---|---|" + "---|---|" * len(args.stages))
    pooled_groups, pooled_diff = {}, {}
    for index, (before_dir, after_dir) in enumerate(zip(args.runs[::2], args.runs[1::2])):
        for d in (before_dir, after_dir):
            if not (d / "records.jsonl").is_file():
                print(f"error: {d}: no records.jsonl (a run folder of binsim eval is expected)", file=sys.stderr)
                return 2
        r = compare(before_dir, after_dir, vsd=not args.no_vsd, stages=args.stages, precision=args.precision)
        stage_cells = "".join(f" {x:.2f} | {y:.2f} |" for x, y in r["stages"].values())
        for metric, m in r["metrics"].items():
            # pool by metric kind, so that a BOP AR and an AR without VSD are not mixed under one name
            pooled = "AR" if metric in ("BOP", "(MSSD+MSPD)/2") else metric
            pooled_diff.setdefault(pooled, []).append(m["differences"])
            pooled_groups.setdefault(pooled, []).extend((index, *image_of(k)) for k in m["keys"])
            print(f"| {before_dir} vs {after_dir} | {r['pairs']} ({r['images']}) | {metric} "
                  f"| {m['before']:.1f} | {m['after']:.1f} | {m['diff']:+.1f} [{m['low']:+.1f}, {m['high']:+.1f}] "
                  f"| {'yes' if m['high'] >= 0 else 'no'} | {r['s_before']:.1f} | {r['s_after']:.1f} |{stage_cells}")
    runs = len(args.runs) // 2
    if args.pooled and runs > 1:
        print()
        for metric, parts in pooled_diff.items():
            diff = np.concatenate(parts)
            groups = pooled_groups[metric]
            interval = bootstrap_mean(diff, groups=groups, samples=BOOTSTRAP_SAMPLES, rng=BOOTSTRAP_SEED)
            print(f"pooled {metric} over the {runs} pairs of runs: {len(diff)} pairs ({len(set(groups))} images), "
                  f"{a} - {b} = {100 * interval.value:+.2f} [{100 * interval.low:+.2f}, {100 * interval.high:+.2f}] "
                  "(each pair weighted alike; the interval resamples whole images of every set)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
