"""``binsim stress``: run a sweep, write tables, plots, qualitative figures and the report; compare."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from binsim.cli import scale_out
from binsim.scenarios import resolve


def register(sub: argparse._SubParsersAction) -> None:
    stress = sub.add_parser(
        "stress", help="run a sweep (scenarios/sweep_*.yaml): generate, evaluate, tables, plots, report.html",
        description="Exit status: 0 done, 1 a sweep point regressed against --compare, 2 bad input.",
    )
    stress.add_argument("sweep", type=Path, help="sweep YAML file, or the name of a shipped one (binsim scenarios list)")
    stress.add_argument("--out", type=Path, required=True, help="run folder (results.*, plots/, qualitative/, report.html)")
    stress.add_argument("--data", type=Path, default=None,
                        help="folder of the per-point datasets, shared between runs (default: OUT/datasets)")
    scale_out.add_arguments(stress)
    stress.add_argument("--force", action="store_true",
                        help="discard OUT's evaluation records and evaluate again (needed when they come from "
                             "other options or code versions)")
    stress.add_argument("--compare", type=Path, default=None, metavar="BASELINE_RESULTS.json",
                        help="fail (exit 1) naming the points whose AR dropped below this baseline")
    stress.add_argument("--tolerance", type=float, default=0.02,
                        help="AR fraction the baseline may exceed the new upper bootstrap bound by (default 0.02)")
    stress.set_defaults(run=run_stress)


def run_stress(args: argparse.Namespace) -> int:
    from binsim.io.atomic import check_writable_folder
    from binsim.cli.progress import progress_bar
    from binsim.scaleout.cluster import check_workers_see
    from binsim.report.study_tables import results_markdown
    from binsim.study.key_paths import SweepError
    from binsim.study.outputs import write_outputs
    from binsim.study.regression import compare
    from binsim.study.run import run_points, task_count
    from binsim.study.spec import load_sweep

    scale_out.check_arguments(args)
    sweep = load_sweep(resolve(args.sweep))
    if args.tolerance < 0:
        raise SweepError(f"--tolerance must be >= 0; got {args.tolerance}")
    baseline = None
    if args.compare is not None:
        try:
            baseline = json.loads(Path(args.compare).read_text())
        except ValueError as err:
            raise SweepError(f"--compare {args.compare}: not a results.json file ({err})") from None
        if "points" not in baseline:
            raise SweepError(f"--compare {args.compare}: not a binsim stress results.json (no 'points')")
    out = check_writable_folder(args.out)
    data = check_writable_folder(out / "datasets" if args.data is None else args.data)
    with scale_out.opened_executor(args) as executor, progress_bar(task_count(sweep), "stress", unit="task") as bar:
        check_workers_see(executor, data.resolve(), write=True)
        log = lambda line: bar.write(line, file=sys.stderr)  # noqa: E731
        runs = run_points(sweep, out, data_dir=data, workers=args.workers, executor=executor, log=log,
                          progress=bar.update, force=args.force)
    results = write_outputs(sweep, runs, out, log=log)
    print(results_markdown(results))
    print(f"report: {out / 'report.html'}")
    if baseline is None:
        return 0
    regressions, unmatched = compare(results, baseline, tolerance=args.tolerance)
    for entry in unmatched:
        print(f"compare: baseline point not in this run: {entry}", file=sys.stderr)
    if regressions:
        print(f"REGRESSION against {args.compare} (tolerance {args.tolerance}):", file=sys.stderr)
        for regression in regressions:
            print(f"  {regression}", file=sys.stderr)
        return 1
    print(f"no regression against {args.compare} (tolerance {args.tolerance})")
    return 0
