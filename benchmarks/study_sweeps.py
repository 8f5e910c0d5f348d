"""The issue-7 study: sync gain vs instance count, and the synth-prench table, at a size this machine allows.

    .venv/bin/python benchmarks/study_sweeps.py --out out/study [--counts 2 3 5 8 12] [--scenes 3]
        [--prench-scenes 2 4 4] [--samples 100] [--sync-iterations 20] [--sync-solver sparse]
        [--resolution 320 240] [--workers 1]

Two runs of ``binsim stress`` (binsim.study) built from the shipped sweep files with their
sizes reduced for a 2-core machine (the files themselves are the full studies):

1. ``scenarios/sweep_instances.yaml`` restricted to ``--counts`` instances, ``--scenes`` scenes
   per count, images at ``--resolution`` (K scaled), PROSE with ``--samples`` farthest-point
   samples per instance, ``--sync-iterations`` ADMM iterations (the paper: 400 and 40) and the
   ``--sync-solver`` (sparse: O(nnz W + W^3 N) per iteration, memory O(nnz + W^2 N); dense:
   O((W N)^2) memory and O((W N)^2 W) per iteration; see docs/sync.md). Prints AR before
   (prose-coarse) and after (prose) sync per instance count, the gain with its bootstrap
   interval and its Spearman correlation with the instance count.
2. ``scenarios/synth_prench.yaml`` (image counts / 20) with ``--prench-scenes`` scenes for
   IC-BIN-, IC-MI- and XYZ-IBD-like, each scenario's instance range capped at
   ``--max-instances``, the same image size and method settings; prints the paper-layout table for prose, prose-coarse, prose-appearance,
   prose-geometry and fpfh-ransac.

Smallest setting that checks the script runs end to end (about 5 minutes on 2 cores):

    .venv/bin/python benchmarks/study_sweeps.py --out /tmp/study --counts 2 3 --scenes 1 \\
        --prench-scenes 1 1 1 --max-instances 4 --samples 48 --sync-iterations 5
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import yaml

from machine import describe_machine

from binsim.report.gain_table import correlation_line
from binsim.report.study_tables import method_table
from binsim.report.table import Column, Table, to_markdown
from binsim.study.outputs import write_outputs
from binsim.study.run import run_points
from binsim.study.spec import sweep_from_dict

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def _reduced(name: str, args: argparse.Namespace) -> dict:
    """A shipped sweep file as a mapping, with the reductions of this script applied."""
    data = yaml.safe_load((SCENARIOS / name).read_text())
    options = {"n_samples": args.samples, "sync_solver": args.sync_solver}
    if args.sync_solver != "spectral":  # MatchALS's iterations; the spectral solver refuses them
        options["sync_iterations"] = args.sync_iterations
    data["methods"] = [{"name": m if isinstance(m, str) else m["name"], "options": options} for m in data["methods"]]
    data.setdefault("overrides", {})["camera.resolution"] = list(args.resolution)
    return data


def _log(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def study_instances(args: argparse.Namespace) -> None:
    data = _reduced("sweep_instances.yaml", args)
    data["axes"] = [{"key": "instances", "values": list(args.counts)}]
    data["scenes"] = args.scenes
    sweep = sweep_from_dict(data, source="sweep_instances.yaml (reduced)", folder=SCENARIOS)
    out = args.out / "instances"
    start = time.perf_counter()
    results = write_outputs(sweep, run_points(sweep, out, data_dir=args.out / "datasets", workers=args.workers, log=_log),
                            out, log=_log)
    rows = []
    for point in results["points"]:
        before, after = point["methods"]["prose-coarse"]["ar"], point["methods"]["prose"]["ar"]
        rows.append([point["label"], after["n"], before["value"], after["value"], point["gain"]])
    columns = [Column("point", "point"), Column("pairs", "pairs"), Column("before", "prose-coarse", "pct"),
               Column("after", "prose", "pct"), Column("gain", "gain [CI]", "gain")]
    print(f"\n## AR before / after sync per instance count ({results['ar_kind']}, %)\n")
    print(to_markdown(Table.build(columns, rows)))
    print("\n" + correlation_line(results))
    print(f"({time.perf_counter() - start:.0f} s; report {out / 'report.html'})")


def study_prench(args: argparse.Namespace) -> None:
    data = _reduced("synth_prench.yaml", args)
    axes = {axis["key"]: axis for axis in data["axes"]}
    axes["scenes"]["values"] = list(args.prench_scenes)
    axes["camera.resolution"]["values"] = [list(args.resolution)] * len(axes["base"]["values"])
    capped = []
    for base in axes["base"]["values"]:
        low, high = yaml.safe_load((SCENARIOS / base).read_text())["instances"]
        capped.append([min(low, args.max_instances), min(high, args.max_instances)])
    data["axes"].append({"key": "instances", "values": capped})
    sweep = sweep_from_dict(data, source="synth_prench.yaml (reduced)", folder=SCENARIOS)
    out = args.out / "synth_prench"
    start = time.perf_counter()
    results = write_outputs(sweep, run_points(sweep, out, data_dir=args.out / "datasets", workers=args.workers, log=_log),
                            out, log=_log)
    print(f"\n## synth-prench (reduced): per dataset and method ({results['ar_kind']} and figures in %)\n")
    print(to_markdown(method_table(results)))
    print(f"({time.perf_counter() - start:.0f} s; report {out / 'report.html'})")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--counts", type=int, nargs="+", default=[2, 3, 5, 8, 12])
    parser.add_argument("--scenes", type=int, default=3)
    parser.add_argument("--prench-scenes", type=int, nargs=3, default=[2, 4, 4], metavar=("ICBIN", "ICMI", "XYZIBD"))
    parser.add_argument("--max-instances", type=int, default=12, help="instance cap of the synth-prench scenes")
    parser.add_argument("--samples", type=int, default=100, help="PROSE samples per instance (paper: 400)")
    parser.add_argument("--sync-iterations", type=int, default=20, help="MatchALS's ADMM iterations (paper: 40; not with spectral)")
    parser.add_argument("--sync-solver", choices=("sparse", "dense", "spectral"), default="sparse",
                        help="synchroniser (prose.sync; sparse = the paper's MatchALS, dense = exact MatchALS, V x V "
                             "state, spectral = prose's default)")
    parser.add_argument("--resolution", type=int, nargs=2, default=[320, 240], metavar=("W", "H"))
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--skip", choices=("instances", "prench"), default=None, help="leave one study out")
    args = parser.parse_args()
    print(describe_machine(("numpy", "onnxruntime", "open3d-cpu")))
    print(f"settings: {vars(args)}")
    if args.skip != "instances":
        study_instances(args)
    if args.skip != "prench":
        study_prench(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
