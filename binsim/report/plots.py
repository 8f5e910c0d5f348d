"""Sweep figures as PNG files (matplotlib, Agg backend), drawn from a ``results.json`` mapping.

Every function takes the results of :func:`binsim.study.aggregate.aggregate` and an output path, and
draws AR in percent with the bootstrap intervals as error bars. ``write_plots`` draws every
figure the results support and returns them as :class:`binsim.report.figures.Figure` with
captions that say what to read from each.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from binsim.eval.params import CORRESPONDENCE_TOL_DIAMETER_FRACTION, PRENCH_DIFFICULTIES
from binsim.report.figures import Figure, pyplot, save_figure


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


def _ar_axis(ax, results: Mapping) -> None:
    """The y axis of an AR plot: its kind, in %, over the whole 0-100 range (no magnified gaps)."""
    ax.set_ylabel(f"{results['ar_kind']} (%)")
    ax.set_ylim(-2, 102)


def _instances_axis(ax) -> None:
    """An x axis of instance counts: its label and whole-number ticks only."""
    from matplotlib.ticker import MaxNLocator

    ax.set_xlabel("instances of the object in the image")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))


def ar_vs_instances(results: Mapping, path: Path) -> Path:
    """AR per instance count of the image, every method (before / after sync: prose-coarse / prose)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4))
    _lines(ax, results["pooled"]["by_inst_count"])
    _instances_axis(ax)
    _ar_axis(ax, results)
    ax.set_title("AR vs instance count")
    return save_figure(fig, path)


#: The gain axis spans at least +-this many AR points, so that a fraction of a point does not
#: fill the plot as if it were large.
GAIN_AXIS_MIN_POINTS = 5.0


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
    low, high = ax.get_ylim()
    ax.set_ylim(min(low, -GAIN_AXIS_MIN_POINTS), max(high, GAIN_AXIS_MIN_POINTS))
    after, before = results["gain_methods"]
    _instances_axis(ax)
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
    _ar_axis(ax, results)
    ax.set_title("AR per difficulty (easy > 0.6 > medium > 0.3 > hard overlap)")
    return save_figure(fig, path)


