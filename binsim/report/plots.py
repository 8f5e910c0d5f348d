"""Sweep figures as PNG files (matplotlib, Agg backend), drawn from a ``results.json`` mapping.

Every function takes the results of :func:`binsim.study.aggregate.aggregate` and an output path, and
draws AR in percent with the bootstrap intervals as error bars. ``write_plots`` draws every
figure the results support and returns their paths with captions.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from binsim.eval.params import PRENCH_DIFFICULTIES, ROTATION_BINS, ROTATION_EDGES_DEG
from binsim.report.figures import pyplot, save_figure


def _yerr(intervals: Sequence[Mapping]) -> tuple[np.ndarray, np.ndarray]:
    """Centres and (2, n) asymmetric error bars in percent.

    A bar is never negative: a single image's zero-width interval can miss the mean by a
    rounding error (summed in another order), which matplotlib refuses.
    """
    value = np.array([i["value"] for i in intervals], dtype=np.float64) * 100
    low = np.array([i["low"] for i in intervals], dtype=np.float64) * 100
    high = np.array([i["high"] for i in intervals], dtype=np.float64) * 100
    return value, np.maximum(np.vstack([value - low, high - value]), 0.0)


def _lines(ax, by_method: Mapping[str, Mapping[str, Mapping]], x_of=float) -> None:
    """One error-bar line per method; groups keyed by numeric labels."""
    for method, groups in by_method.items():
        labels = sorted(groups, key=x_of)
        value, err = _yerr([groups[g] for g in labels])
        ax.errorbar([x_of(g) for g in labels], value, yerr=err, marker="o", capsize=3, label=method)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)


def _bars(ax, labels: Sequence[str], by_method: Mapping[str, Mapping[str, Mapping]]) -> None:
    """Grouped bars: one group per label, one bar per method (missing = no bar)."""
    methods = list(by_method)
    width = 0.8 / max(len(methods), 1)
    for k, method in enumerate(methods):
        present = [i for i, lab in enumerate(labels) if lab in by_method[method]]
        value, err = _yerr([by_method[method][labels[i]] for i in present])
        ax.bar(np.array(present) + (k - (len(methods) - 1) / 2) * width, value, width, yerr=err, capsize=3, label=method)
    ax.set_xticks(range(len(labels)))
    ax.set_xticklabels(labels, rotation=20 if max(map(len, labels), default=0) > 8 else 0, fontsize=8)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="y")


def ar_vs_instances(results: Mapping, path: Path) -> Path:
    """AR per instance count of the image, every method (before / after sync: prose-coarse / prose)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4))
    _lines(ax, results["pooled"]["by_inst_count"])
    ax.set_xlabel("instances of the object in the image")
    ax.set_ylabel(f"{results['ar_kind']} (%)")
    ax.set_title("AR vs instance count")
    return save_figure(fig, path)


