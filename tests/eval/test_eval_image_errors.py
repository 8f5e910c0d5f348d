"""Batched per-image error matrices equal the per-pair errors of bop_toolkit's definitions."""

import numpy as np
import pytest

from binsim.eval.estimate_errors import EvalModel, pose_errors
from binsim.eval.image_errors import image_error_matrices
from binsim.eval.raycast import RaycastDepthRenderer
from binsim.eval.symmetry import symmetry_transforms


@pytest.mark.parametrize("shape", ["cube", "cylinder"])
def test_matrices_equal_per_pair_errors_on_the_whole_image(shape, request, camera, make_pose):
    vertices, faces = request.getfixturevalue(shape)
    K, width, height = camera
    symmetries = symmetry_transforms([], [{"axis": np.array([0.0, 0.0, 1.0]), "offset": np.zeros(3)}]) \
        if shape == "cylinder" else symmetry_transforms([], [])
    model = EvalModel(points_m=vertices, diameter_m=0.17, symmetries=symmetries)
    renderer = RaycastDepthRenderer(vertices, faces)
    gts = [make_pose((1, 0, 0), 20, (-0.06, 0.0, 0.8)), make_pose((0, 1, 0), 40, (0.08, 0.02, 0.9)),
           make_pose((0, 0, 1), 10, (0.15, 0.1, 0.7))]  # the last one cut by the image border
    test = np.zeros((height, width), np.float32)
    for pose in gts:
        depth = renderer.depth(pose, K, width, height)
        test = np.where((depth > 0) & ((test == 0) | (depth < test)), depth, test)
    test[::7, ::5] = 0.0  # sensor holes
    ests = [gts[0] @ make_pose((0, 0, 1), 5, (0.003, 0, 0)), gts[1] @ make_pose((1, 1, 0), 30, (0, 0.01, 0.02)),
            make_pose((0, 1, 0), 0, (0.5, 0.5, 0.8)), gts[2] @ make_pose((0, 0, 1), 0, (0.0, 0.0, 0.01))]
    matrices = image_error_matrices(ests, gts, model, K, width_px=width, depth_test_m=test, renderer=renderer)
    for e, est in enumerate(ests):
        for g, gt in enumerate(gts):
            ref = pose_errors(est, gt, model, K, depth_test_m=test, renderer=renderer)
            assert matrices["mssd"][e, g] == pytest.approx(ref.mssd_m / model.diameter_m, rel=1e-12)
            assert matrices["mspd"][e, g] == pytest.approx(ref.mspd_px * 640.0 / width, rel=1e-12)
            np.testing.assert_allclose(matrices["vsd"][e, g], ref.vsd, rtol=0, atol=1e-12)
    assert 0 < matrices["vsd"][0, 0, 0] < 1  # a real, partial VSD among the checked values
    without = image_error_matrices(ests, gts, model, K, width_px=width)
    assert set(without) == {"mssd", "mspd"}
    np.testing.assert_array_equal(without["mssd"], matrices["mssd"])


def test_depth_and_renderer_go_together(cube, camera):
    K, width, _ = camera
    model = EvalModel(points_m=cube[0], diameter_m=0.17, symmetries=symmetry_transforms([], []))
    with pytest.raises(ValueError, match="must be given together"):
        image_error_matrices([np.eye(4)], [np.eye(4)], model, K, width_px=width, depth_test_m=np.zeros((2, 2)))
