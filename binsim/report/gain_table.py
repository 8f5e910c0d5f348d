"""The gain table of a study: per point the instances, the achieved visible fraction and the gain.

The gain is AR(after) - AR(before) of the sweep's ``gain`` methods with its paired bootstrap
interval (:mod:`binsim.study.aggregate`); one sentence adds its rank correlation with the
instance count.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from binsim.report.table import Column, Table


def gain_table(results: Mapping[str, Any]) -> Table:
    """One row per point: instances mean (max), visible fraction mean and median [p10, p90], gain."""
    gain = results["gain_methods"]
    columns = [Column("point", "point"), Column("settings", "settings"), Column("instances", "instances mean (max)"),
               Column("visib_mean", "visible fraction mean"), Column("visib_spread", "median [p10, p90]"),
               Column("gain", f"gain {gain[0]} - {gain[1]} [CI]" if gain else "gain", "gain")]
    rows = []
    for point in results["points"]:
        v, n = point["visib_fract"], point["inst_count"]
        rows.append([
            point["id"], point["label"], f"{n['mean']:.1f} ({n['max']:.0f})" if n["n"] else None,
            f"{v['mean']:.2f}" if v["n"] else None,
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
