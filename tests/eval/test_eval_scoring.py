import json

import numpy as np
import pytest

from binsim.eval.params import MSSD_THRESHOLDS
from binsim.eval.target_errors import PoseErrors, TargetErrors
from binsim.eval.scoring import instance_count_bin, normalized_mspd, summarize, summarize_by


def _record(obj_id, errors, *, diameter=0.1, width=640, symmetric=False, difficulty=None, gt_id=0):
    return TargetErrors(1, 0, obj_id, gt_id, errors, diameter, width, symmetric, difficulty=difficulty)


def _errors(mssd, mspd, add, adi, re, te, vsd):
    return PoseErrors(mssd, mspd, add, adi, re, te, vsd=np.asarray(vsd, dtype=float))


@pytest.fixture
def targets():
    """Four targets; the expected figures below are counted by hand.

    MSSD / diameter: 0.12 (correct at 8 of 10 thresholds), missing (0), 0.305 (4), 0.005 (10).
    MSPD * 640 / width: 12 px (8), missing (0), 1.5 px (10), 60 px (0).
    VSD: 0.12 at every tau (8 x 10), missing (0), taus 1-5 at 1 and 6-10 at 0.21 (5 x 6), 0 (100).
    ADD(S) / diameter: ADI 0.05 (symmetric, correct), missing, ADD 0.15 (wrong), ADD 0.095 (correct).
    """
    return [
        _record(1, _errors(0.012, 12, 0.05, 0.005, 10, 0.001, [0.12] * 10), symmetric=True, difficulty="easy"),
        _record(1, PoseErrors.missing(n_taus=10), difficulty="hard", gt_id=1),
        _record(
            1,
            _errors(0.0305, 3, 0.015, 0.001, 20, 0.002, [1.0] * 5 + [0.21] * 5),
            width=1280,
            difficulty="hard",
            gt_id=2,
        ),
        _record(2, _errors(0.001, 60, 0.019, 0.0, 60, 0.009, [0.0] * 10), diameter=0.2),
    ]


def test_bop19_pooling_matches_hand_computation(targets):
    s = summarize(targets)
    assert (s.n_targets, s.n_estimated) == (4, 3)
    np.testing.assert_allclose(s.recall_mssd, [0.25, 0.25, 0.5, 0.5, 0.5, 0.5, 0.75, 0.75, 0.75, 0.75])
    assert s.ar_mssd == pytest.approx(22 / 40)
    assert s.ar_mspd == pytest.approx(18 / 40)
    assert s.recall_vsd.shape == (10, 10)
    assert s.ar_vsd == pytest.approx(210 / 400)
    assert s.ar == pytest.approx((0.525 + 0.55 + 0.45) / 3)
    assert s.ar_without_vsd == pytest.approx(0.5)
    assert s.adds_accuracy == pytest.approx(0.5)
    assert (s.re_mean_deg, s.re_median_deg) == pytest.approx((30.0, 20.0))
    assert (s.te_mean_m, s.te_median_m) == pytest.approx((0.004, 0.002))


def test_targets_are_pooled_not_averaged_per_object(targets):
    per_object = summarize_by(targets, "obj_id")
    assert per_object[1].ar_mssd == pytest.approx(12 / 30)
    assert per_object[2].ar_mssd == pytest.approx(1.0)
    assert summarize(targets).ar_mssd != pytest.approx((12 / 30 + 1.0) / 2)


def test_group_by_difficulty_leaves_out_unlabelled(targets):
    groups = summarize_by(targets, "difficulty")
    assert list(groups) == ["easy", "hard"]
    assert groups["hard"].n_targets == 2 and groups["hard"].ar_mssd == pytest.approx(4 / 20)


def test_group_by_callable(targets):
    groups = summarize_by(targets, lambda r: "wide" if r.im_width_px > 640 else "vga")
    assert {k: v.n_targets for k, v in groups.items()} == {"vga": 3, "wide": 1}