def gain_vs_instances(results: Mapping, path: Path) -> Path:
    """Sync gain per instance count with its intervals, the pair-level trend line and Spearman rho."""
    plt = pyplot()
    pooled = results["pooled"]
    groups, corr = pooled["gain_by_inst_count"], pooled["gain_rank_correlation"]
    labels = sorted(groups, key=float)
    x = np.array([float(g) for g in labels])
    value, err = _yerr([groups[g] for g in labels])
    fig, ax = plt.subplots(figsize=(6.5, 4))
    ax.errorbar(x, value, yerr=err, marker="o", capsize=3, label="gain per instance count")
    if np.isfinite(corr["slope_per_instance"]):
        span = np.linspace(x.min(), x.max(), 50)
        ax.plot(span, 100 * (corr["slope_per_instance"] * span + corr["intercept"]), "--", label="trend (pairs)")
    ax.axhline(0.0, color="0.5", linewidth=0.8)
    after, before = results["gain_methods"]
    ax.set_xlabel("instances of the object in the image")
    ax.set_ylabel(f"{results['ar_kind']} {after} - {before} (points)")
    ax.set_title(f"sync gain vs instance count: Spearman rho = {corr['rho']:.2f} (p = {corr['p']:.2g}, n = {corr['n']})",
                 fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return save_figure(fig, path)


def ar_by_difficulty(results: Mapping, path: Path) -> Path:
    """AR per PRENCH difficulty bin (overlap with the anchor), pooled over the points."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4))
    _bars(ax, list(PRENCH_DIFFICULTIES), results["pooled"]["by_difficulty"])
    ax.set_ylabel(f"{results['ar_kind']} (%)")
    ax.set_title("AR per difficulty (easy > 0.6 > medium > 0.3 > hard overlap)")
    return save_figure(fig, path)


def ar_vs_visibility(results: Mapping, path: Path) -> Path:
    """AR per achieved visible-fraction bin of the target instance, pooled over the points."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4))
    _lines(ax, results["pooled"]["by_visib_bin"], x_of=lambda label: np.mean([float(v) for v in label.split("-")]))
    ax.set_xlabel("achieved visible fraction of the target instance (bin centre)")
    ax.set_ylabel(f"{results['ar_kind']} (%)")
    ax.set_xlim(0, 1)
    ax.set_title("AR vs achieved visible fraction")
    return save_figure(fig, path)


def ar_vs_axis(results: Mapping, key: str, path: Path) -> Path:
    """AR per value of one sweep axis (pooled over the other axes): a line if numeric, else bars."""
    plt = pyplot()
    axis = results["pooled"]["by_axis"][key]
    by_method: dict[str, dict] = {}
    for label, entry in axis["values"].items():
        for method, interval in entry["methods"].items():
            by_method.setdefault(method, {})[label] = interval
    fig, ax = plt.subplots(figsize=(6.5, 4))
    if axis["numeric"]:
        x_of = dict(zip(axis["labels"], axis["x"]))
        _lines(ax, by_method, x_of=lambda label: x_of[label])
    else:
        _bars(ax, axis["labels"], by_method)
    ax.set_xlabel(key)
    ax.set_ylabel(f"{results['ar_kind']} (%)")
    ax.set_title(f"AR vs {key}")
    return save_figure(fig, path)


def ar_vs_mask_iou(results: Mapping, path: Path) -> Path:
    """AR per point against the mean IoU of the masks its methods saw (the GT masks at 1), one
    line per method through the points in IoU order."""
    plt = pyplot()
    by_method: dict[str, dict] = {}
    for point in results["points"]:
        quality = point.get("mask_quality")
        iou = 1.0 if not quality else float(quality["mean_iou"])
        for method, figures in point["methods"].items():
            by_method.setdefault(method, {})[f"{iou!r}|{point['id']}"] = figures["ar"]
    fig, ax = plt.subplots(figsize=(6.5, 4))
    _lines(ax, by_method, x_of=lambda label: float(label.split("|")[0]))
    ax.set_xlabel("mean IoU of the masks the method saw (GT masks = 1)")
    ax.set_ylabel(f"{results['ar_kind']} (%)")
    ax.set_title("AR vs mask quality")
    return save_figure(fig, path)


def _method_panel(ax, method: str, ylabel: str, xlabel: str = "instances") -> None:
    """Title, axis labels, legend and grid of one per-method panel."""
    ax.set_title(method, fontsize=9)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)


def runtime_vs_instances(results: Mapping, path: Path) -> Path:
    """Mean seconds per stage per method call vs instance count, one panel per method (log y)."""
    plt = pyplot()
    timings = results["pooled"]["timings_by_inst_count"]
    fig, axes = plt.subplots(1, len(timings), figsize=(4.5 * len(timings), 3.8), squeeze=False)
    for ax, (method, by_count) in zip(axes[0], timings.items()):
        counts = sorted(by_count, key=float)
        stages = sorted({s for c in counts for s in by_count[c]})
        for stage in stages:
            seconds = np.array([by_count[c].get(stage, 0.0) for c in counts])
            if np.any(seconds > 1e-4):
                ax.plot([float(c) for c in counts], np.maximum(seconds, 1e-4), marker="o", label=stage)
        ax.set_yscale("log")
        _method_panel(ax, method, "seconds per image")
    return save_figure(fig, path)


def precision_vs_instances(results: Mapping, path: Path) -> Path:
    """Correspondence precision per stage vs instance count (chance dashed, co-visibility ceiling
    dotted), one panel per method that declares its matches."""
    by_method = {method: {float(c): summary for c, summary in by_count.items()}
                 for method, by_count in results["pooled"]["precision_by_inst_count"].items()}
    return _precision_panels(by_method, "instances", None, path)


