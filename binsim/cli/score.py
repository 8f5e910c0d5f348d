"""``binsim score`` (a BOP19 results CSV against a dataset) and ``binsim prench`` (annotate a dataset)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from binsim.eval.params import PRENCH_OVERLAP_DEFAULT, PRENCH_OVERLAPS


def register(sub: argparse._SubParsersAction) -> None:
    score = sub.add_parser("score", help="score a BOP19 results CSV (absolute poses) against a BOP dataset")
    score.add_argument("--dataset", type=Path, required=True)
    score.add_argument("--split", default="test")
    score.add_argument("--results", type=Path, required=True, help="CSV: scene_id,im_id,obj_id,score,R,t,time")
    score.add_argument("--targets", type=Path, default=None, help="default: DATASET/test_targets_bop19.json")
    score.add_argument("--sensor", default=None, help="BOP sensor suffix of file names, e.g. xyz")
    score.add_argument("--no-vsd", action="store_true",
                       help="leave VSD out (AR = (AR_MSSD + AR_MSPD) / 2); by default VSD follows bop_toolkit's "
                            "dataset table by folder name (left out for xyzibd, ipd, itoddmv, hot3d)")
    score.add_argument("--models", default=None, metavar="FOLDER",
                       help="model folder of the dataset to score with (default: models_eval when present, as "
                            "bop_toolkit, else models)")
    score.add_argument("--workers", type=int, default=1, help="worker processes, one scene per task (default 1)")
    score.add_argument("--out", type=Path, required=True, help="folder for scores.json")
    score.set_defaults(run=run_score)

    prench = sub.add_parser("prench", help="write PRENCH metadata (prench.json) into every scene of a BOP dataset")
    prench.add_argument("dataset", type=Path)
    prench.add_argument("--split", default="test")
    prench.add_argument("--sensor", default=None)
    prench.add_argument("--overlap", choices=PRENCH_OVERLAPS, default=PRENCH_OVERLAP_DEFAULT,
                        help="symmetric (default): the largest IoU over the model's symmetries, discretised as for "
                             "MSSD; plain: the IoU under the GT poses as given (docs/prench.md)")
    prench.set_defaults(run=run_prench)


def run_score(args: argparse.Namespace) -> int:
    from assets_procedural.export import json_bytes
    from binsim.io.atomic import check_writable_folder, write_bytes_atomic
    from binsim.bop.results_csv import read_results_csv
    from binsim.scaleout.scheduler_address import check_process_count
    from binsim.runner.score_csv import score_results

    check_process_count(args.workers, "--workers")
    out = check_writable_folder(args.out)
    results = read_results_csv(args.results)
    scores = score_results(
        args.dataset, args.split, results, targets_path=args.targets, sensor=args.sensor,
        vsd=False if args.no_vsd else None, models_folder=args.models, workers=args.workers, source=args.results,
    )
    for warning in scores["warnings"]:
        print(f"binsim: warning: {warning}", file=sys.stderr)
    write_bytes_atomic(out / "scores.json", json_bytes(scores))
    fmt = lambda v: "-" if v is None else f"{100 * v:.2f}"
    print(f"targets {scores['n_targets']}: AR {fmt(scores['AR'])}  AR_VSD {fmt(scores['AR_VSD'])}  "
          f"AR_MSSD {fmt(scores['AR_MSSD'])}  AR_MSPD {fmt(scores['AR_MSPD'])}  (wrote {out / 'scores.json'})")
    return 0


def run_prench(args: argparse.Namespace) -> int:
    from binsim.runner.problems import annotate_dataset

    counts = annotate_dataset(args.dataset, args.split, sensor=args.sensor, overlap=args.overlap)
    print("pairs: " + ", ".join(f"{bin_} {n}" for bin_, n in counts.items()))
    print(f"overlap: {args.overlap}")
    return 0
