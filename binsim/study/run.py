"""Run a sweep: generate every point (reusing datasets) and evaluate its methods.

Folders of a run (``RUN_DIR``):

- ``datasets/<scenario fingerprint>/`` (or ``data_dir``): one BOP dataset per distinct point
  scenario; generation resumes, so a re-run (or another run sharing ``data_dir``) generates
  nothing new.
- ``masks/<scenario fingerprint>/<mask tag>/``: the predicted masks of a point whose methods
  see the segmenter's or noisy masks (:mod:`binsim.study.mask_specs`), written once.
- ``eval/<scenario fingerprint>/[masks-<mask tag>/]<method>-<options hash>[-novsd]/records.jsonl``:
  evaluation records per point and method configuration, resumable. Each folder carries a fingerprint
  (:mod:`binsim.runner.run_folder`): records of another code version are refused, or discarded
  with ``force``; evaluate a changed method into a new ``RUN_DIR`` to keep the old records.
"""

from __future__ import annotations

from concurrent.futures import Executor, ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from binsim.scaleout.executors import InlineExecutor
from binsim.generation.dataset import generate_dataset
from binsim.generation.limits import check_scene_memory
from binsim.bop.layout import scene_dir
from binsim.bop.reader import load_json
from binsim.masks import files as mask_files
from binsim.masks.dataset_run import write_masks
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
    mask_quality : dict or None
        The predicted masks' quality (``mask_quality.json``), None with the GT masks.
    """

    point: SweepPoint
    dataset: Path
    records: list
    mask_quality: dict | None = None


def eval_folder(run_dir: Path, point: SweepPoint, tag: str, vsd: bool) -> Path:
    """Where the records of one (point, method configuration) live (a ``masks-<tag>`` level
    between the dataset and the method for predicted masks)."""
    folder = Path(run_dir) / "eval" / point.scenario.fingerprint()
    if point.masks.kind != "gt":
        folder = folder / f"masks-{point.masks.tag}"
    return folder / (tag if vsd else f"{tag}-novsd")


def point_masks(point: SweepPoint, dataset: Path, run_dir: Path) -> tuple[Path | None, dict | None]:
    """The point's mask folder, written (seeded with the point's scenario seed) unless it holds
    the point's scenes with the same settings, and its quality (``mask_quality.json``, of the
    scenes last written); (None, None) for the GT masks."""
    if point.masks.kind == "gt":
        return None, None
    folder = point.masks.folder(run_dir, point.scenario.fingerprint())
    source_file = folder / mask_files.SOURCE_FILE
    seed = point.scenario.seed
    complete = source_file.exists() and load_json(source_file).get("settings") == {**point.masks.settings, "seed": seed}
    complete = complete and all((scene_dir(folder, "test", s) / mask_files.TABLE_FILE).exists()
                                for s in range(point.scenes))
    if not complete:
        write_masks(dataset, folder, point.masks.source(), name=point.masks.kind, settings=point.masks.settings,
                    seed=seed, scenes=range(point.scenes))
    return folder, load_json(folder / mask_files.QUALITY_FILE)


def run_points(
    sweep: Sweep, run_dir: Path, *, data_dir: Path | None = None, workers: int = 1,
    executor: Executor | None = None, log: Callable[[str], Any] | None = None,
    progress: Callable[[int], Any] | None = None, force: bool = False,
) -> list[PointRun]:
    """Generate (or reuse) and evaluate every point of the sweep.

    With a parallel ``executor`` every dataset's points are driven at once, each by its own
    client thread submitting to the shared executor: the cluster sees the scene and evaluation
    tasks of all points together, so a slow point does not hold the others. Points that share a
    dataset run one after the other (they share its folders). A point's methods are evaluated
    together, so that those which share work run as a group on each image
    (:func:`binsim.runner.evaluate.evaluate_dataset`), each into its own folder.

    Parameters
    ----------
    sweep : Sweep
    run_dir : Path
        The run folder (module docstring).
    data_dir : Path, optional
        Folder of the per-point datasets (default ``run_dir / "datasets"``).
    workers : int
        Processes for generation and evaluation (without ``executor``: a pool per step).
    executor : concurrent.futures.Executor, optional
        Where the tasks of every point run (e.g. :func:`binsim.scaleout.executors.make_executor`).
    log : callable, optional
        Called with one line of progress per step.
    progress : callable, optional
        Called with the progress units of each task (:func:`task_count` in all), done now or before.
    force : bool
        Discard the evaluation records in the run folder and evaluate again (instead of resuming,
        or of refusing records of another code version).
    """
    data_dir = Path(run_dir) / "datasets" if data_dir is None else Path(data_dir)
    for point in sweep.points:
        check_scene_memory(point.scenario, workers=workers)
    groups: dict[str, list[SweepPoint]] = {}
    for point in sweep.points:
        groups.setdefault(point.scenario.fingerprint(), []).append(point)
    parallel = executor is not None and not isinstance(executor, InlineExecutor)

    def run_group(points: list[SweepPoint]) -> list[PointRun]:
        # the points of a group share their evaluation folders: force clears them once, for the first
        return [run_point(sweep, point, run_dir, data_dir, workers=workers, executor=executor,
                          log=log, progress=progress, force=force and i == 0) for i, point in enumerate(points)]

    done = map_in_threads(run_group, list(groups.values()), parallel=parallel)
    by_index = {run.point.index: run for runs in done for run in runs}
    return [by_index[point.index] for point in sweep.points]


def map_in_threads(fn: Callable[[Any], Any], items: list, *, parallel: bool) -> list:
    """``[fn(item) for item in items]``; with ``parallel``, one client thread per item.

    Interrupted, it does not wait for the threads: shutting the task executor down cancels
    the tasks they wait for.
    """
    if not parallel or len(items) < 2:
        return [fn(item) for item in items]
    threads = ThreadPoolExecutor(max_workers=len(items), thread_name_prefix="sweep")
    try:
        return list(threads.map(fn, items))
    finally:
        threads.shutdown(wait=False, cancel_futures=True)


def task_count(sweep: Sweep) -> int:
    """Progress units of a sweep run: one per scene per point, plus one per (scene, method)."""
    return sum(point.scenes * (1 + len(sweep.methods)) for point in sweep.points)


def run_point(
    sweep: Sweep, point: SweepPoint, run_dir: Path, data_dir: Path, *, workers: int, executor: Executor | None,
    log: Callable[[str], Any] | None, progress: Callable[[int], Any] | None, force: bool,
) -> PointRun:
    """Generate (or reuse) one point's dataset and evaluate its methods (:func:`run_points`)."""
    dataset = data_dir / point.scenario.fingerprint()
    if log:
        log(f"[{point.point_id}] {point.label}: {point.scenes} scene(s) -> {dataset}")
    generate_dataset(point.scenario, dataset, scenes=point.scenes, workers=workers, executor=executor,
                     progress=progress)
    masks, quality = point_masks(point, dataset, run_dir)

    folders = {spec.name: eval_folder(run_dir, point, spec.tag, sweep.vsd) for spec in sweep.methods}
    options = EvalOptions(vsd=sweep.vsd, method_options={spec.name: spec.options for spec in sweep.methods},
                          masks=None if masks is None else str(masks.resolve()))
    records = evaluate_dataset(dataset, list(folders), folders, options=options, scenes=range(point.scenes),
                               workers=workers, executor=executor, progress=progress, force=force)
    if log:
        log(f"[{point.point_id}] evaluated {', '.join(folders)}")
    return PointRun(point, dataset, records, quality)
