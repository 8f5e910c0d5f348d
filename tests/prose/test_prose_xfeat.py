"""``prose.features.xfeat``: a dense local-feature appearance backend through ONNX, by path."""

from __future__ import annotations

import numpy as np
import pytest

import prose
from prose.features.xfeat import XFeatDescriptor, sample_cells


@pytest.fixture(scope="module")
def tiny_xfeat_path(tmp_path_factory, tiny_models):
    return str(tiny_models.tiny_xfeat(tmp_path_factory.mktemp("xfeat") / "xfeat.onnx"))


def test_cells_are_read_at_their_pixels(tiny_xfeat_path):
    image = np.zeros((50, 70, 3), np.uint8)  # padded to 64 x 96: 8 x 12 cells
    image[8:16, 24:32] = (255, 0, 0)  # cell (row 1, col 3) red
    image[40:48, 56:64] = (0, 0, 255)  # cell (5, 7) blue
    model = XFeatDescriptor(tiny_xfeat_path)
    dense = model.dense(image)
    assert dense.shape == (16, 8, 12)
    centres = np.array([[3 * 8 + 3.5, 1 * 8 + 3.5], [7 * 8 + 3.5, 5 * 8 + 3.5]])
    red, blue = model.describe(image, {0: centres})[0]
    np.testing.assert_allclose(np.linalg.norm([red, blue], axis=1), 1.0, rtol=1e-5)
    assert (np.argmax(red), np.argmax(blue)) == (0, 2) and min(red[0], blue[2]) > 0.9  # the colour channel dominates
    between = sample_cells(dense, np.array([[3 * 8 + 7.5, 1 * 8 + 3.5]]))[0]  # half-way to the next cell (black)
    np.testing.assert_allclose(between, red, atol=1e-5)  # same direction, half the length before normalising


def test_sampling_is_bilinear_and_clamped_at_the_edges():
    dense = np.arange(2 * 2 * 3, dtype=np.float32).reshape(3, 2, 2)  # D = 3, 2 x 2 cells
    out = sample_cells(dense, np.array([[7.5, 3.5], [-20.0, -20.0], [100.0, 100.0]]))
    mid = 0.5 * (dense[:, 0, 0] + dense[:, 0, 1])
    np.testing.assert_allclose(out[0], mid / np.linalg.norm(mid), rtol=1e-6)
    np.testing.assert_allclose(out[1], dense[:, 0, 0] / np.linalg.norm(dense[:, 0, 0]), rtol=1e-6)
    np.testing.assert_allclose(out[2], dense[:, 1, 1] / np.linalg.norm(dense[:, 1, 1]), rtol=1e-6)


def test_a_model_of_the_wrong_shape_is_named(tmp_path, tiny_models):
    vit = tiny_models.tiny_vit(tmp_path / "vit.onnx")
    model = XFeatDescriptor(vit)  # an NCHW input, but tokens out
    with pytest.raises(ValueError, match=r"XFeat model .*vit.onnx must give .* of shape \(1, D, 4, 4\) for a 32 x 32 image"):
        model.dense(np.zeros((16, 16, 3), np.uint8))
    with pytest.raises(FileNotFoundError, match="XFeat model not found"):
        XFeatDescriptor(tmp_path / "missing.onnx")


@pytest.mark.parametrize("kwargs, message", [
    (dict(appearance_descriptor="xfeat", appearance_rotations=1), "xfeat_model must be the path of an ONNX model"),
    (dict(appearance_descriptor="xfeat", xfeat_model="m.onnx", appearance_rotations=8),
     r"needs appearance_rotations=1, .*got \{'appearance_rotations': 8\}"),
    (dict(appearance_descriptor="xfeat", xfeat_model="m.onnx", appearance_rotations=1, crop_rectification="plane"),
     r"got \{'crop_rectification': 'plane'\}"),
])
def test_config_names_what_the_xfeat_backend_needs(kwargs, message):
    with pytest.raises(ValueError, match=message):
        prose.ProseConfig(**kwargs)


def test_estimate_with_the_xfeat_backend_is_deterministic(synth, tiny_xfeat_path):
    scene = synth.render(synth.random_poses(3, np.random.default_rng(1)))
    obs = prose.Observation(image=scene.image, depth=scene.depth, K=scene.K, masks=scene.ids)
    config = prose.ProseConfig(appearance_descriptor="xfeat", xfeat_model=tiny_xfeat_path, appearance_rotations=1,
                               n_samples=120)
    a, b = prose.estimate(obs, config), prose.estimate(obs, config)
    assert len(a.poses) == 2
    for pa, pb in zip(a.poses, b.poses):
        np.testing.assert_array_equal(pa.T, pb.T)
    d = a.diagnostics
    assert d.features[a.anchor].shape[0] == 120 and set(d.crop_angles_rad.values()) == {0.0}
    assert set(d.modality_matches[a.poses[0].instance]) == {"appearance", "geometry"}
