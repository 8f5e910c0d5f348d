"""Accuracy of PROSE variants: the evaluation of ``binsim eval`` per dataset and variant, and tables of its records.

    .venv/bin/python benchmarks/study_prose_accuracy.py DATASET [DATASET ...] --out OUT \\
        [--variant paper-no-sync defaults-no-sync ...] [--scenes 0 1 2] [--vsd] [--workers 1] [--force]

A variant (table ``VARIANTS``) is a registered method and ProseConfig overrides, passed as that
method's options exactly as a sweep file's ``{name, options}`` entry is. For every dataset and
variant the script runs what ``binsim eval`` runs (:func:`binsim.runner.evaluate.evaluate_dataset`)
into ``OUT/<dataset name>/<variant>/`` (``records.jsonl`` and ``fingerprint.json``). A rerun
resumes: the (scene, method) batches already in a folder are not evaluated again, so a second
run of the same command only reads records. A folder holds one run: scored with and without VSD
are two runs (``--vsd`` needs another ``--out``, or ``--force`` discards the folder's records).
Every figure is computed from the records:

- per-stage correspondence precision, % of the pair's matches right at 0.05 x diameter (the
  stages the method declares: ``appearance``, ``geometry``, ``coarse`` Pi^0, ``sync`` Pi,
  ``registration_input``, ``ransac_inliers``), the chance of random targets for the coarse
  matches' sources and the co-visibility ceiling (:mod:`binsim.eval.correspondences`);
- ``AR (MSSD+MSPD)/2`` = mean(AR_MSSD, AR_MSPD), BOP's AR where it leaves VSD out (XYZ-IBD); with
  ``--vsd`` also ``BOP AR`` = mean(AR_VSD, AR_MSSD, AR_MSPD), the BOP19 AR;
- ADD(S) < 0.1 d, median RE (degrees) and TE (millimetres) over the estimated pairs, median
  seconds per image (the method calls of an image summed);
- the AR per PRENCH difficulty (the pair's overlap with the anchor).

Prints the tables in Markdown and writes them to ``OUT/tables.md``. Choose settings on one set
of seeds and report on another: pass datasets generated with different ``--seed``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections import defaultdict
from pathlib import Path
from typing import Any, Mapping, Sequence

from binsim.cli import USER_ERRORS
from binsim.eval.params import PRENCH_DIFFICULTIES
from binsim.eval.scoring import summarize, summarize_by
from binsim.runner.records import PairRecord
from binsim.runner.evaluate import EvalOptions, evaluate_dataset
from binsim.runner.summaries import correspondence_summary
from machine import describe_machine

#: The view verification of ``prose`` (pose choice by the frame's depth, masks and image, every
#: candidate refined by ICP, 8 turned copies), to add to the paper's most-inliers choice.
VIEW_VERIFICATION = {"verification": "view", "verification_refine_iterations": 20,
                     "verification_photometric_weight": 0.5, "verification_photometric_gate": 0.6,
                     "verification_flips": 8}
#: The pairing distance of the verification's ICP as a share of the object size (the metal recipe).
SIZE_REFINE = {"verification_refine_size_fraction": 0.055}

#: Variant name -> (registered method, ProseConfig overrides). ``paper`` = ``prose-paper``
#: (``ProseConfig.paper()``), ``defaults`` = ``prose``; ``-no-sync`` = the ``-coarse`` method
#: (no synchronisation); ``+...`` = one setting changed on top.
VARIANTS: dict[str, tuple[str, Mapping[str, Any]]] = {
    "paper": ("prose-paper", {}),
    "paper-no-sync": ("prose-paper-coarse", {}),
    "defaults": ("prose", {}),
    "defaults-no-sync": ("prose-coarse", {}),
    # each setting of the defaults alone, on top of the paper's without sync
    "paper-no-sync+fusion-centred": ("prose-paper-coarse", {"fusion": "centred"}),
    "paper-no-sync+rotations-8": ("prose-paper-coarse", {"appearance_rotations": 8}),
    "paper-no-sync+vit-block-6": ("prose-paper-coarse", {"vit_block": 6}),
    "paper-no-sync+match-union": ("prose-paper-coarse", {"match_union": True}),
    "paper-no-sync+view-verification": ("prose-paper-coarse", VIEW_VERIFICATION),
    # the hypotheses of sync before RANSAC on Pi^0 joined them (the paper's hypothesis_sources)
    "defaults+sync-hypotheses-input": ("prose", {"hypothesis_sources": "input"}),
    # MatchALS at rank W (= 400 at the default W) x 40 and 20 iterations, and 2 W x 40 (not adopted: docs/history)
    "defaults+sync-rank-400": ("prose", {"sync_solver": "sparse", "sync_rank": 400}),
    "defaults+sync-rank-400-20-iterations": ("prose", {"sync_solver": "sparse", "sync_rank": 400, "sync_iterations": 20}),
    "defaults+sync-rank-800": ("prose", {"sync_solver": "sparse", "sync_rank": 800}),
    # the defaults with the paper's synchroniser, MatchALS (the defaults before 2026-12-25)
    "defaults+sync-matchals": ("prose", {"sync_solver": "sparse"}),
    # the verification's ICP with every step on every sample (the defaults before 2026-12-25)
    "defaults+icp-all-samples": ("prose", {"verification_refine_full_iterations": 20}),
    "defaults+vit-float32": ("prose", {"vit_precision": "float32"}),
    # bins of small metal parts
    "defaults-no-sync+final-icp": ("prose-coarse", {"icp": True}),
    "defaults-no-sync+size-refine": ("prose-coarse", SIZE_REFINE),
    "defaults-no-sync+final-icp+size-refine": ("prose-coarse", {"icp": True, **SIZE_REFINE}),
}

#: Stages of the precision table (``binsim.methods.base`` match stages), with their column titles.
STAGES = {"appearance": "app", "geometry": "geo", "coarse": "coarse", "sync": "sync",
          "registration_input": "reg in", "ransac_inliers": "inliers"}


def run_variants(dataset: Path, variants: Sequence[str], out: Path, *, scenes: Sequence[int] | None, vsd: bool,
                 workers: int, force: bool) -> dict[str, list[PairRecord]]:
    """The records of each variant on one dataset, evaluated (or resumed) in ``out/<dataset>/<variant>``.

    Variants of distinct methods are evaluated in one run, so that methods which share work
    (``binsim.methods.groups``: prose and prose-coarse share an image's features) do it once;
    a variant whose method an earlier one already uses goes to a later run. The records are
    those of separate runs.
    """
    runs: list[dict[str, str]] = []  # each: method -> variant
    for variant in variants:
        method = VARIANTS[variant][0]
        run = next((r for r in runs if method not in r), None)
        if run is None:
            run = {}
            runs.append(run)
        run[method] = variant
    results = {}
    for run in runs:
        options = EvalOptions(vsd=vsd, method_options={m: dict(VARIANTS[v][1]) for m, v in run.items()})
        folders = {m: out / dataset.name / v for m, v in run.items()}
        records = evaluate_dataset(dataset, list(run), folders, options=options, scenes=scenes, workers=workers,
                                   force=force)
        for method, variant in run.items():
            results[variant] = [r for r in records if r.method == method]
    return {variant: results[variant] for variant in variants}


def seconds_per_image(records: Sequence[PairRecord], stage: str | None = None) -> float | None:
    """Median over images of the seconds of the image's method calls (one per object), summed: the
    calls' ``time_s``, or their ``timings_s[stage]`` (0 where a call has no such stage)."""
    per_image: dict[tuple[int, int], float] = defaultdict(float)
    for record in {r.call: r for r in records}.values():
        per_image[record.image] += record.time_s if stage is None else record.timings_s.get(stage, 0.0)
    return statistics.median(per_image.values()) if per_image else None


def pct(value: float | None) -> str:
    """A fraction as a percentage with one decimal; '-' for None or NaN."""
    return "-" if value is None or value != value else f"{100 * value:.1f}"


def num(value: float | None) -> str:
    """A number with one decimal; '-' for None or NaN."""
    return "-" if value is None or value != value else f"{value:.1f}"


def main_row(dataset: str, variant: str, records: Sequence[PairRecord], vsd: bool) -> str:
    """One row of the main table: precision per stage, chance, ceiling, AR, ADD(S), RE, TE, s / image."""
    precision = correspondence_summary(records)
    stages = {stage["stage"]: stage for stage in precision["stages"]}
    summary = summarize([r.target() for r in records])
    cells = [dataset, variant, VARIANTS[variant][0], str(summary.n_targets),
             *(pct(stages[k]["precision"]) if k in stages else "-" for k in STAGES),
             pct(stages["coarse"]["chance"]) if "coarse" in stages else "-", pct(precision["covisibility"]),
             pct(summary.ar_without_vsd), *([pct(summary.ar)] if vsd else []), pct(summary.adds_accuracy),
             num(summary.re_median_deg), num(1000 * summary.te_median_m), num(seconds_per_image(records))]
    return "| " + " | ".join(cells) + " |"


def difficulty_row(dataset: str, variant: str, records: Sequence[PairRecord], vsd: bool) -> str:
    """AR per PRENCH difficulty (BOP AR with ``vsd``, else (MSSD+MSPD)/2), with the pair count."""
    groups = summarize_by([r.target() for r in records], "difficulty")
    cells = []
    for difficulty in PRENCH_DIFFICULTIES:
        group = groups.get(difficulty)
        if group is None:
            cells.append("- (0)")
        else:
            cells.append(f"{pct(group.ar if vsd else group.ar_without_vsd)} ({group.n_targets})")
    return f"| {dataset} | {variant} | " + " | ".join(cells) + " |"


def tables(results: Mapping[tuple[str, str], Sequence[PairRecord]], vsd: bool) -> str:
    """The Markdown tables of every (dataset, variant)'s records."""
    ar = "AR (MSSD+MSPD)/2" + (" | BOP AR (VSD, MSSD, MSPD)" if vsd else "")
    head = (f"| dataset | variant | method | pairs | {' | '.join(STAGES.values())} | chance | ceiling | {ar} "
            "| ADD(S) | RE med deg | TE med mm | s / image |")
    main = [head, "|" + "---|" * (head.count("|") - 1)]
    main += [main_row(d, v, records, vsd) for (d, v), records in results.items()]
    which = "BOP AR (VSD, MSSD, MSPD)" if vsd else "AR (MSSD+MSPD)/2"
    by_difficulty = ["| dataset | variant | " + " | ".join(f"{d} (pairs)" for d in PRENCH_DIFFICULTIES) + " |",
                     "|" + "---|" * (2 + len(PRENCH_DIFFICULTIES))]
    by_difficulty += [difficulty_row(d, v, records, vsd) for (d, v), records in results.items()]
    return ("Precision of the matches per stage at 0.05 d, chance, ceiling, AR, ADD(S) < 0.1 d in %\n\n"
            + "\n".join(main)
            + f"\n\n{which} in % by PRENCH difficulty (overlap with the anchor: easy > 0.6, medium 0.3-0.6, hard < 0.3)"
            + "\n\n" + "\n".join(by_difficulty) + "\n")


def add_run_arguments(parser: argparse.ArgumentParser, default_variants: Sequence[str]) -> None:
    """The options of a study run: ``--out``, ``--variant``, ``--scenes``, ``--workers``, ``--force``."""
    parser.add_argument("--out", type=Path, required=True, help="study folder: OUT/<dataset>/<variant>/ run folders")
    parser.add_argument("--variant", nargs="+", default=list(default_variants), choices=list(VARIANTS))
    parser.add_argument("--scenes", nargs="+", type=int, help="scene ids (default: all)")
    parser.add_argument("--workers", type=int, default=1, help="evaluation processes")
    parser.add_argument("--force", action="store_true",
                        help="discard a run folder's records that come from another dataset, option set or code")


def evaluate_all(datasets: Sequence[Path], args: argparse.Namespace, *, vsd: bool,
                 prog: str) -> dict[Path, dict[str, list[PairRecord]]] | None:
    """Every variant's records on every dataset (:func:`run_variants`), with a line per dataset on
    stderr; None after a user error, which is printed in one line as binsim's commands print it."""
    print(describe_machine(("numpy", "onnxruntime", "open3d-cpu")))
    results = {}
    for dataset in datasets:
        start = time.perf_counter()
        try:
            results[dataset] = run_variants(dataset, args.variant, args.out, scenes=args.scenes, vsd=vsd,
                                            workers=args.workers, force=args.force)
        except USER_ERRORS as error:  # e.g. --vsd into a run folder scored without it
            print(f"{prog}: {error}", file=sys.stderr)
            return None
        print(f"{dataset.name}: {', '.join(f'{v} {len(r)} pairs' for v, r in results[dataset].items())}, "
              f"{time.perf_counter() - start:.1f} s", file=sys.stderr, flush=True)
    return results


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("datasets", nargs="+", type=Path, help="binsim (PRENCH) BOP dataset folders")
    parser.add_argument("--vsd", action="store_true", help="score VSD too and show the BOP AR beside (MSSD+MSPD)/2")
    add_run_arguments(parser, ["paper-no-sync", "defaults-no-sync"])
    args = parser.parse_args(argv)
    evaluated = evaluate_all(args.datasets, args, vsd=args.vsd, prog="study_prose_accuracy")
    if evaluated is None:
        return 2
    results = {(dataset.name, variant): records for dataset, by_variant in evaluated.items()
               for variant, records in by_variant.items()}
    text = tables(results, args.vsd)
    (args.out / "tables.md").write_text(text)
    print(text)
    return 0

if __name__ == "__main__":
    sys.exit(main())
