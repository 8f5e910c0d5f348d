"""``binsim eval``: run methods on a BOP dataset and write records, metrics, BOP results CSVs and tables.

Each method's CSV is named ``{method}_{dataset}-{split}.csv`` as bop_toolkit parses it, and
``summary.md`` shows its BOP AR (scored as bop_toolkit does) beside binsim's pair AR
(:mod:`binsim.report.bop_files`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from binsim.cli import scale_out
from binsim.methods.registry import available_methods


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("eval", help="run relative-pose methods on a BOP dataset and score them")
    parser.add_argument("dataset", type=Path, help="BOP dataset folder (binsim-generated or real)")
    parser.add_argument("--method", action="append", required=True, dest="methods", metavar="NAME",
                        help=f"method to run (repeatable); registered: {', '.join(available_methods())}")
    parser.add_argument("--out", type=Path, required=True, help="run folder (resumed when it exists)")
    parser.add_argument("--scenes", type=int, nargs="+", default=None, help="scene ids (default: all)")
    parser.add_argument("--split", default="test")
    parser.add_argument("--sensor", default=None, help="BOP sensor suffix of file names, e.g. xyz for XYZ-IBD")
    parser.add_argument("--no-vsd", action="store_true", help="skip VSD (faster; AR is then (MSSD+MSPD)/2)")
    parser.add_argument("--masks", type=Path, default=None, metavar="DIR",
                        help="mask folder of `binsim segment`: the methods see its predicted masks instead of the "
                             "GT visible masks (pairing to GT by mask IoU, docs/masks.md)")
    scale_out.add_arguments(parser)
    parser.add_argument("--force", action="store_true",
                        help="discard OUT's records and evaluate again (needed when they come from another "
                             "dataset, options or code version)")
    parser.set_defaults(run=run_eval)


def run_eval(args: argparse.Namespace) -> int:
    from assets_procedural.export import json_bytes
    from binsim.io.atomic import check_writable_folder, write_bytes_atomic
    from binsim.bop.reader import scene_ids
    from binsim.bop.results_csv import format_results_csv
    from binsim.scaleout.cluster import check_workers_see
    from binsim.cli.progress import progress_bar
    from binsim.runner.records import bop_estimates
    from binsim.report.bop_files import bop_files_markdown, method_files
    from binsim.report.summary_table import markdown_summary
    from binsim.runner.score_csv import score_results
    from binsim.runner.evaluate import EvalOptions, evaluate_dataset
    from binsim.runner.summaries import method_summaries
    from binsim.masks.files import MaskFolder

    scale_out.check_arguments(args)
    out = check_writable_folder(args.out)
    masks = None if args.masks is None else MaskFolder(args.masks)  # a missing or unfinished folder fails now
    options = EvalOptions(split=args.split, sensor=args.sensor, vsd=not args.no_vsd,
                          masks=None if args.masks is None else str(args.masks.resolve()))
    scenes = len(args.scenes) if args.scenes else len(scene_ids(args.dataset, args.split))
    with scale_out.opened_executor(args) as executor:
        check_workers_see(executor, args.dataset.resolve(), write=False, probe="models/models_info.json")
        with progress_bar(scenes * len(args.methods), "eval", unit="task") as bar:
            records = evaluate_dataset(
                args.dataset, args.methods, out, options=options, scenes=args.scenes, workers=args.workers,
                executor=executor, progress=bar.update, force=args.force,
            )
    summaries = method_summaries(records)
    write_bytes_atomic(out / "metrics.json", json_bytes(summaries))
    files = method_files(args.methods, args.dataset.resolve().name, args.split)
    scores = {}
    for method, name in files.items():
        estimates = bop_estimates(records, method)
        write_bytes_atomic(out / name, format_results_csv(estimates).encode())
        scores[method] = score_results(args.dataset, args.split, estimates, sensor=args.sensor, vsd=False if args.no_vsd else None,
                                       workers=args.workers)
    seen = "" if masks is None else f", predicted masks: {masks.info['source']} in {args.masks}"
    table = markdown_summary(summaries, title=f"{args.dataset.name} ({args.split}{seen})")
    table += "\n" + bop_files_markdown(summaries, files, scores)
    write_bytes_atomic(out / "summary.md", table.encode())
    print(table)
    return 0