@pytest.mark.parametrize("width, correct_count", [(1280, 10), (640, 9), (320, 7)])
def test_mspd_is_normalised_to_640_px_width(width, correct_count):
    record = _record(1, _errors(0.0, 8.0, 0.0, 0.0, 0.0, 0.0, [0.0] * 10), width=width)
    assert normalized_mspd(8.0, width) == pytest.approx(8.0 * 640 / width)
    assert summarize([record]).ar_mspd == pytest.approx(correct_count / 10)


def test_thresholds_are_strict_and_use_arange_values():
    # MSSD 0.015 / 0.1 is below np.arange's 0.15000000000000002; VSD 0.2 is not below 0.2
    records = [_record(1, _errors(0.015, 0, 0, 0, 0, 0, [0.2] * 10))]
    assert MSSD_THRESHOLDS[2] > 0.15
    np.testing.assert_array_equal(summarize(records).recall_mssd, [0, 0, 1, 1, 1, 1, 1, 1, 1, 1])
    np.testing.assert_array_equal(summarize(records).recall_vsd[0], [0, 0, 0, 0, 1, 1, 1, 1, 1, 1])


def test_without_vsd_ar_is_labelled_separately():
    records = [_record(1, PoseErrors(0.001, 1.0, 0.001, 0.001, 1.0, 0.001))]
    s = summarize(records)
    assert s.ar_vsd is None and s.ar is None and s.recall_vsd is None
    assert s.ar_without_vsd == pytest.approx(1.0)


def test_empty_set_scores_zero_like_bop_toolkit():
    s = summarize([])
    assert (s.n_targets, s.ar_mssd, s.ar_mspd, s.adds_accuracy) == (0, 0.0, 0.0, 0.0)
    assert np.isnan(s.re_mean_deg)


def test_summary_to_dict_is_json_ready(targets):
    assert json.loads(json.dumps(summarize(targets).to_dict()))["ar_mssd"] == pytest.approx(0.55)


def test_mixed_vsd_records_are_rejected(targets):
    mixed = targets + [_record(3, PoseErrors(0, 0, 0, 0, 0, 0))]
    with pytest.raises(ValueError, match=r"`records` must all carry VSD errors or none; got 4 of 5"):
        summarize(mixed)


def test_unknown_group_key_is_named(targets):
    with pytest.raises(ValueError, match=r"`key` must name a TargetErrors field .*; got 'object'"):
        summarize_by(targets, "object")


@pytest.mark.parametrize("count, label", [(2, "2-4"), (4, "2-4"), (5, "5-9"), (19, "10-19"), (20, "20+"), (59, "20+")])
def test_instance_count_bins(count, label):
    assert instance_count_bin(count, (2, 5, 10, 20)) == label


def test_instance_count_bin_bad_input():
    with pytest.raises(ValueError, match=r"`edges` must be a non-empty increasing"):
        instance_count_bin(3, (5, 2))
    with pytest.raises(ValueError, match=r"`count` must be >= the first edge 2; got 1"):
        instance_count_bin(1, (2, 5))


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(diameter_m=0.0), r"`diameter_m` must be a finite number > 0; got 0.0"),
        (dict(im_width_px=640.5), r"`im_width_px` must be a positive integer; got 640.5"),
    ],
)
def test_bad_record_fields_are_named(kwargs, message):
    fields = dict(scene_id=1, im_id=0, obj_id=1, gt_id=0, errors=PoseErrors.missing())
    fields.update(diameter_m=0.1, im_width_px=640, symmetric=False)
    fields.update(kwargs)
    with pytest.raises(ValueError, match=message):
        TargetErrors(**fields)


def test_pose_errors_reject_negative_and_nan():
    with pytest.raises(ValueError, match=r"`re_deg` must be a number >= 0 \(inf allowed\); got nan"):
        PoseErrors(0, 0, 0, 0, float("nan"), 0)
