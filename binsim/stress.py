"""Run a sweep: generate every point (reusing datasets), evaluate its methods, aggregate, compare.

Folders of a run (``RUN_DIR``):

- ``datasets/<scenario fingerprint>/`` (or ``data_dir``): one BOP dataset per distinct point
  scenario; generation resumes, so a re-run (or another run sharing ``data_dir``) generates
  nothing new.
- ``eval/<scenario fingerprint>/<method>-<options hash>[-novsd]/records.jsonl``: evaluation
  records per point and method configuration, resumable. They do not know the code version:
  evaluate a changed method into a new ``RUN_DIR`` (share ``data_dir`` to keep the data).

Figures: AR is BOP19 AR when VSD is scored, else AR without VSD (mean of AR_MSSD and AR_MSPD);
the synchronisation gain is AR(``prose``) - AR(``prose-coarse``) on the same pairs, with a
paired bootstrap interval (:mod:`binsim.stats`). The achieved visible fraction of a point is
the distribution of ``visib_fract`` (``scene_gt_info.json``) over the non-anchor instances of
its pairs; instance counts are those of each image's object, whatever the axes.

Regression rule (:func:`compare`): a (point, method) of the baseline regresses when
``baseline AR > upper bound of the new AR's bootstrap interval + tolerance``, i.e. the
baseline lies above everything the new run's sampling noise allows, by more than the
tolerance. Points are matched by their label (the axis values).
"""

from __future__ import annotations

import io
from collections import defaultdict
from html import escape as html_escape
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from assets_procedural.export import json_bytes
from binsim.atomic import write_bytes_atomic
from binsim.eval_report import DIFFICULTIES, method_summaries
from binsim.evaluation import EvalOptions, evaluate_dataset
from binsim.generate import generate_dataset
from binsim.stats import bootstrap_mean, image_of, pair_scores, paired_differences, spearman, trend_line
from binsim.sweep import Sweep, SweepPoint, value_label