def ar_vs_visibility(results: Mapping, path: Path) -> Path:
    """AR per achieved visible-fraction bin of the target instance, pooled over the points."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 4))
    _lines(ax, results["pooled"]["by_visib_bin"], x_of=lambda label: np.mean([float(v) for v in label.split("-")]))
    ax.set_xlabel("achieved visible fraction of the target instance (bin centre)")
    _ar_axis(ax, results)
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
    _ar_axis(ax, results)
    ax.set_title(f"AR vs {key}")
    return save_figure(fig, path)


#: Stages drawn by name in the runtime plot; the others of a method are summed as "other".
RUNTIME_STAGES_SHOWN = 3
#: Colours of those stages: not the first cycle colours, which stand for methods in the AR plots.
_STAGE_COLOURS = ("tab:purple", "tab:brown", "tab:olive")


def _stage_bars(ax, groups: Sequence[str], stages: Sequence[str], value, *, marker=None) -> None:
    """Grouped bars: one group per stage (x), one bar per group label (colour, legend).

    ``value(group, stage)`` gives a bar's height (NaN = no bar); ``marker(group, stage)``, when
    given, a level drawn as a black tick on the bar (e.g. chance).
    """
    width = 0.8 / max(len(groups), 1)
    for k, group in enumerate(groups):
        x = np.arange(len(stages)) + (k - (len(groups) - 1) / 2) * width
        ax.bar(x, [value(group, s) for s in stages], width, color=f"C{k}", label=group)
        if marker is not None:
            ax.scatter(x, [marker(group, s) for s in stages], marker="_", s=120, color="k", linewidths=1.5, zorder=3)
    ax.set_xticks(range(len(stages)))
    ax.set_xticklabels([s.replace("_", " ") for s in stages], rotation=30, ha="right", fontsize=8)
    ax.grid(alpha=0.3, axis="y")


def ar_vs_mask_iou(results: Mapping, path: Path) -> Path:
    """AR per point against the mean IoU of the masks its methods saw (the GT masks at 1), one
    line per method and setting of the other axes (e.g. per base scenario), through its points
    in IoU order."""
    plt = pyplot()
    by_line: dict[str, dict] = {}
    for point in results["points"]:
        quality = point.get("mask_quality")
        iou = 1.0 if not quality else float(quality["mean_iou"])
        others = ", ".join(f"{key}={label}" for key, label in point["setting_labels"].items() if key != "masks")
        for method, figures in point["methods"].items():
            line = f"{method} ({others})" if others else method
            by_line.setdefault(line, {})[f"{iou!r}|{point['id']}"] = figures["ar"]
    fig, ax = plt.subplots(figsize=(6.5, 4))
    _lines(ax, by_line, x_of=lambda label: float(label.split("|")[0]))
    ax.set_xlabel("mean IoU of the masks the method saw (GT masks = 1)")
    _ar_axis(ax, results)
    ax.set_title("AR vs mask quality")
    return save_figure(fig, path)


def runtime_vs_instances(results: Mapping, path: Path) -> Path:
    """Mean seconds per image per method and instance count, stacked by stage: the
    :data:`RUNTIME_STAGES_SHOWN` slowest stages over all methods by name, the rest as "other"."""
    plt = pyplot()
    timings = results["pooled"]["timings_by_inst_count"]
    totals: dict[str, float] = {}
    for by_count in timings.values():
        for stages in by_count.values():
            for stage, seconds in stages.items():
                totals[stage] = totals.get(stage, 0.0) + seconds
    shown = sorted(totals, key=totals.get, reverse=True)[:RUNTIME_STAGES_SHOWN]
    counts = sorted({c for by_count in timings.values() for c in by_count}, key=float)
    methods = list(timings)
    fig, ax = plt.subplots(figsize=(6.5, 4))
    width = 0.8 / max(len(methods), 1)
    for m, method in enumerate(methods):
        x = np.arange(len(counts)) + (m - (len(methods) - 1) / 2) * width
        cells = [timings[method].get(c, {}) for c in counts]
        bottom = np.zeros(len(counts))
        for k, stage in enumerate([*shown, "other"]):
            seconds = np.array([sum(v for s, v in cell.items() if s not in shown) if stage == "other"
                                else cell.get(stage, 0.0) for cell in cells])
            ax.bar(x, seconds, width, bottom=bottom, color=_STAGE_COLOURS[k] if stage != "other" else "0.75",
                   edgecolor="white", label=stage.replace("_", " ") if m == 0 else None)
            bottom += seconds
        for xi, top in zip(x, bottom):
            ax.text(xi, top, method, rotation=90, ha="center", va="bottom", fontsize=7)
    ax.set_xticks(range(len(counts)))
    ax.set_xticklabels(counts)
    ax.set_xlabel("instances of the object in the image")
    ax.set_ylabel("seconds per image (mean)")
    ax.margins(y=0.25)
    ax.set_title("runtime per stage (bars labelled by method)", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="y")
    return save_figure(fig, path)


def precision_vs_instances(results: Mapping, path: Path) -> Path:
    """Correspondence precision per stage, one bar per instance count, one panel per method that
    declares its matches (chance as black ticks)."""
    by_method = {method: dict(sorted(by_count.items(), key=lambda item: float(item[0])))
                 for method, by_count in results["pooled"]["precision_by_inst_count"].items()}
    return _precision_panels(by_method, "instances", path)


def precision_vs_rotation(results: Mapping, path: Path) -> Path:
    """Correspondence precision per stage, one bar per relative-rotation bin of the pair
    (:data:`binsim.eval.params.ROTATION_BINS`), as :func:`precision_vs_instances`."""
    by_method = {method: summary["correspondences_by_rotation"]
                 for method, summary in results["pooled"]["summaries"].items()
                 if summary.get("correspondences_by_rotation")}
    return _precision_panels(by_method, "rotation", path)


def _precision_panels(by_method: Mapping[str, Mapping[str, Mapping]], group_name: str, path: Path) -> Path:
    """One panel per method: precision (%) per stage in pipeline order, one bar per group
    (``group_name`` in the legend title), chance as black ticks; the groups' co-visibility
    ceilings in the panel title. Summaries are :func:`binsim.runner.summaries.correspondence_summary`
    mappings by group label."""
    plt = pyplot()
    fig, axes = plt.subplots(1, len(by_method), figsize=(4.5 * len(by_method), 3.8), squeeze=False, sharey=True)
    for ax, (method, by_group) in zip(axes[0], by_method.items()):
        groups = list(by_group)
        cells = {g: {f["stage"]: f for f in by_group[g]["stages"]} for g in groups}
        stages = list(dict.fromkeys(s for g in groups for s in cells[g]))
        percent = lambda key: lambda g, s: 100 * v if (v := cells[g].get(s, {}).get(key)) is not None else np.nan  # noqa: E731
        _stage_bars(ax, groups, stages, percent("precision"), marker=percent("chance"))
        ceilings = ", ".join(f"{g}: {100 * c:.0f}%" for g in groups if (c := by_group[g]["covisibility"]) is not None)
        ax.set_title(f"{method} (ceiling {ceilings})", fontsize=8)
        ax.legend(title=group_name, fontsize=7, title_fontsize=7)
    axes[0][0].set_ylabel("right matches (%); chance = black tick")
    return save_figure(fig, path)


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", text).strip("_")


_PRECISION = ("Share of a stage's matches whose target lies within {tol} x diameter of the true counterpart, per "
              "stage in pipeline order, {bars}; black ticks: chance (random targets); panel titles: the co-visibility "
              "ceiling. Read: {read}")
#: Caption of each figure of :func:`write_plots` by key (``axis:KEY`` under ``axis``): what it
#: shows, then what to read from it.
CAPTIONS = {
    "ar_vs_instances": "AR per method against the number of instances of the object in the image; {ci}. "
                       "Read: {compare}.",
    "gain_vs_instances": "Sync gain AR({after}) - AR({before}) per instance count ({ci}, paired) and its trend over "
                         "pairs (dashed). Read: above zero, synchronisation helps; a rising trend, it helps more in "
                         "bigger piles (Spearman rho in the title).",
    "ar_by_difficulty": "AR per PRENCH difficulty of the pair (overlap of what the anchor and the target show: "
                        "easy > 0.6 > medium > 0.3 > hard), pooled over the points; {ci}. Read: how far each method "
                        "falls from easy to hard pairs.",
    "ar_vs_visible_fraction": "AR against the visible fraction of the target instance (bins of 0.2); {ci}. Read: how "
                              "much of an instance each method needs to see.",
    "axis": "AR per value of the sweep axis {axis}, pooled over the other axes; {ci}. Read: the effect of {axis} alone.",
    "ar_vs_mask_iou": "AR per point against the mean IoU of the masks its methods saw (GT masks at 1), one line per "
                      "method; {ci}. Read: how much AR a method loses per point of mask quality.",
    "runtime": "Mean seconds per image, stacked by stage (the {shown} slowest stages by name, the rest grey), per "
               "method and instance count. Read: which stage dominates and how it grows with the pile.",
    "precision_vs_instances": _PRECISION.format(
        tol="{tol}", bars="one bar per instance count",
        read="which stage lifts precision above chance, and whether it holds in bigger piles."),
    "precision_vs_rotation": _PRECISION.format(
        tol="{tol}", bars="one bar per bin of the pair's relative rotation (GT turn from anchor to target, degrees)",
        read="whether matching survives large turns between the anchor and the target."),
}


def write_plots(results: Mapping, folder: Path) -> list[Figure]:
    """Every figure the results support, each with a caption that says what to read from it.

    Keys: ``ar_vs_instances``, ``gain_vs_instances`` (needs the sweep's gain pair),
    ``ar_by_difficulty``, ``ar_vs_visible_fraction``, ``axis:KEY`` per sweep axis but
    ``instances`` (drawn from the images' own counts by ``ar_vs_instances``), ``runtime``, and for
    methods that declare their matches ``precision_vs_instances`` and ``precision_vs_rotation``.
    """
    folder = Path(folder)
    gain = results["gain_methods"] or ("", "")
    words = {"ci": f"bars: {100 * results['sweep']['confidence']:.0f}% bootstrap intervals over images",
             "after": gain[0], "before": gain[1], "tol": CORRESPONDENCE_TOL_DIAMETER_FRACTION,
             "compare": (f"whether {gain[0]} (with synchronisation) stays above {gain[1]} (without) as piles grow"
                         if results["gain_methods"] else "where the methods separate as piles grow")}

    def figure(name: str, png: Path, **more: str) -> Figure:
        return Figure(name, CAPTIONS[name.split(":")[0]].format(**words, **more), png)

    out = [figure("ar_vs_instances", ar_vs_instances(results, folder / "ar_vs_instances.png"))]
    if "gain_by_inst_count" in results["pooled"]:
        out.append(figure("gain_vs_instances", gain_vs_instances(results, folder / "gain_vs_instances.png")))
    out.append(figure("ar_by_difficulty", ar_by_difficulty(results, folder / "ar_by_difficulty.png")))
    out.append(figure("ar_vs_visible_fraction", ar_vs_visibility(results, folder / "ar_vs_visible_fraction.png")))
    for key in results["pooled"]["by_axis"]:
        if key != "instances":
            out.append(figure(f"axis:{key}", ar_vs_axis(results, key, folder / f"ar_vs_{_slug(key)}.png"), axis=key))
    if any(point.get("mask_quality") for point in results["points"]):
        out.append(figure("ar_vs_mask_iou", ar_vs_mask_iou(results, folder / "ar_vs_mask_iou.png")))
    out.append(figure("runtime", runtime_vs_instances(results, folder / "runtime_vs_instances.png"),
                      shown=str(RUNTIME_STAGES_SHOWN)))
    if results["pooled"]["precision_by_inst_count"]:
        out.append(figure("precision_vs_instances", precision_vs_instances(results, folder / "precision_vs_instances.png")))
    if any(s.get("correspondences_by_rotation") for s in results["pooled"]["summaries"].values()):
        out.append(figure("precision_vs_rotation", precision_vs_rotation(results, folder / "precision_vs_rotation.png")))
    return out
