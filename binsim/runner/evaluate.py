"""``binsim eval``: run relative-pose methods on a BOP dataset and score every anchor -> instance pair.

For every image and every object with at least two (target) instances, the method gets the
image, depth, K, the visible masks and the PRENCH anchor (or, with a mask folder, the predicted
masks and the anchor chosen from them: :mod:`binsim.runner.method_problems`); its relative estimate T_aj is scored
as the absolute pose T_aj @ T_a_gt against T_j_gt with the BOP errors (VSD with the exact
ray-cast renderer against the test depth, MSSD, MSPD, ADD(S), RE, TE). Records go to a JSONL
file one scene at a time (:mod:`binsim.runner.records`), so an interrupted run resumes where it
stopped.
"""

from __future__ import annotations

import time
from concurrent.futures import Executor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

from binsim.bop.models import DatasetModels
from binsim.bop.reader import BopScene, scene_ids
from binsim.eval.pose_error import re_sym
from binsim.scaleout.executors import make_executor, ordered_results, submission_window
from binsim.masks.files import MaskFolder
from binsim.methods.base import MethodInput, MethodOutput, as_output
from binsim.methods.registry import process_method
from binsim.runner.records import RECORDS_FILE, PairRecord, append_batch, complete_batches, drop_torn_tail, read_records
from binsim.runner.pair_errors import pair_correspondences, pair_errors
from binsim.runner.method_problems import Problem, gt_problem, predicted_problem
from binsim.runner.problems import image_problems
from binsim.runner.run_folder import eval_fingerprint, open_run_folder


@dataclass(frozen=True)
class EvalOptions:
    """What to read and how to score.

    Attributes
    ----------
    split : str
    sensor : str or None
        BOP sensor suffix of folder and file names (XYZ-IBD: ``xyz``), see ``binsim.bop.reader``.
    vsd : bool
        Evaluate VSD (ray casting two depth maps per pair); off for speed or for datasets that
        BOP scores without VSD.
    method_options : mapping method name -> mapping option -> value
        Factory keyword options per method (``get_method(name, **options)``), e.g. a smaller
        ``n_samples`` for ``prose``; a method not listed gets its defaults. The run folder's
        fingerprint records them: a rerun with other options is refused.
    masks : str or None
        A mask folder (``binsim segment``): the methods see its predicted masks instead of the
        GT visible masks (:mod:`binsim.runner.method_problems`); recorded in the fingerprint.
    """

    split: str = "test"
    sensor: str | None = None
    vsd: bool = True
    method_options: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    masks: str | None = None


def run_method(method, problem: MethodInput, *, name: str, n_instances: int, anchor: int) -> MethodOutput:
    """A method's validated output; when the method refuses the whole problem (raises
    ``ValueError``, e.g. too few instances with depth), every pair is recorded as failed with
    the method's message, so the run goes on and the failure is counted, not hidden."""
    try:
        result = method.estimate(problem)
    except ValueError as err:
        reason = f"{type(err).__name__}: {err}"
        return MethodOutput(poses={}, failed={j: reason for j in range(n_instances) if j != anchor})
    return as_output(result, method=name, n_instances=n_instances, anchor=anchor)