#: The gain is AR(GAIN_AFTER) - AR(GAIN_BEFORE): with and without synchronisation.
GAIN_AFTER, GAIN_BEFORE = "prose", "prose-coarse"
#: Edges of the visible-fraction bins of the pooled AR table (lower edges, last bin closed).
VISIB_EDGES = (0.0, 0.2, 0.4, 0.6, 0.8, 1.0)
#: Stages of method timings shown (the methods' own stage names; ``total`` left out).
_NOT_A_STAGE = "total"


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
    log: Callable[[str], Any] | None = None,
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
    """
    data_dir = Path(run_dir) / "datasets" if data_dir is None else Path(data_dir)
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
                scenes=range(point.scenes), workers=workers,
            )
            if log:
                log(f"[{point.point_id}] evaluated {spec.name}")
        runs.append(PointRun(point, dataset, records))
    return runs


def _scores(records: Sequence[dict]) -> dict:
    """pair key -> AR score of each record (one method)."""
    return dict(zip([r.key for r in records], pair_scores([r.target() for r in records])))


def _ar_interval(records, sweep: Sweep, rng) -> dict:
    scores = _scores(records)
    return bootstrap_mean(list(scores.values()), groups=[image_of(k) for k in scores], samples=sweep.bootstrap_samples,
                          confidence=sweep.confidence, rng=rng).to_dict()


def _gain(records_by_method: dict, sweep: Sweep, rng) -> tuple[dict | None, list, np.ndarray]:
    """Paired gain interval, the pair keys and the per-pair differences (None without both methods)."""
    if GAIN_AFTER not in records_by_method or GAIN_BEFORE not in records_by_method:
        return None, [], np.zeros(0)
    keys, diff = paired_differences(_scores(records_by_method[GAIN_AFTER]), _scores(records_by_method[GAIN_BEFORE]))
    interval = bootstrap_mean(diff, groups=[image_of(k) for k in keys], samples=sweep.bootstrap_samples,
                              confidence=sweep.confidence, rng=rng)
    return interval.to_dict(), keys, diff


def _stage_means(records: Sequence[dict]) -> dict[str, float]:
    """Mean seconds per stage over the method calls (one call per image and object)."""
    calls = {(r.scene_id, r.im_id, r.obj_id): r.timings_s for r in records}
    stages = sorted({s for t in calls.values() for s in t if s != _NOT_A_STAGE})
    return {s: float(np.mean([t.get(s, 0.0) for t in calls.values()])) for s in stages}


def _distribution(values) -> dict[str, float]:
    values = np.asarray(values, dtype=np.float64)
    if len(values) == 0:
        return {"n": 0}
    p10, median, p90 = np.percentile(values, [10, 50, 90])
    return {"n": int(len(values)), "mean": float(values.mean()), "p10": float(p10), "median": float(median),
            "p90": float(p90), "min": float(values.min()), "max": float(values.max())}


def _by_method(records: Sequence[dict]) -> dict[str, list]:
    out: dict[str, list] = defaultdict(list)
    for r in records:
        out[r.method].append(r)
    return out


def _grouped(records_by_method: dict, key: Callable[[dict], Any], sweep: Sweep, rng) -> dict:
    """method -> group label -> AR interval."""
    out = {}
    for method, records in records_by_method.items():
        groups: dict[Any, list] = defaultdict(list)
        for r in records:
            groups[key(r)].append(r)
        out[method] = {str(g): _ar_interval(groups[g], sweep, rng) for g in sorted(groups)}
    return out


def _visib_bin(fraction: float) -> str:
    index = min(int(np.searchsorted(VISIB_EDGES, fraction, side="right")) - 1, len(VISIB_EDGES) - 2)
    return f"{VISIB_EDGES[index]:.1f}-{VISIB_EDGES[index + 1]:.1f}"


def _point_result(run: PointRun, sweep: Sweep, rng) -> dict:
    by_method = _by_method(run.records)
    summaries = method_summaries(run.records)
    gain, _, _ = _gain(by_method, sweep, rng)
    targets = {(r.scene_id, r.im_id, r.gt_id): r.visib_fract for r in run.records}
    problems = {(r.scene_id, r.im_id, r.obj_id): r.inst_count for r in run.records}
    return {
        "id": run.point.point_id,
        "label": run.point.label,
        "settings": {k: v for k, v in run.point.settings},
        "scenario": run.point.scenario.name,
        "fingerprint": run.point.scenario.fingerprint(),
        "scenes": run.point.scenes,
        "dataset": str(run.dataset),
        "visib_fract": _distribution(list(targets.values())),
        "inst_count": _distribution(list(problems.values())),
        "methods": {
            spec.name: {
                "ar": _ar_interval(by_method[spec.name], sweep, rng),
                "overall": summaries[spec.name]["overall"] if spec.name in summaries else None,
                "by_difficulty": _grouped({spec.name: by_method[spec.name]}, lambda r: r.difficulty, sweep, rng)[spec.name],
                "timings_s": _stage_means(by_method[spec.name]),
            }
            for spec in sweep.methods
        },
        "gain": gain,
    }


def _pooled(runs: Sequence[PointRun], sweep: Sweep, rng) -> dict:
    """Figures over all points: per instance count, difficulty, visible fraction, axis value."""
    records = [r for run in runs for r in run.records]
    by_method = _by_method(records)
    out: dict[str, Any] = {
        "by_inst_count": _grouped(by_method, lambda r: r.inst_count, sweep, rng),
        "by_difficulty": _grouped(by_method, lambda r: r.difficulty, sweep, rng),
        "by_visib_bin": _grouped(by_method, lambda r: _visib_bin(r.visib_fract), sweep, rng),
        "timings_by_inst_count": {
            method: {str(c): _stage_means([r for r in rs if r.inst_count == c])
                     for c in sorted({r.inst_count for r in rs})}
            for method, rs in by_method.items()
        },
        "summaries": method_summaries(records),
    }
    # the instance count of each pair's image (not the axis value): works for every sweep
    if GAIN_AFTER in by_method and GAIN_BEFORE in by_method:
        _, keys, diff = _gain(by_method, sweep, rng)
        counts = {r.key: r.inst_count for r in by_method[GAIN_AFTER]}
        x = np.array([counts[k] for k in keys], dtype=np.float64)
        groups = {}
        images = [image_of(k) for k in keys]
        for c in sorted(set(x.tolist())):
            chosen = np.flatnonzero(x == c)
            groups[str(int(c))] = bootstrap_mean(diff[chosen], groups=[images[i] for i in chosen],
                                                 samples=sweep.bootstrap_samples, confidence=sweep.confidence,
                                                 rng=rng).to_dict()
        rho, p = spearman(x, diff)
        slope, intercept = trend_line(x, diff)
        out["gain_by_inst_count"] = groups
        out["gain_rank_correlation"] = {"rho": rho, "p": p, "n": int(len(x)), "slope_per_instance": slope,
                                        "intercept": intercept}
    out["by_axis"] = {}
    for axis in sweep.axes:
        labels = [value_label(v) for v in axis.values]
        per_value = {}
        for value, label in zip(axis.values, labels):
            subset = [r for run in runs if dict(run.point.settings)[axis.key] == value for r in run.records]
            per_value[label] = {
                "methods": {m: _ar_interval(rs, sweep, rng) for m, rs in _by_method(subset).items()},
                "points": [run.point.point_id for run in runs if dict(run.point.settings)[axis.key] == value],
            }
        numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in axis.values)
        out["by_axis"][axis.key] = {"labels": labels, "numeric": numeric,
                                    "x": [float(v) for v in axis.values] if numeric else None, "values": per_value}
    return out


def aggregate(runs: Sequence[PointRun], sweep: Sweep) -> dict:
    """The machine-readable results of a sweep (written as ``results.json``).

    The bootstrap stream is ``np.random.default_rng(sweep.seed)``, consumed in a fixed order,
    so the same records give the same intervals.
    """
    rng = np.random.default_rng(sweep.seed)
    methods = [m.name for m in sweep.methods]
    return {
        "sweep": {
            "name": sweep.name, "description": sweep.description, "source": sweep.source, "mode": sweep.mode,
            "axes": [{"key": a.key, "values": [value_label(v) for v in a.values]} for a in sweep.axes],
            "methods": [{"name": m.name, "options": dict(m.options), "tag": m.tag} for m in sweep.methods],
            "seed": sweep.seed, "vsd": sweep.vsd, "bootstrap_samples": sweep.bootstrap_samples,
            "confidence": sweep.confidence,
        },
        "ar_kind": "AR" if sweep.vsd else "AR w/o VSD",
        "gain_methods": [GAIN_AFTER, GAIN_BEFORE] if {GAIN_AFTER, GAIN_BEFORE} <= set(methods) else None,
        "points": [_point_result(run, sweep, rng) for run in runs],
        "pooled": _pooled(runs, sweep, rng),
    }


# -- tables -----------------------------------------------------------------------------------

def _pct(value) -> str:
    return "-" if value is None or not np.isfinite(value) else f"{100 * value:.1f}"


def _ci(interval: dict | None) -> str:
    if not interval or not np.isfinite(interval["value"]):
        return "-"
    return f"{100 * interval['value']:+.1f} [{100 * interval['low']:+.1f}, {100 * interval['high']:+.1f}]"


def _ar_ci(interval: dict) -> str:
    if not np.isfinite(interval["value"]):
        return "-"
    return f"{100 * interval['value']:.1f} [{100 * interval['low']:.1f}, {100 * interval['high']:.1f}]"


def method_rows(results: dict) -> tuple[list[str], list[list[str]]]:
    """Header and rows of the per point and method table (figures in %, RE deg, TE mm)."""
    header = ["point", "settings", "method", "pairs", f"{results['ar_kind']} [CI]", "AR_VSD", "AR_MSSD", "AR_MSPD",
              "ADD(S)", "RE (deg)", "TE (mm)"]
    rows = []
    for point in results["points"]:
        for method, figures in point["methods"].items():
            s = figures["overall"] or {}
            te = s.get("te_mean_m")
            rows.append([
                point["id"], point["label"], method, str(figures["ar"]["n"]), _ar_ci(figures["ar"]),
                _pct(s.get("ar_vsd")), _pct(s.get("ar_mssd")), _pct(s.get("ar_mspd")), _pct(s.get("adds_accuracy")),
                "-" if s.get("re_mean_deg") is None else f"{s['re_mean_deg']:.1f}",
                "-" if te is None else f"{1000 * te:.1f}",
            ])
    return header, rows


def point_rows(results: dict) -> tuple[list[str], list[list[str]]]:
    """Header and rows of the per-point table: instances, achieved visible fraction, gain."""
    gain = results["gain_methods"]
    header = ["point", "settings", "instances mean (max)", "visible fraction mean", "median [p10, p90]",
              f"gain {gain[0]} - {gain[1]} [CI]" if gain else "gain"]
    rows = []
    for point in results["points"]:
        v, n = point["visib_fract"], point["inst_count"]
        rows.append([
            point["id"], point["label"], f"{n['mean']:.1f} ({n['max']:.0f})" if n["n"] else "-",
            f"{v['mean']:.2f}" if v["n"] else "-",
            f"{v['median']:.2f} [{v['p10']:.2f}, {v['p90']:.2f}]" if v["n"] else "-", _ci(point["gain"]),
        ])
    return header, rows


def difficulty_rows(results: dict) -> tuple[list[str], list[list[str]]]:
    """Pooled AR per PRENCH difficulty and method."""
    by = results["pooled"]["by_difficulty"]
    return ["method", *DIFFICULTIES], [[m, *[_ar_ci(d[k]) if k in d else "-" for k in DIFFICULTIES]] for m, d in by.items()]


def correlation_line(results: dict) -> str:
    """One sentence on the rank correlation of the gain with the instance count."""
    corr = results["pooled"].get("gain_rank_correlation")
    if not corr:
        return "No gain: the sweep lacks prose or prose-coarse."
    if not np.isfinite(corr["rho"]):
        return f"Gain vs instance count over {corr['n']} pairs: rank correlation undefined (< 3 pairs or one count)."
    return (f"Gain vs instance count over {corr['n']} pairs: Spearman rho = {corr['rho']:.3f} (p = {corr['p']:.3g}); "
            f"trend {100 * corr['slope_per_instance']:+.2f} AR points per instance.")


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    return "\n".join(lines + ["| " + " | ".join(row) + " |" for row in rows])


def results_markdown(results: dict) -> str:
    """``results.md``: the three tables and the correlation sentence."""
    s = results["sweep"]
    parts = [f"## Sweep {s['name']} ({s['source']})", "",
             f"{results['ar_kind']} and figures in %; intervals: {100 * s['confidence']:.0f}% bootstrap over images (pairs of one image resampled together) "
             f"({s['bootstrap_samples']} resamples, seed {s['seed']}).", "",
             markdown_table(*method_rows(results)), "", markdown_table(*point_rows(results)), "",
             correlation_line(results), "", "AR per PRENCH difficulty, pooled over the points:", "",
             markdown_table(*difficulty_rows(results))]
    return "\n".join(parts) + "\n"


def results_csv(results: dict) -> str:
    """``results.csv``: one row per point and method, fractions in [0, 1], RE deg, TE mm."""
    import csv

    axis_keys = [a["key"] for a in results["sweep"]["axes"]]
    columns = ["point", *axis_keys, "method", "n_pairs", "ar", "ar_low", "ar_high", "ar_vsd", "ar_mssd", "ar_mspd",
               "adds", "re_mean_deg", "te_mean_mm", "inst_mean", "visib_mean", "visib_p10", "visib_median",
               "visib_p90", "gain", "gain_low", "gain_high"]
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(columns)
    for point in results["points"]:
        v, gain = point["visib_fract"], point["gain"] or {}
        for method, figures in point["methods"].items():
            s = figures["overall"] or {}
            te = s.get("te_mean_m")
            writer.writerow([
                point["id"], *[value_label(point["settings"][k]) for k in axis_keys], method, figures["ar"]["n"],
                figures["ar"]["value"], figures["ar"]["low"], figures["ar"]["high"], s.get("ar_vsd"), s.get("ar_mssd"),
                s.get("ar_mspd"), s.get("adds_accuracy"), s.get("re_mean_deg"), None if te is None else 1000 * te,
                point["inst_count"].get("mean"), v.get("mean"), v.get("p10"), v.get("median"), v.get("p90"),
                gain.get("value"), gain.get("low"), gain.get("high"),
            ])
    return buffer.getvalue()


# -- regression mode -------------------------------------------------------------------------

@dataclass(frozen=True)
class Regression:
    """A (point, method) whose AR dropped beyond the tolerance (module docstring rule)."""

    point: str
    method: str
    baseline_ar: float
    ar: float
    ar_high: float
    tolerance: float

    def __str__(self) -> str:
        return (f"{self.point} / {self.method}: AR {100 * self.ar:.1f} (upper bound {100 * self.ar_high:.1f}) < "
                f"baseline {100 * self.baseline_ar:.1f} - tolerance {100 * self.tolerance:.1f}")


def compare(results: dict, baseline: dict, *, tolerance: float) -> tuple[list[Regression], list[str]]:
    """Regressions of ``results`` against ``baseline`` (both ``results.json`` mappings).

    Parameters
    ----------
    tolerance : float
        AR fraction (0.02 = 2 AR points) the baseline may exceed the new upper bound by.

    Returns
    -------
    regressions : list of Regression
    unmatched : list of str
        Baseline "point / method" entries with no counterpart in ``results`` (not failures).
    """
    if tolerance < 0:
        raise ValueError(f"`tolerance` must be >= 0; got {tolerance}")
    new = {(p["label"], m): f["ar"] for p in results["points"] for m, f in p["methods"].items()}
    regressions, unmatched = [], []
    for point in baseline.get("points", []):
        for method, figures in point["methods"].items():
            current = new.get((point["label"], method))
            if current is None:
                unmatched.append(f"{point['label']} / {method}")
                continue
            base = figures["ar"]["value"]
            if np.isfinite(base) and base > current["high"] + tolerance:
                regressions.append(Regression(point["label"], method, base, current["value"], current["high"], tolerance))
    return regressions, unmatched


# -- run outputs -----------------------------------------------------------------------------

def _triplet_figure(runs: Sequence[PointRun], sweep: Sweep, run_dir: Path, out_png: Path, log) -> Path | None:
    """Correspondences before/after sync on the smallest image with >= 3 instances (cached matches)."""
    from binsim import qualitative

    if GAIN_AFTER not in [m.name for m in sweep.methods]:
        return None
    spec = sweep.method(GAIN_AFTER)
    candidates = [(r.inst_count, run.point.index, r) for run in runs for r in run.records
                  if r.method == GAIN_AFTER and r.inst_count >= 3]
    if not candidates:
        if log:
            log("no image with >= 3 instances: no correspondence figure")
        return None
    _, index, record = min(candidates, key=lambda c: (c[0], c[1]))
    run = runs[index]
    cache = eval_folder(run_dir, run.point, spec.tag, sweep.vsd) / (
        f"triplet_s{record.scene_id}_i{record.im_id}_o{record.obj_id}.npz")
    if cache.exists():
        with np.load(cache, allow_pickle=False) as stored:
            data = dict(stored)
    else:
        data = qualitative.correspondence_data(run.dataset, record.scene_id, record.im_id, record.obj_id,
                                               spec.name, dict(spec.options))
        buffer = io.BytesIO()
        np.savez_compressed(buffer, **data)
        write_bytes_atomic(cache, buffer.getvalue())
    return qualitative.correspondence_figure(data, out_png, rng=np.random.default_rng(sweep.seed))


def write_outputs(
    sweep: Sweep, runs: Sequence[PointRun], run_dir: Path, *, log: Callable[[str], Any] | None = None
) -> dict:
    """Write results.json/.csv/.md, plots/, qualitative/ and report.html; return the results."""
    from binsim import plots, qualitative
    from binsim.report import html_table
    from binsim.report import summary_tables, write_report

    run_dir = Path(run_dir)
    results = aggregate(runs, sweep)
    write_bytes_atomic(run_dir / "results.json", json_bytes(results))
    write_bytes_atomic(run_dir / "results.csv", results_csv(results).encode())
    markdown = results_markdown(results)
    write_bytes_atomic(run_dir / "results.md", markdown.encode())
    figures = plots.write_plots(results, run_dir / "plots")
    pool = [r for run in runs for r in run.records if r.method == sweep.qualitative_method]
    run_of = {id(r): run for run in runs for r in run.records}
    for k, record in enumerate(qualitative.select_pairs(pool, sweep.qualitative_pairs)):
        run = run_of[id(record)]
        png = run_dir / "qualitative" / f"pose_{k}.png"
        qualitative.pose_contour_figure(run.dataset, record, png)
        figures.append((f"{run.point.label}: scene {record.scene_id} image {record.im_id} "
                        f"pair {record.anchor} -> {record.gt_id} ({record.difficulty}); "
                        "GT green, estimate red, anchor blue", png))
    triplet = _triplet_figure(runs, sweep, run_dir, run_dir / "qualitative" / "correspondences.png", log)
    if triplet is not None:
        figures.append(("Correspondences anchor -> two instances, before and after sync (green = right under GT)", triplet))
    s = results["sweep"]
    sections = [
        ("Per point and method", f"<p>{html_escape(results['ar_kind'])} and figures in %; "
                                 f"{100 * s['confidence']:.0f}% bootstrap intervals over images (pairs of one image resampled together).</p>"
                                 + html_table(*method_rows(results))),
        ("Per point: instances, achieved visible fraction, sync gain",
         html_table(*point_rows(results)) + f"<p>{html_escape(correlation_line(results))}</p>"),
        ("AR per difficulty (pooled)", html_table(*difficulty_rows(results))),
        ("Pooled over all points", summary_tables(results["pooled"]["summaries"])),
    ]
    write_report(run_dir / "report.html", title=f"binsim stress: {sweep.name}", sections=sections, images=figures)
    return results
