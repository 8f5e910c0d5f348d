"""Recall per threshold, BOP19 average recall and the paper's figures.

Pooling as bop_toolkit's ``eval_bop19_pose.py`` / ``eval_calc_scores.py``:
all targets given are pooled (no per-object averaging); the recall at a
threshold is ``correct targets / targets`` (0 when there are no targets); a
target without an estimate is wrong at every threshold; correctness is a
strict ``error < threshold`` after normalisation (MSSD, ADD, ADI divided by
the diameter, MSPD multiplied by 640 / image width). AR_VSD averages the
10 taus x 10 thresholds recalls, AR_MSSD and AR_MSPD their 10 recalls, and
AR = mean(AR_VSD, AR_MSSD, AR_MSPD). AR_without_VSD = mean(AR_MSSD, AR_MSPD)
is the figure for datasets where bop_toolkit leaves VSD out (XYZ-IBD).

Each record holds the errors of the estimate assigned to its target (one
estimate per target, as binsim's anchor->instance pairs). For BOP results with
several unlabelled instances of one object in an image, count correctness with
:func:`binsim.eval.matching.match_correct` and pool it with :func:`recall`.
"""

from dataclasses import dataclass
from typing import Optional

import numpy as np

from binsim.eval._checks import as_array, read_only
from binsim.eval.params import (
    ADDS_THRESHOLD,
    MSPD_REFERENCE_WIDTH_PX,
    MSPD_THRESHOLDS_PX,
    MSSD_THRESHOLDS,
    VSD_THRESHOLDS,
)
from binsim.eval.target_errors import TargetErrors


def normalized_mspd(mspd_px, im_width_px):
    """MSPD in pixels of a 640-pixel-wide image: ``(640 / width) * mspd``."""
    return (MSPD_REFERENCE_WIDTH_PX / im_width_px) * mspd_px


def recall(correct):
    """Pooled recall per threshold.

    Parameters
    ----------
    correct : (n_targets, ...) bool
        Correctness of each target at each threshold (any trailing shape).

    Returns
    -------
    (...) float64
        ``count(correct) / n_targets`` over the first axis, 0 when ``n_targets == 0``.
    """
    correct = np.asarray(correct, dtype=bool)
    if len(correct) == 0:
        return np.zeros(correct.shape[1:])
    return np.count_nonzero(correct, axis=0) / float(len(correct))


def _thresholds(values, name):
    return as_array(values, name, (None,))


def correct_vsd(records, *, thresholds=VSD_THRESHOLDS):
    """VSD correctness ``(n, n_taus, T)`` bool: ``vsd[tau] < threshold``."""
    thresholds = _thresholds(thresholds, "thresholds")
    missing = [i for i, r in enumerate(records) if r.errors.vsd is None]
    if missing:
        raise ValueError(f"every record must have VSD errors; records {missing[:5]} have `vsd` None")
    vsd = np.stack([r.errors.vsd for r in records]) if records else np.zeros((0, 0))
    return vsd[:, :, None] < thresholds[None, None, :]


def correct_mssd(records, *, thresholds=MSSD_THRESHOLDS):
    """MSSD correctness ``(n, T)`` bool: ``mssd / diameter < threshold``."""
    thresholds = _thresholds(thresholds, "thresholds")
    errors = np.array([r.errors.mssd_m / r.diameter_m for r in records])
    return errors.reshape(-1, 1) < thresholds[None, :]


def correct_mspd(records, *, thresholds_px=MSPD_THRESHOLDS_PX):
    """MSPD correctness ``(n, T)`` bool: ``(640 / width) * mspd < threshold``."""
    thresholds = _thresholds(thresholds_px, "thresholds_px")
    errors = np.array([normalized_mspd(r.errors.mspd_px, r.im_width_px) for r in records])
    return errors.reshape(-1, 1) < thresholds[None, :]


def correct_adds(records, *, threshold=ADDS_THRESHOLD):
    """ADD(S) correctness ``(n,)`` bool: ADI (symmetric) or ADD, divided by the diameter, ``< threshold``."""
    errors = [(r.errors.adi_m if r.symmetric else r.errors.add_m) / r.diameter_m for r in records]
    return np.array(errors).reshape(-1) < threshold


@dataclass(frozen=True)
class Summary:
    """Every figure of a set of targets (fractions in [0, 1]; RE degrees, TE metres).

    Attributes
    ----------
    n_targets : int
        Number of targets pooled.
    n_estimated : int
        Targets that have an estimate.
    recall_vsd : (n_taus, T) float64 or None
        VSD recall per tau and threshold; None when VSD was not evaluated.
    recall_mssd, recall_mspd : (T,) float64
        Recall per threshold.
    ar_vsd : float or None
        Mean of ``recall_vsd``.
    ar_mssd, ar_mspd : float
        Means of ``recall_mssd``, ``recall_mspd``.
    ar : float or None
        BOP19 AR = mean(AR_VSD, AR_MSSD, AR_MSPD); None without VSD.
    ar_without_vsd : float
        mean(AR_MSSD, AR_MSPD) (the AR of datasets where BOP leaves VSD out).
    adds_accuracy : float
        Fraction of targets with ADD(S) < 0.1 diameter.
    re_mean_deg, re_median_deg, te_mean_m, te_median_m : float
        Over the targets that have an estimate (NaN when none has).
    """

    n_targets: int
    n_estimated: int
    recall_vsd: Optional[np.ndarray]
    recall_mssd: np.ndarray
    recall_mspd: np.ndarray
    ar_vsd: Optional[float]
    ar_mssd: float
    ar_mspd: float
    ar: Optional[float]
    ar_without_vsd: float
    adds_accuracy: float
    re_mean_deg: float
    re_median_deg: float
    te_mean_m: float
    te_median_m: float

    def to_dict(self):
        """The figures as a JSON-ready dict (arrays as nested lists)."""
        out = {}
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            out[name] = value.tolist() if isinstance(value, np.ndarray) else value
        return out


