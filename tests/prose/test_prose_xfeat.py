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
    rng = np.random.default_rng(0)
    image = rng.integers(0, 256, size=(50, 70, 3), dtype=np.uint8)  # padded (edge repeated) to 64 x 96: 8 x 12 cells
    model = XFeatDescriptor(tiny_xfeat_path)
    dense = model.dense(image)
    assert dense.shape == (16, 8, 12)
    padded = np.pad(image, ((0, 14), (0, 26), (0, 0)), mode="edge").astype(np.float64) / 255
    cell_means = padded.reshape(8, 8, 12, 8, 3).mean(axis=(1, 3))  # (rows, cols, RGB)
    np.testing.assert_allclose(dense[:3].transpose(1, 2, 0), cell_means, atol=1e-5)  # the model's colour channels
    centre = np.array([[3 * 8 + 3.5, 1 * 8 + 3.5]])  # the centre of cell (row 1, col 3)
    expected = dense[:, 1, 3] / np.linalg.norm(dense[:, 1, 3])
    np.testing.assert_allclose(model.describe(image, {0: centre})[0][0], expected, rtol=1e-5)


def test_sampling_is_bilinear_in_both_axes_and_clamped_at_the_edges():
    dense = np.random.default_rng(1).normal(size=(3, 4, 5)).astype(np.float32)  # D = 3, 4 x 5 cells
    u, v = 8 * 1.25 + 3.5, 8 * 2.5 + 3.5  # a quarter of the way from cell column 1 to 2, half from row 2 to 3
    mix = (0.5 * (0.75 * dense[:, 2, 1] + 0.25 * dense[:, 2, 2]) + 0.5 * (0.75 * dense[:, 3, 1] + 0.25 * dense[:, 3, 2]))
    out = sample_cells(dense, np.array([[u, v], [-20.0, -20.0], [100.0, 100.0]]))
    np.testing.assert_allclose(out[0], mix / np.linalg.norm(mix), rtol=1e-5)
    np.testing.assert_allclose(out[1], dense[:, 0, 0] / np.linalg.norm(dense[:, 0, 0]), rtol=1e-5)
    np.testing.assert_allclose(out[2], dense[:, 3, 4] / np.linalg.norm(dense[:, 3, 4]), rtol=1e-5)


def test_a_model_of_the_wrong_shape_is_named(tmp_path, tiny_models):
    vit = tiny_models.tiny_vit(tmp_path / "vit.onnx")
    model = XFeatDescriptor(vit)  # an NCHW input, but tokens out
    with pytest.raises(ValueError, match=r"XFeat model .*vit.onnx must give .* of shape \(1, D, 4, 4\) for a 32 x 32 image"):
        model.dense(np.zeros((16, 16, 3), np.uint8))
    with pytest.raises(FileNotFoundError, match="XFeat model not found"):
        XFeatDescriptor(tmp_path / "missing.onnx")
    fixed = XFeatDescriptor(tiny_models.tiny_vit(tmp_path / "fixed.onnx", height=28))  # a fixed input height
    with pytest.raises(ValueError, match=r"XFeat model .*fixed.onnx cannot run on a \(1, 3, 32, 32\) float32 image"):
        fixed.dense(np.zeros((16, 16, 3), np.uint8))


@pytest.mark.parametrize("kwargs, message", [
    (dict(appearance_descriptor="xfeat", appearance_rotations=1), "xfeat_model must be the path of an ONNX model"),
    (dict(appearance_descriptor="xfeat", xfeat_model="m.onnx", appearance_rotations=8),
     r"needs appearance_rotations=1, .*got \{'appearance_rotations': 8\}"),
    (dict(appearance_descriptor="xfeat", xfeat_model="m.onnx", appearance_rotations=1, crop_rectification="plane"),
     r"got \{'crop_rectification': 'plane'\}"),
    (dict(appearance_descriptor="xfeat", xfeat_model="m.onnx", appearance_rotations=1, appearance_debias=True),
     r"got \{'appearance_debias': True\}"),
])
def test_config_names_what_the_xfeat_backend_needs(kwargs, message):
    with pytest.raises(ValueError, match=message):
        prose.ProseConfig(**kwargs)
    prose.ProseConfig(**{**kwargs, "features": "geometry"})  # no appearance: nothing is needed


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
    assert d.features[a.anchor].shape == (120, 16 + 33)  # the tiny model's 16 dimensions beside FPFH's 33
    assert set(d.crop_angles_rad.values()) == {0.0}
    assert set(d.modality_matches[a.poses[0].instance]) == {"appearance", "geometry"}
