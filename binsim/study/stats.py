"""Uncertainty of sweep figures: per-pair AR scores, bootstrap intervals, rank correlation.

BOP19 AR is linear in the targets: every recall is ``correct targets / targets``, so
``AR = mean over targets of s``, where a target's score ``s`` is the mean of its correctness
fractions over the VSD (tau x threshold), MSSD and MSPD thresholds. Resampling per-pair scores
therefore bootstraps AR exactly, and the synchronisation gain ``AR(after) - AR(before)`` is the
mean of paired score differences (the same anchor -> instance pair scored for both methods).

Pairs of one image share an anchor and a pile, so they are not independent: the bootstrap
resamples whole images (cluster bootstrap; percentile intervals) when it is given each pair's
image, and single pairs otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from binsim.eval.target_errors import TargetErrors
from binsim.eval.scoring import correct_mspd, correct_mssd, correct_vsd

#: Resamples drawn per vectorised batch (bounds memory at batch x n indices).
_BATCH = 200


def pair_scores(targets: Sequence[TargetErrors], *, vsd: bool = True) -> np.ndarray:
    """Each target's contribution to AR (AR = the mean of the returned scores).

    Parameters
    ----------
    targets : sequence of TargetErrors
        All with VSD errors (score = mean of the VSD, MSSD and MSPD fractions) or none (score =
        mean of the MSSD and MSPD fractions: the AR without VSD).
    vsd : bool, optional
        False: the AR without VSD even for targets that carry VSD errors.

    Returns
    -------
    (n,) float64 in [0, 1]
    """
    targets = list(targets)
    if not targets:
        return np.zeros(0)
    with_vsd = [t.errors.vsd is not None for t in targets]
    if any(with_vsd) and not all(with_vsd):
        raise ValueError(f"`targets` must all carry VSD errors or none; got {sum(with_vsd)} of {len(targets)} with VSD")
    parts = [correct_mssd(targets).mean(axis=1), correct_mspd(targets).mean(axis=1)]
    if vsd and all(with_vsd):
        parts.append(correct_vsd(targets).mean(axis=(1, 2)))
    return np.mean(parts, axis=0)


@dataclass(frozen=True)
class Interval:
    """A statistic with its bootstrap percentile interval.

    Attributes
    ----------
    value : float
        The statistic on the full sample (NaN when the sample is empty).
    low, high : float
        Interval bounds at ``confidence``.
    n : int
        Sample size.
    confidence : float
    """

    value: float
    low: float
    high: float
    n: int
    confidence: float

    def to_dict(self) -> dict[str, float]:
        return {"value": self.value, "low": self.low, "high": self.high, "n": self.n, "confidence": self.confidence}


def bootstrap_mean(
    values,
    *,
    groups=None,
    samples: int = 1000,
    confidence: float = 0.95,
    rng: np.random.Generator | int | None = None,
) -> Interval:
    """Bootstrap percentile interval of the mean, resampling whole groups when given.

    Parameters
    ----------
    values : (n,) float
        Sample (per-pair AR scores or paired score differences).
    groups : (n,) hashable labels, optional
        Cluster of each value (e.g. its image); clusters are resampled with replacement and the
        statistic is the mean over all values of the drawn clusters. Default: every value is its
        own cluster.
    samples : int
        Bootstrap resamples.
    confidence : float
        Two-sided level in (0, 1).
    rng : numpy.random.Generator or int, optional
        Resampling stream (``np.random.default_rng(rng)``).

    Returns
    -------
    Interval
        NaNs for an empty sample; a zero-width interval for a single cluster. ``n`` counts values.
    """
    values = np.asarray(values, dtype=np.float64).reshape(-1)
    if samples < 1:
        raise ValueError(f"`samples` must be >= 1; got {samples}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"`confidence` must be in (0, 1); got {confidence}")
    n = len(values)
    if n == 0:
        return Interval(float("nan"), float("nan"), float("nan"), 0, confidence)
    if groups is None:
        sums, counts = values, np.ones(n)
    else:
        labels = list(groups)
        if len(labels) != n:
            raise ValueError(f"`groups` must have one label per value ({n}); got {len(labels)}")
        index = {label: i for i, label in enumerate(dict.fromkeys(labels))}
        cluster = np.array([index[label] for label in labels])
        sums = np.bincount(cluster, weights=values)
        counts = np.bincount(cluster).astype(np.float64)
    rng = np.random.default_rng(rng)
    k = len(sums)
    means = np.empty(samples)
    for start in range(0, samples, _BATCH):
        stop = min(start + _BATCH, samples)
        drawn = rng.integers(0, k, size=(stop - start, k))
        means[start:stop] = sums[drawn].sum(axis=1) / counts[drawn].sum(axis=1)
    tail = 100.0 * (1.0 - confidence) / 2.0
    low, high = np.percentile(means, [tail, 100.0 - tail])
    return Interval(float(values.mean()), float(low), float(high), n, confidence)


def image_of(key: tuple) -> tuple[int, int]:
    """The (scene, image) cluster of a pair key (:attr:`binsim.runner.records.PairRecord.key`)."""
    return key[0], key[1]


def paired_differences(after: dict, before: dict) -> tuple[list, np.ndarray]:
    """Score differences ``after - before`` on the pairs both methods were scored on.

    Parameters
    ----------
    after, before : mapping pair key -> float
        Per-pair scores of the two methods (keys: :attr:`binsim.runner.records.PairRecord.key`).

    Returns
    -------
    keys : list of pair keys (sorted)
    differences : (n,) float64
    """
    keys = sorted(set(after) & set(before))
    return keys, np.array([after[k] - before[k] for k in keys], dtype=np.float64)


def spearman(x, y) -> tuple[float, float]:
    """Spearman rank correlation and its two-sided p-value (NaN when either input is constant).

    Parameters
    ----------
    x, y : (n,) float
        Paired observations (ties get average ranks).
    """
    from scipy.stats import spearmanr

    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    if x.shape != y.shape or x.ndim != 1:
        raise ValueError(f"`x` and `y` must be 1-D of equal length; got shapes {x.shape} and {y.shape}")
    if len(x) < 3 or np.all(x == x[0]) or np.all(y == y[0]):
        return float("nan"), float("nan")
    result = spearmanr(x, y)
    return float(result.statistic), float(result.pvalue)


def trend_line(x, y, weights=None) -> tuple[float, float]:
    """Weighted least-squares line ``y = slope * x + intercept``; returns (slope, intercept).

    Parameters
    ----------
    x, y : (n,) float
    weights : (n,) float, optional
        E.g. pairs per group; uniform when None. NaNs when fewer than two distinct x.
    """
    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    w = np.ones_like(x) if weights is None else np.asarray(weights, dtype=np.float64)
    if len(np.unique(x)) < 2:
        return float("nan"), float("nan")
    slope, intercept = np.polyfit(x, y, 1, w=np.sqrt(w))
    return float(slope), float(intercept)
