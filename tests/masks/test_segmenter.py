"""The segmenter on planted depth images: boxes on a floor, a bare plane, steep faces."""

from __future__ import annotations

import numpy as np
import pytest

from binsim.io.config_reader import ConfigError
from binsim.masks.quality import mask_iou
from binsim.masks.segmenter import SegmenterSettings, reach_px, segment, settings_from_mapping

K = np.array([[200.0, 0.0, 80.0], [0.0, 200.0, 60.0], [0.0, 0.0, 1.0]])
H, W = 120, 160


def _floor(z0=0.8, tilt=0.1):
    """Depth (metres) of a plane tilted about the x axis: z grows down the image."""
    v = np.arange(H, dtype=np.float64)[:, None]
    return np.repeat(z0 / (1.0 - tilt * (v - K[1, 2]) / K[1, 1]), W, axis=1)


def _boxes():
    """Two box tops touching in the image, 3 cm apart in depth, on a floor; and their GT masks."""
    depth = _floor()
    gt = np.zeros((2, H, W), dtype=bool)
    gt[0, 30:80, 30:80] = True
    gt[1, 30:80, 80:130] = True
    depth[gt[0]] = 0.70
    depth[gt[1]] = 0.73
    return depth.astype(np.float32), gt


def _gray(value=128):
    return np.full((H, W), value, dtype=np.uint8)


def test_two_boxes_with_a_depth_step_are_two_instances_and_the_floor_is_removed():
    depth, gt = _boxes()
    pred = segment(_gray(), depth, K, rng=np.random.default_rng(0))
    assert len(pred) == 2 and all(o is None for o in pred.obj_ids)
    iou = mask_iou(pred.masks, gt)
    assert sorted(iou.max(axis=1)) == pytest.approx([1.0, 1.0], abs=0.03)
    assert not pred.masks.any(axis=0)[gt.any(axis=0) == 0].any()  # nothing of the floor


def test_a_bare_plane_gives_no_instance():
    for tilt in (0.0, 0.3):
        assert len(segment(_gray(), _floor(tilt=tilt).astype(np.float32), K, rng=np.random.default_rng(0))) == 0


def test_a_steep_face_is_not_cut_by_its_slope():
    """A box face at 70 deg to the image plane steps about 1 cm per pixel pair, more than
    the depth threshold: its slope explains the step, so it stays one instance."""
    depth, gt = _boxes()
    rows = np.arange(H, dtype=np.float64)[:, None]
    face = 0.5 / (1.0 - np.tan(np.radians(70.0)) * (rows - K[1, 2]) / K[1, 1])  # the plane z = 0.5 + 2.75 y
    depth[gt[0]] = np.broadcast_to(face, (H, W))[gt[0]]
    pred = segment(_gray(), depth, K, rng=np.random.default_rng(0))
    assert mask_iou(pred.masks, gt[:1]).max() > 0.95


def test_colour_alone_does_not_cut_an_object():
    depth, gt = _boxes()
    image = _gray()
    image[30:80, 30:55] = 10  # a printed label: a strong colour edge on a flat top
    pred = segment(image, depth, K, rng=np.random.default_rng(0))
    assert len(pred) == 2 and mask_iou(pred.masks, gt).max(axis=0) == pytest.approx([1.0, 1.0], abs=0.03)


def test_missing_depth_joins_a_region_only_near_it_and_scores_rank_by_area():
    depth, gt = _boxes()
    depth[50:55, 50:55] = 0  # 25 px inside the left box
    depth[30:80, 80:105] = 0  # half the right box
    pred = segment(_gray(), depth, K, rng=np.random.default_rng(0))
    union, reach = pred.masks.any(axis=0), reach_px(SegmenterSettings())
    assert union[50:55, 50:55].all() and union[30:80, 80:80 + reach].all() and union[30:80, 105 - reach:105].all()
    assert not union[30:80, 80 + reach + 1:105 - reach - 1].any()
    assert pred.scores.max() == 1.0 and np.argmax(pred.scores) == np.argmax(pred.masks.sum(axis=(1, 2)))


def test_the_same_seed_gives_the_same_masks():
    depth, _ = _boxes()
    noisy = depth + np.random.default_rng(5).normal(0, 0.0005, depth.shape).astype(np.float32)
    first = segment(_gray(), noisy, K, rng=np.random.default_rng(1))
    again = segment(_gray(), noisy, K, rng=np.random.default_rng(1))
    assert np.array_equal(first.masks, again.masks) and np.array_equal(first.scores, again.scores)


def test_settings_files_name_the_bad_key_and_value():
    assert settings_from_mapping({"min_area_px": 20}, "s.yaml") == SegmenterSettings(min_area_px=20)
    with pytest.raises(ConfigError, match=r"s.yaml: concave_deg = 0.0 is outside the allowed range \[1.0, 90.0\]"):
        settings_from_mapping({"concave_deg": 0}, "s.yaml")
    with pytest.raises(ValueError, match="must be images of one size"):
        segment(_gray(), np.zeros((10, 10), np.float32), K, rng=np.random.default_rng(0))
