import numpy as np
import pytest

from binsim.eval.estimate_errors import EvalModel, pose_errors
from binsim.eval.geometry import relative_to_absolute
from binsim.eval.raycast import RaycastDepthRenderer

CUBE_DIAMETER = np.sqrt(3) * 0.1


@pytest.fixture
def scene(cube, camera, make_pose):
    """A cube whose near face is at z = 1 m (50 x 50 px), its renderer and ideal test depth."""
    K, width, height = camera
    renderer = RaycastDepthRenderer(*cube)
    gt = make_pose(t=(0.0, 0.0, 1.05))
    model = EvalModel(cube[0], CUBE_DIAMETER, np.eye(4)[None])
    yield model, renderer, gt, K, renderer.depth(gt, K, width, height)
    renderer.close()


def test_exact_estimate_scores_zero(scene):
    model, renderer, gt, K, depth = scene
    errors = pose_errors(gt, gt, model, K, depth_test_m=depth, renderer=renderer)
    np.testing.assert_array_equal(errors.vsd, np.zeros(10))
    assert (errors.mssd_m, errors.mspd_px, errors.add_m, errors.adi_m, errors.re_deg, errors.te_m) == (0,) * 6


def test_vsd_of_a_lateral_shift_is_the_silhouette_complement(scene, make_pose):
    model, renderer, gt, K, depth = scene
    est = make_pose(t=(0.01, 0.0, 1.05))  # 5 px to the right: union 55 x 50 px, intersection 45 x 50 px
    errors = pose_errors(est, gt, model, K, depth_test_m=depth, renderer=renderer)
    np.testing.assert_allclose(errors.vsd, np.full(10, 10 / 55))
    assert errors.mssd_m == pytest.approx(0.01)
    assert errors.mspd_px == pytest.approx(500 * 0.01 / 1.0)  # largest at the near face
    assert errors.te_m == pytest.approx(0.01)


def test_vsd_of_a_depth_shift_steps_with_tau(scene, make_pose):
    model, renderer, gt, K, depth = scene
    est = make_pose(t=(0.0, 0.0, 1.07))  # 20 mm behind: 49 x 49 px, |d| / diameter ~ 0.1155
    errors = pose_errors(est, gt, model, K, depth_test_m=depth, renderer=renderer)
    np.testing.assert_allclose(errors.vsd, [1.0, 1.0] + [99 / 2500] * 8)


def test_far_estimate_takes_bop_toolkit_shortcuts(scene, make_pose):
    model, renderer, gt, K, depth = scene
    est = make_pose(t=(0.3, 0.0, 1.05))
    errors = pose_errors(est, gt, model, K, depth_test_m=depth, renderer=renderer)
    np.testing.assert_array_equal(errors.vsd, np.ones(10))
    assert errors.mssd_m == errors.add_m == errors.adi_m == np.inf
    assert np.isfinite(errors.mspd_px) and errors.te_m == pytest.approx(0.3)


def test_without_depth_vsd_is_left_out(scene, make_pose):
    model, _, gt, K, _ = scene
    assert pose_errors(gt, gt, model, K).vsd is None


def test_vsd_needs_depth_and_renderer_together(scene):
    model, renderer, gt, K, _ = scene
    with pytest.raises(ValueError, match=r"`depth_test_m` and `renderer` must be given together"):
        pose_errors(gt, gt, model, K, renderer=renderer)


def test_relative_estimate_scored_as_absolute(make_pose):
    anchor = make_pose((0, 1, 0), 25.0, (0.1, 0.0, 0.9))
    other = make_pose((1, 0, 1), -60.0, (-0.05, 0.03, 1.1))
    relative_gt = other @ np.linalg.inv(anchor)
    np.testing.assert_allclose(relative_to_absolute(relative_gt, anchor), other, atol=1e-12)


def test_eval_model_is_read_only_and_checks_inputs(cube):
    model = EvalModel(cube[0], CUBE_DIAMETER, np.eye(4)[None])
    assert not model.symmetric
    with pytest.raises(ValueError, match="read-only"):
        model.points_m[0, 0] = 1.0
    with pytest.raises(ValueError, match=r"`diameter_m` must be a finite number > 0; got -1"):
        EvalModel(cube[0], -1, np.eye(4)[None])
    with pytest.raises(ValueError, match=r"`symmetries` must hold at least the identity"):
        EvalModel(cube[0], 0.1, np.zeros((0, 4, 4)))
