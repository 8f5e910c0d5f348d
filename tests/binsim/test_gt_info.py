"""``scene_gt_info.json`` entries by bop_toolkit's calc_gt_info rules, on hand-made depth images."""

from __future__ import annotations

import numpy as np
import pytest

from binsim.bop.dataset_files import image_targets
from binsim.bop.gt_info import EMPTY_BBOX, gt_info_entry, id_buffer_fields, render_large
from binsim.eval.geometry import depth_to_distance
from binsim.eval.raycast import RaycastDepthRenderer

WIDTH, HEIGHT = 10, 8
K = np.array([[100.0, 0.0, 4.5], [0.0, 100.0, 3.5], [0.0, 0.0, 1.0]])


def _object_cut_by_the_left_border():
    """A 6 x 4 px plate at 1 m, columns -2..3 and rows 2..5 of the test image (a render_large crop)."""
    return -2, 2, np.ones((4, 6), np.float32)


def test_depth_test_counts_the_cut_off_part_holes_and_occluders():
    large = _object_cut_by_the_left_border()
    test = np.full((HEIGHT, WIDTH), 2.0, np.float32)
    test[2:6, 0:4] = 1.0
    test[3, 1] = 0.9  # an occluder 10 cm in front: not visible
    test[4, 2] = 0.0  # a sensor hole: visible (bop19) but not valid
    test[2, 3] = 1.01  # 1 cm behind (delta is 15 mm): visible
    info = gt_info_entry(large, depth_to_distance(test, K), K)
    assert info["px_count_all"] == 24  # the whole silhouette, 8 px of it outside the image
    assert info["px_count_valid"] == 15
    assert info["px_count_visib"] == 15
    assert info["visib_fract"] == pytest.approx(15 / 24)
    assert info["bbox_obj"] == [-2, 2, 5, 3]  # x_max - x_min, no +1, unclipped
    assert info["bbox_visib"] == [0, 2, 3, 3]


def test_an_object_with_no_visible_pixel_gets_bops_empty_boxes():
    large = _object_cut_by_the_left_border()
    test = np.full((HEIGHT, WIDTH), 0.5, np.float32)  # a wall in front of everything
    info = gt_info_entry(large, depth_to_distance(test, K), K)
    assert info["px_count_visib"] == 0 and info["visib_fract"] == 0.0 and info["px_count_all"] == 24
    assert info["bbox_obj"] == info["bbox_visib"] == list(EMPTY_BBOX) == [-1, -1, -1, -1]


def test_id_buffer_fields_are_binsims_exact_visibility():
    amodal = np.zeros((HEIGHT, WIDTH), bool)
    amodal[2:6, 0:4] = True
    visible = amodal.copy()
    visible[2:4] = False
    assert id_buffer_fields(amodal, visible) == {"px_count_visib_ids": 8, "visib_fract_ids": 0.5}
    assert id_buffer_fields(amodal & False, visible & False)["visib_fract_ids"] == 0.0


def test_large_render_puts_the_test_image_in_the_middle():
    square = np.array([[-0.02, -0.02, 0.0], [0.02, -0.02, 0.0], [0.02, 0.02, 0.0], [-0.02, 0.02, 0.0]])
    renderer = RaycastDepthRenderer(square, np.array([[0, 1, 2], [0, 2, 3]]))
    pose = np.eye(4)
    pose[:3, 3] = [-0.045, 0.0, 1.0]  # centred on column 0: half of the square is left of the image
    u0, v0, crop = render_large(renderer, pose, K, WIDTH, HEIGHT)
    large = np.zeros((3 * HEIGHT, 3 * WIDTH), np.float32)
    large[v0 + HEIGHT : v0 + HEIGHT + crop.shape[0], u0 + WIDTH : u0 + WIDTH + crop.shape[1]] = crop
    small = renderer.depth(pose, K, WIDTH, HEIGHT)
    assert u0 < 0 <= v0
    np.testing.assert_array_equal(large[HEIGHT : 2 * HEIGHT, WIDTH : 2 * WIDTH], small)
    assert np.count_nonzero(large) > np.count_nonzero(small) > 0


def test_targets_keep_instances_with_visib_fract_at_least_a_tenth():
    gts = [{"obj_id": 1}, {"obj_id": 1}, {"obj_id": 2}, {"obj_id": 1}]
    infos = [{"visib_fract": 0.1}, {"visib_fract": 0.0999}, {"visib_fract": 0.05}, {"visib_fract": 0.9}]
    assert image_targets(3, 7, gts, infos) == [{"im_id": 7, "inst_count": 2, "obj_id": 1, "scene_id": 3}]
    # only the first `candidates` instances are targets (binsim writes distractors after them)
    assert image_targets(3, 7, gts, infos, candidates=2) == [{"im_id": 7, "inst_count": 1, "obj_id": 1, "scene_id": 3}]
