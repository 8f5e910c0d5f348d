"""Regression mode of a study: compare a run's ``results.json`` with a baseline's.

Rule (:func:`compare`): a (point, method) of the baseline regresses when
``baseline AR > upper bound of the new AR's bootstrap interval + tolerance``, i.e. the
baseline lies above everything the new run's sampling noise allows, by more than the
tolerance. Points are matched by their label (the axis values).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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
