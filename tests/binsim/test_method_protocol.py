"""``binsim.methods.base.as_output``: the declared samples / matches part of the method protocol."""

from __future__ import annotations

import numpy as np
import pytest

from binsim.methods.base import as_output


def _result(**changes):
    samples = {0: np.zeros((5, 3)), 1: np.ones((4, 3)), 2: np.ones((3, 3))}
    matches = {1: {"coarse": np.array([[0, 3], [4, 0]]), "sync": np.array([[1, 1]])}, 2: {"coarse": np.zeros((0, 2), int)}}
    return {"poses": {1: np.eye(4)}, "samples": samples, "matches": matches, **changes}


def test_valid_diagnostics_are_kept_in_stage_order_and_read_only():
    out = as_output(_result(), method="m", n_instances=3, anchor=0)
    assert list(out.matches[1]) == ["coarse", "sync"] and out.matches[1]["coarse"].dtype == np.int64
    assert out.matches[2]["coarse"].shape == (0, 2)
    assert out.samples[0].shape == (5, 3) and not out.samples[0].flags.writeable
    assert as_output({"poses": {}}, method="m", n_instances=2, anchor=0).matches == {}


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"samples": {0: np.zeros((5, 2))}}, r"method 'm': samples of instance 0 must be finite \(W, 3\)"),
        ({"samples": {7: np.zeros((5, 3))}}, r"samples of instance 7; expected 0..2"),
        ({"matches": {0: {"coarse": np.zeros((1, 2), int)}}}, r"matches for instance 0; expected 0..2 except the anchor 0"),
        ({"matches": {1: {"sync": np.array([[0, 4]])}}}, r"instance 1, stage 'sync': column 1 indexes samples of instance 1 outside 0..3"),
        ({"matches": {1: {"sync": np.array([[5, 0]])}}}, r"stage 'sync': column 0 indexes samples of anchor 0 outside 0..4"),
        ({"matches": {1: {"coarse": np.array([[0.5, 1.0]])}}}, r"stage 'coarse' must be \(M, 2\) integer index pairs"),
        ({"samples": {0: np.zeros((5, 3))}}, r"matches of instance 1 need samples of instances \[1\]"),
        ({"diagnostics": None}, r"returned keys .*expected 'poses' and optional .*'samples', 'matches'"),
    ],
)
def test_malformed_diagnostics_name_method_instance_and_stage(changes, message):
    with pytest.raises(ValueError, match=message):
        as_output(_result(**changes), method="m", n_instances=3, anchor=0)


def test_a_pose_that_is_not_rigid_is_refused():
    pose = np.eye(4)
    pose[3, 0] = 0.5
    with pytest.raises(ValueError, match="pose of instance 1 is not a rigid transform"):
        as_output({"poses": {1: pose}}, method="m", n_instances=2, anchor=0)