def _mean_and_median(values):
    if len(values) == 0:
        return float("nan"), float("nan")
    return float(np.mean(values)), float(np.median(values))


def summarize(
    records,
    *,
    vsd_thresholds=VSD_THRESHOLDS,
    mssd_thresholds=MSSD_THRESHOLDS,
    mspd_thresholds_px=MSPD_THRESHOLDS_PX,
    adds_threshold=ADDS_THRESHOLD,
):
    """Pool targets into every figure.

    Parameters
    ----------
    records : sequence of binsim.eval.target_errors.TargetErrors
        Targets to pool. Either all or none carry VSD errors.
    vsd_thresholds, mssd_thresholds, mspd_thresholds_px : sequence of float, optional
        Correctness thresholds (BOP19 defaults).
    adds_threshold : float, optional
        ADD(S) threshold as a fraction of the diameter.

    Returns
    -------
    Summary
    """
    records = list(records)
    with_vsd = [r.errors.vsd is not None for r in records]
    if any(with_vsd) and not all(with_vsd):
        raise ValueError(
            f"`records` must all carry VSD errors or none; got {sum(with_vsd)} of {len(records)} with VSD"
        )
    has_vsd = bool(records) and all(with_vsd)
    recall_vsd = recall(correct_vsd(records, thresholds=vsd_thresholds)) if has_vsd else None
    recall_mssd = recall(correct_mssd(records, thresholds=mssd_thresholds))
    recall_mspd = recall(correct_mspd(records, thresholds_px=mspd_thresholds_px))
    ar_vsd = float(np.mean(recall_vsd.ravel())) if has_vsd else None
    ar_mssd = float(np.mean(recall_mssd))
    ar_mspd = float(np.mean(recall_mspd))
    estimated = [r for r in records if r.errors.estimated]
    re_mean, re_median = _mean_and_median([r.errors.re_deg for r in estimated])
    te_mean, te_median = _mean_and_median([r.errors.te_m for r in estimated])
    return Summary(
        n_targets=len(records),
        n_estimated=len(estimated),
        recall_vsd=None if recall_vsd is None else read_only(recall_vsd),
        recall_mssd=read_only(recall_mssd),
        recall_mspd=read_only(recall_mspd),
        ar_vsd=ar_vsd,
        ar_mssd=ar_mssd,
        ar_mspd=ar_mspd,
        ar=float(np.mean([ar_vsd, ar_mssd, ar_mspd])) if has_vsd else None,
        ar_without_vsd=float(np.mean([ar_mssd, ar_mspd])),
        adds_accuracy=float(recall(correct_adds(records, threshold=adds_threshold))),
        re_mean_deg=re_mean,
        re_median_deg=re_median,
        te_mean_m=te_mean,
        te_median_m=te_median,
    )


def instance_count_bin(count, edges):
    """Label of the instance-count bin holding ``count``.

    Parameters
    ----------
    count : int
        Number of instances in the image.
    edges : sequence of int
        Increasing lower edges, e.g. ``(2, 5, 10, 20)`` gives the bins
        "2-4", "5-9", "10-19" and "20+".

    Returns
    -------
    str
    """
    edges = [int(e) for e in edges]
    if not edges or any(b <= a for a, b in zip(edges, edges[1:])):
        raise ValueError(f"`edges` must be a non-empty increasing sequence of integers; got {edges}")
    if count < edges[0]:
        raise ValueError(f"`count` must be >= the first edge {edges[0]}; got {count}")
    index = int(np.searchsorted(edges, count, side="right")) - 1
    if index == len(edges) - 1:
        return f"{edges[-1]}+"
    return f"{edges[index]}-{edges[index + 1] - 1}"


def summarize_by(records, key, **options):
    """Every figure per group of targets.

    Parameters
    ----------
    records : sequence of binsim.eval.target_errors.TargetErrors
        Targets to group.
    key : str or callable
        A record attribute name ("difficulty", "inst_count", "obj_id",
        "scene_id", ...) or a function of a record returning a hashable label
        (e.g. ``lambda r: instance_count_bin(r.inst_count, (2, 5, 10))``).
    **options
        Keyword options of :func:`summarize` (thresholds).

    Returns
    -------
    dict
        Label -> :class:`Summary`, labels in order of first appearance.
        Records whose label is None are left out.
    """
    if isinstance(key, str):
        name = key
        fields = TargetErrors.__dataclass_fields__
        if name not in fields:
            raise ValueError(f"`key` must name a TargetErrors field ({', '.join(fields)}); got {name!r}")
        key = lambda record: getattr(record, name)  # noqa: E731
    elif not callable(key):
        raise ValueError(f"`key` must be an attribute name or a callable; got {type(key).__name__}")
    groups = {}
    for record in records:
        label = key(record)
        if label is not None:
            groups.setdefault(label, []).append(record)
    return {label: summarize(group, **options) for label, group in groups.items()}
