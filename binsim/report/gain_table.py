"""The headline and gain tables of a study, and the sentence on the gain's trend.

The headline table answers the sweep's question in one row per point: AR of every method and
the gain. The gain table adds the achieved visible fraction. The gain is AR(after) - AR(before)
of the sweep's ``gain`` methods with its paired bootstrap interval (:mod:`binsim.study.aggregate`);
one sentence adds its rank correlation with the instance count.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from binsim.report.table import Column, Table


def _gain_column(results: Mapping[str, Any]) -> Column:
    gain = results["gain_methods"]
    return Column("gain", f"gain {gain[0]} - {gain[1]} [CI]" if gain else "gain", "gain")


def _instances(point: Mapping[str, Any]) -> str | None:
    """Instances per image of a point: mean (max)."""
    n = point["inst_count"]
    return f"{n['mean']:.1f} ({n['max']:.0f})" if n["n"] else None


def headline_table(results: Mapping[str, Any]) -> Table:
    """One row per point: instances mean (max), AR [CI] of every method (one column each), gain [CI]."""
    methods = [m["name"] for m in results["sweep"]["methods"]]
    columns = [Column("point", "point"), Column("settings", "settings"), Column("instances", "instances mean (max)"),
               *[Column(m, f"{m} {results['ar_kind']} [CI]", "ci") for m in methods], _gain_column(results)]
    rows = [[point["id"], point["label"], _instances(point), *[point["methods"][m]["ar"] for m in methods], point["gain"]]
            for point in results["points"]]
    return Table.build(columns, rows)


def gain_table(results: Mapping[str, Any]) -> Table:
    """One row per point: instances mean (max), visible fraction mean and median [p10, p90], gain."""
    columns = [Column("point", "point"), Column("settings", "settings"), Column("instances", "instances mean (max)"),
               Column("visib_mean", "visible fraction mean"), Column("visib_spread", "median [p10, p90]"),
               _gain_column(results)]
    rows = []
    for point in results["points"]:
        v = point["visib_fract"]
        rows.append([
            point["id"], point["label"], _instances(point), f"{v['mean']:.2f}" if v["n"] else None,
            f"{v['median']:.2f} [{v['p10']:.2f}, {v['p90']:.2f}]" if v["n"] else None, point["gain"],
        ])
    return Table.build(columns, rows)


def correlation_line(results: Mapping[str, Any]) -> str:
    """One sentence on the rank correlation of the gain with the instance count."""
    corr = results["pooled"].get("gain_rank_correlation")
    if not corr:
        return "No gain: the sweep declares no gain methods, or they share no pair."
    if not np.isfinite(corr["rho"]):
        return f"Gain vs instance count over {corr['n']} pairs: rank correlation undefined (< 3 pairs or one count)."
    return (f"Gain vs instance count over {corr['n']} pairs: Spearman rho = {corr['rho']:.3f} (p = {corr['p']:.3g}); "
            f"trend {100 * corr['slope_per_instance']:+.2f} AR points per instance.")