def evaluate_scene(dataset: str, scene_id: int, method_names: Sequence[str], options: EvalOptions) -> list[PairRecord]:
    """Run the methods on every image of one scene; return one record per pair.

    The methods are built once per process (:func:`binsim.methods.registry.process_method`).
    With ``options.masks`` they see the predicted masks (:mod:`binsim.runner.method_problems`).
    """
    models = DatasetModels(Path(dataset))
    scene = BopScene(Path(dataset), options.split, scene_id, sensor=options.sensor)
    methods = {name: process_method(name, options.method_options.get(name, {})) for name in method_names}
    masks = MaskFolder(Path(options.masks)) if options.masks else None
    records = []
    for im_id in scene.image_ids():
        obs, entries = image_problems(scene, im_id, models=models)
        pred = masks.image(options.split, scene_id, im_id, obs.depth_m.shape) if masks else None
        visib = obs.visib_fract
        for entry in entries:
            model = models[entry["obj_id"]]
            problem = gt_problem(obs, entry) if pred is None else predicted_problem(obs, entry, pred, model)
            anchor_pose = obs.poses[problem.anchor_gt]
            turns_deg = {pair.gt_id: re_sym(anchor_pose, obs.poses[pair.gt_id], model.eval_model.symmetries)
                         for pair in problem.pairs}
            for name, method in methods.items():
                start = time.perf_counter()
                output = _output(method, problem, name)
                elapsed = time.perf_counter() - start
                for pair in problem.pairs:
                    j = pair.index
                    pose = None if j is None else output.poses.get(j)
                    precision, ceiling = ({}, None) if j is None else pair_correspondences(
                        output, j, problem.method_input.anchor, anchor_pose, obs.poses[pair.gt_id], model)
                    records.append(PairRecord(
                        method=name, scene_id=scene_id, im_id=im_id, obj_id=entry["obj_id"],
                        anchor=problem.anchor_gt, gt_id=pair.gt_id, difficulty=pair.difficulty,
                        overlap=pair.overlap, inst_count=len(entry["gt_ids"]), im_width_px=int(obs.depth_m.shape[1]),
                        diameter_m=model.diameter_m, symmetric=bool(model.eval_model.symmetric),
                        visib_fract=float(visib[pair.gt_id]),
                        errors=pair_errors(pose, obs, problem.anchor_gt, pair.gt_id, model, vsd=options.vsd),
                        pose_abs=None if pose is None else pose @ anchor_pose,
                        confidence=None if j is None else output.confidence.get(j),
                        failed=problem.reason or (_NO_PREDICTED_MASK if j is None else output.failed.get(j)),
                        time_s=elapsed, timings_s=dict(output.timings_s),
                        correspondences=precision, covisibility=ceiling,
                        relative_rotation_deg=turns_deg[pair.gt_id],
                    ))
    return records


#: The failure recorded for a GT target that no predicted instance pairs with.
_NO_PREDICTED_MASK = "no predicted mask pairs with this GT instance (mask IoU <= 0.5)"


def _output(method, problem: Problem, name: str) -> MethodOutput:
    """The method's output for the problem; no poses when the problem has no method input."""
    if problem.method_input is None:
        return MethodOutput(poses={})
    return run_method(method, problem.method_input, name=name, n_instances=len(problem.method_input.masks),
                      anchor=problem.method_input.anchor)


def evaluate_dataset(
    dataset: Path,
    method_names: Sequence[str],
    out_dir: Path,
    *,
    options: EvalOptions = EvalOptions(),
    scenes: Iterable[int] | None = None,
    workers: int = 1,
    executor: Executor | None = None,
    progress: Callable[[int], Any] | None = None,
    force: bool = False,
) -> list[PairRecord]:
    """Evaluate methods on (a subset of) the scenes of a dataset; resumable. Returns all records.

    ``out_dir`` resumes only records of the same dataset, options and code
    (:mod:`binsim.runner.run_folder`); ``force`` discards those of another run instead of refusing.
    One task per (scene, method), run on ``executor`` (default: a pool of ``workers``
    processes); records are appended as each task is scored (with one worker too, so a kill
    loses at most the task in flight) and in (scene, method) order whatever order the tasks
    finish in, so the records file does not depend on the executor. ``progress`` is called
    with 1 per task, done now or before.
    """
    for name in method_names:
        process_method(name, options.method_options.get(name, {}))  # fail before any work on a bad name or option
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    records_path = out_dir / RECORDS_FILE
    fingerprint = eval_fingerprint(dataset, {m: options.method_options.get(m, {}) for m in method_names},
                                   split=options.split, sensor=options.sensor, vsd=options.vsd,
                                   masks=MaskFolder(Path(options.masks)).identity() if options.masks else None)
    open_run_folder(out_dir, fingerprint, RECORDS_FILE, force=force)
    drop_torn_tail(records_path)
    done = complete_batches(records_path)
    wanted = sorted(scenes) if scenes is not None else scene_ids(Path(dataset), options.split)
    own = executor is None
    pool = executor or make_executor(workers)
    tasks = [(scene_id, m) for scene_id in wanted for m in method_names if (scene_id, m) not in done]
    if progress and len(tasks) < len(wanted) * len(method_names):
        progress(len(wanted) * len(method_names) - len(tasks))
    try:
        dataset_path = str(Path(dataset).resolve())
        calls = [((s, m), evaluate_scene, (dataset_path, s, [m], options)) for s, m in tasks]
        window = submission_window(pool, workers)
        for (scene_id, method), records in ordered_results(pool, calls, window=window, progress=progress):
            append_batch(records_path, records, scene_id=scene_id, methods=[method])
    finally:
        if own:
            pool.shutdown(cancel_futures=True)
    return [r for r in read_records(records_path) if r.method in method_names and r.scene_id in wanted]
