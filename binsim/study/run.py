"""Run a sweep: generate every point (reusing datasets) and evaluate its methods.

Folders of a run (``RUN_DIR``):

- ``datasets/<scenario fingerprint>/`` (or ``data_dir``): one BOP dataset per distinct point
  scenario; generation resumes, so a re-run (or another run sharing ``data_dir``) generates
  nothing new.
- ``eval/<scenario fingerprint>/<method>-<options hash>[-novsd]/records.jsonl``: evaluation
  records per point and method configuration, resumable. Each folder carries a fingerprint
  (:mod:`binsim.runner.run_folder`): records of another code version are refused, or discarded
  with ``force``; evaluate a changed method into a new ``RUN_DIR`` to keep the old records.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from binsim.generate import generate_dataset
from binsim.limits import check_scene_memory
from binsim.runner.evaluate import EvalOptions, evaluate_dataset
from binsim.study.spec import Sweep, SweepPoint


@dataclass(frozen=True)
class PointRun:
    """The evaluated records of one sweep point.

    Attributes
    ----------
    point : SweepPoint
    dataset : Path
    records : list of PairRecord
        Evaluation records of every method.
    """

    point: SweepPoint
    dataset: Path
    records: list


def eval_folder(run_dir: Path, point: SweepPoint, tag: str, vsd: bool) -> Path:
    """Where the records of one (point, method configuration) live."""
    return Path(run_dir) / "eval" / point.scenario.fingerprint() / (tag if vsd else f"{tag}-novsd")


def run_points(
    sweep: Sweep, run_dir: Path, *, data_dir: Path | None = None, workers: int = 1,
    log: Callable[[str], Any] | None = None, force: bool = False,
) -> list[PointRun]:
    """Generate (or reuse) and evaluate every point of the sweep.

    Parameters
    ----------
    sweep : Sweep
    run_dir : Path
        The run folder (module docstring).
    data_dir : Path, optional
        Folder of the per-point datasets (default ``run_dir / "datasets"``).
    workers : int
        Processes for generation and evaluation.
    log : callable, optional
        Called with one line of progress per step.
    force : bool
        Discard evaluation records of another code version instead of refusing them.
    """
    data_dir = Path(run_dir) / "datasets" if data_dir is None else Path(data_dir)
    for point in sweep.points:
        check_scene_memory(point.scenario, workers=workers)
    runs = []
    for point in sweep.points:
        dataset = data_dir / point.scenario.fingerprint()
        if log:
            log(f"[{point.point_id}] {point.label}: {point.scenes} scene(s) -> {dataset}")
        generate_dataset(point.scenario, dataset, scenes=point.scenes, workers=workers)
        records = []
        for spec in sweep.methods:
            options = EvalOptions(vsd=sweep.vsd, method_options={spec.name: spec.options})
            records += evaluate_dataset(
                dataset, [spec.name], eval_folder(run_dir, point, spec.tag, sweep.vsd), options=options,
                scenes=range(point.scenes), workers=workers, force=force,
            )
            if log:
                log(f"[{point.point_id}] evaluated {spec.name}")
        runs.append(PointRun(point, dataset, records))
    return runs