def precision_vs_rotation(results: Mapping, path: Path) -> Path:
    """Correspondence precision per stage vs the pair's relative rotation (bins of
    :data:`binsim.eval.params.ROTATION_EDGES_DEG`, at their centres), as :func:`precision_vs_instances`."""
    centres = {label: (lo + hi) / 2 for label, lo, hi in zip(ROTATION_BINS, ROTATION_EDGES_DEG[:-1], ROTATION_EDGES_DEG[1:])}
    by_method = {}
    for method, summary in results["pooled"]["summaries"].items():
        bins = summary.get("correspondences_by_rotation", {})
        if bins:
            by_method[method] = {centres[label]: bins[label] for label in bins}
    ticks = sorted({x for bins in by_method.values() for x in bins})
    return _precision_panels(by_method, "relative rotation (deg, bin centres)", ticks, path)


def _precision_panels(by_method: Mapping[str, Mapping[float, Mapping]], xlabel: str, ticks, path: Path) -> Path:
    """One panel per method: precision per stage (solid), its chance (dashed) and the co-visibility
    ceiling (dotted) over x, from :func:`binsim.runner.summaries.correspondence_summary` mappings."""
    plt = pyplot()
    fig, axes = plt.subplots(1, len(by_method), figsize=(4.5 * len(by_method), 3.8), squeeze=False)
    for ax, (method, by_x) in zip(axes[0], by_method.items()):
        x = sorted(by_x)
        by_stage = {v: {f["stage"]: f for f in by_x[v]["stages"]} for v in x}
        stages = list(dict.fromkeys(s for v in x for s in by_stage[v]))
        for k, stage in enumerate(stages):
            colour = f"C{k}"
            cells = [by_stage[v].get(stage, {}) for v in x]
            value = lambda key: [100 * v if (v := cell.get(key)) is not None else np.nan for cell in cells]  # noqa: E731
            ax.plot(x, value("precision"), marker="o", color=colour, label=stage)
            ax.plot(x, value("chance"), "--", marker="x", color=colour, linewidth=0.8)
        ceiling = [100 * by_x[v]["covisibility"] if by_x[v]["covisibility"] is not None else np.nan for v in x]
        ax.plot(x, ceiling, ":", marker="s", color="0.3", label="co-visibility ceiling")
        _method_panel(ax, method, "right matches (%); chance dashed", xlabel)
        if ticks is not None:
            ax.set_xticks(ticks)
    return save_figure(fig, path)


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", text).strip("_")


def write_plots(results: Mapping, folder: Path) -> list[tuple[str, Path]]:
    """Every figure the results support, as (caption, path); the gain plot needs the sweep's gain pair."""
    folder = Path(folder)
    out = [
        ("AR vs instance count (prose-coarse = before sync, prose = after)", ar_vs_instances(results, folder / "ar_vs_instances.png")),
    ]
    if "gain_by_inst_count" in results["pooled"]:
        out.append(("Sync gain vs instance count", gain_vs_instances(results, folder / "gain_vs_instances.png")))
    out.append(("AR per difficulty bin", ar_by_difficulty(results, folder / "ar_by_difficulty.png")))
    out.append(("AR vs achieved visible fraction", ar_vs_visibility(results, folder / "ar_vs_visible_fraction.png")))
    for key in results["pooled"]["by_axis"]:
        out.append((f"AR vs {key}", ar_vs_axis(results, key, folder / f"ar_vs_{_slug(key)}.png")))
    if any(point.get("mask_quality") for point in results["points"]):
        out.append(("AR vs mask quality (mean IoU of the predicted masks)",
                    ar_vs_mask_iou(results, folder / "ar_vs_mask_iou.png")))
    out.append(("Runtime per stage vs instance count", runtime_vs_instances(results, folder / "runtime_vs_instances.png")))
    if results["pooled"]["precision_by_inst_count"]:
        out.append(("Correspondence precision per stage vs instance count",
                    precision_vs_instances(results, folder / "precision_vs_instances.png")))
    if any(s.get("correspondences_by_rotation") for s in results["pooled"]["summaries"].values()):
        out.append(("Correspondence precision per stage vs relative rotation of the pair",
                    precision_vs_rotation(results, folder / "precision_vs_rotation.png")))
    return out
