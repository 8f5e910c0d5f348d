import numpy as np
import pytest
import trimesh

from binsim.eval.prench import (
    annotate,
    depth_tolerance,
    difficulty_bin,
    masks_from_instance_ids,
    observed_samples,
    sample_surface,
    select_anchor,
    symmetric_overlap_iou,
    symmetry_sample_maps,
)
from binsim.eval.raycast import RaycastDepthRenderer
from binsim.eval.symmetry import symmetry_transforms

# Plate edges fall on half-integer image coordinates, where pixel rounding and mask coverage agree.
K = np.array([[500.0, 0.0, 200.5], [0.0, 500.0, 100.5], [0.0, 0.0, 1.0]])
WIDTH, HEIGHT = 400, 200
PLATE = (  # a 0.1 m square plate in the model's z = 0 plane
    np.array([[-0.05, -0.05, 0.0], [0.05, -0.05, 0.0], [0.05, 0.05, 0.0], [-0.05, 0.05, 0.0]]),
    np.array([[0, 1, 2], [0, 2, 3]]),
)


def _translation(x, y, z):
    pose = np.eye(4)
    pose[:3, 3] = [x, y, z]
    return pose


def _render_scene(vertices, faces, poses):
    """Ideal depth and instance ids of non-touching instances (z-buffer over instances)."""
    depth = np.zeros((HEIGHT, WIDTH), dtype=np.float32)
    ids = np.zeros((HEIGHT, WIDTH), dtype=np.int64)
    with RaycastDepthRenderer(vertices, faces) as renderer:
        for k, pose in enumerate(poses):
            d = renderer.depth(pose, K, WIDTH, HEIGHT)
            closer = (d > 0) & ((depth == 0) | (d < depth))
            depth[closer], ids[closer] = d[closer], k + 1
    return depth, ids


@pytest.fixture
def plates():
    """Four plates at z = 1 m, 50 x 50 px each, side by side; samples on the plate."""
    poses = np.stack([_translation(x, 0.0, 1.0) for x in (-0.24, -0.08, 0.08, 0.24)])
    depth, ids = _render_scene(*PLATE, poses)
    samples = sample_surface(*PLATE, 4000, rng=7)
    return samples, poses, depth, masks_from_instance_ids(ids, 4)


def test_plates_fully_and_partly_masked_get_known_overlaps(plates):
    samples, poses, depth, masks = plates
    masks[2, :, 241:] = False  # plate 2 spans columns 216..265: keep u < 240.5, model x < 0
    masks[3, :, 306:] = False  # plate 3 spans columns 296..345: keep u < 305.5, model x < -0.03
    result = annotate(samples, poses, K, masks, depth, [1.0, 0.95, 0.5, 0.2], diameter_m=0.1414)
    assert result.anchor == 0
    expected = [np.nan, 1.0, np.mean(samples[:, 0] < 0.0), np.mean(samples[:, 0] < -0.03)]
    np.testing.assert_allclose(result.overlaps, expected)
    assert 0.45 < expected[2] < 0.55 and 0.17 < expected[3] < 0.23
    assert result.difficulty == (None, "easy", "medium", "hard")
    assert result.n_observed[0] == len(samples)


def test_a_given_anchor_is_measured_from(plates):
    """An anchor chosen by another rule (from predicted masks): overlaps are measured from it."""
    samples, poses, depth, masks = plates
    masks[2, :, 241:] = False
    result = annotate(samples, poses, K, masks, depth, [1.0, 0.95, 0.5, 0.2], diameter_m=0.1414, anchor=2)
    assert result.anchor == 2 and np.isnan(result.overlaps[2]) and result.difficulty[2] is None
    np.testing.assert_allclose(result.overlaps[[0, 1]], np.mean(samples[:, 0] < 0.0))
    with pytest.raises(ValueError, match=r"`anchor` must be an instance index in \[0, 4\); got 4"):
        annotate(samples, poses, K, masks, depth, [1.0] * 4, diameter_m=0.1414, anchor=4)


def test_missing_depth_means_not_observed(plates):
    samples, poses, depth, masks = plates
    depth = depth.copy()
    depth[:, 56:81] = 0.0  # left half of plate 0 (columns 56..105)
    observed = observed_samples(samples, poses[0], K, masks[0], depth, depth_tol_m=0.005)
    np.testing.assert_array_equal(observed, samples[:, 0] > 0.0)


def test_far_side_of_a_cube_is_not_observed(cube):
    vertices, faces = cube
    pose = _translation(0.0, 0.0, 1.05)  # near face at z = 1 m, edges on half-integer coordinates
    depth, ids = _render_scene(vertices, faces, [pose])
    mesh = trimesh.Trimesh(vertices, faces)
    samples = sample_surface(mesh.vertices, mesh.faces, 3000, rng=1)
    tol = depth_tolerance(np.sqrt(3) * 0.1)
    observed = observed_samples(samples, pose, K, ids == 1, depth, depth_tol_m=tol)
    near = np.isclose(samples[:, 2], -0.05)
    assert observed[near].all()
    assert not observed[samples[:, 2] > -0.05 + tol + 1e-9].any()


def test_depth_tolerance_rule():
    assert depth_tolerance(0.2) == 0.005
    assert depth_tolerance(1.0) == pytest.approx(0.01)


@pytest.mark.parametrize(
    "visib, pixels, anchor",
    [([0.5, 0.9, 0.8], [10, 5, 8], 1), ([0.9, 0.5, 0.9], [5, 50, 8], 2), ([0.9, 0.9], [5, 5], 0)],
)
def test_anchor_tie_rule(visib, pixels, anchor):
    assert select_anchor(visib, pixels) == anchor


@pytest.mark.parametrize(
    "overlap, label",
    [(1.0, "easy"), (0.61, "easy"), (0.6, "medium"), (0.45, "medium"), (0.3, "medium"), (0.2999, "hard"), (0.0, "hard")],
)
def test_difficulty_bin_edges(overlap, label):
    assert difficulty_bin(overlap) == label


def test_sampling_is_deterministic_and_uniform_by_area():
    box = trimesh.creation.box((0.1, 0.1, 0.3))
    a = sample_surface(box.vertices, box.faces, 20000, rng=3)
    np.testing.assert_array_equal(a, sample_surface(box.vertices, box.faces, 20000, rng=np.random.default_rng(3)))
    assert not np.array_equal(a, sample_surface(box.vertices, box.faces, 20000, rng=4))
    on_z_faces = np.isclose(np.abs(a[:, 2]), 0.15)
    assert on_z_faces.mean() == pytest.approx(0.02 / (0.02 + 4 * 0.03), abs=0.01)
    assert np.all(np.isclose(np.abs(a), [0.05, 0.05, 0.15]).any(axis=1))


def test_masks_from_instance_ids():
    ids = np.array([[0, 1], [2, 2]])
    np.testing.assert_array_equal(masks_from_instance_ids(ids, 3), [[[0, 1], [0, 0]], [[0, 0], [1, 1]], [[0, 0], [0, 0]]])


def test_bad_annotation_input_is_named(plates):
    samples, poses, depth, masks = plates
    with pytest.raises(ValueError, match=r"`visible_masks` must have shape \(4, 200, 400\); got \(3, 200, 400\)"):
        annotate(samples, poses, K, masks[:3], depth, [1.0] * 4, diameter_m=0.14)
    bent = poses.copy()
    bent[1, 0, 0] = 2.0
    with pytest.raises(ValueError, match=r"`poses\[1\]` must be a rigid transform"):
        annotate(samples, bent, K, masks, depth, [1.0] * 4, diameter_m=0.14)
    with pytest.raises(ValueError, match=r"`overlap` must be in \[0, 1\]; got 1.5"):
        difficulty_bin(1.5)


def _lying_cylinder(x, turn_deg):
    """Pose of the cylinder fixture lying across the image (axis along camera y) at (x, 0, 0.6 m),
    turned by ``turn_deg`` about its own axis."""
    c, s = np.cos(np.radians(turn_deg)), np.sin(np.radians(turn_deg))
    pose = np.eye(4)
    pose[:3, :3] = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]) @ np.array(
        [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    pose[:3, 3] = [x, 0.0, 0.6]
    return pose


@pytest.mark.parametrize("turn_deg", [35.0, 90.0, 180.0])
def test_symmetric_overlap_ignores_a_turn_about_the_symmetry_axis(cylinder, turn_deg):
    vertices, faces = cylinder
    samples = sample_surface(vertices, faces, 3000, rng=2)
    maps = symmetry_sample_maps(samples, symmetry_transforms([], [{"axis": [0, 0, 1], "offset": [0, 0, 0]}]))
    overlaps = {}
    for turn in (0.0, turn_deg):
        poses = np.stack([_lying_cylinder(-0.07, 0.0), _lying_cylinder(0.07, turn)])
        depth, ids = _render_scene(vertices, faces, poses)
        args = (samples, poses, K, masks_from_instance_ids(ids, 2), depth, [1.0, 0.9])
        overlaps[turn] = (annotate(*args, diameter_m=0.1414).overlaps[1],
                          annotate(*args, diameter_m=0.1414, sample_maps=maps).overlaps[1])
    (plain_0, sym_0), (plain_t, sym_t) = overlaps[0.0], overlaps[turn_deg]
    assert sym_t == pytest.approx(sym_0, abs=0.03)  # within the sample spacing of the nearest-sample maps
    assert sym_0 >= plain_0 and sym_t >= plain_t
    assert plain_t < sym_t - 0.2  # the plain overlap sees a different half of the side


def test_without_symmetries_symmetric_and_plain_overlaps_are_identical(plates):
    samples, poses, depth, masks = plates
    masks[2, :, 241:] = False
    masks[3, :, 306:] = False
    maps = symmetry_sample_maps(samples, symmetry_transforms())
    np.testing.assert_array_equal(maps, np.arange(len(samples))[None])
    args = (samples, poses, K, masks, depth, [1.0, 0.95, 0.5, 0.2])
    plain = annotate(*args, diameter_m=0.1414)
    symmetric = annotate(*args, diameter_m=0.1414, sample_maps=maps)
    np.testing.assert_array_equal(symmetric.overlaps, plain.overlaps)
    assert symmetric.difficulty == plain.difficulty


def test_symmetric_overlap_is_the_best_symmetry():
    observed_a = np.array([1, 1, 0, 0], bool)
    observed_b = np.array([0, 0, 1, 1], bool)
    swap = np.array([[0, 1, 2, 3], [2, 3, 0, 1]])
    assert symmetric_overlap_iou(observed_a, observed_b, swap[:1]) == 0.0
    assert symmetric_overlap_iou(observed_a, observed_b, swap) == 1.0
    assert symmetric_overlap_iou(np.zeros(4, bool), np.zeros(4, bool), swap) == 0.0


def test_plate_half_turn_maps_samples_to_their_mirror_images(plates):
    samples = plates[0]
    half_turn = np.diag([-1.0, -1.0, 1.0, 1.0])
    maps = symmetry_sample_maps(samples, np.stack([np.eye(4), half_turn]))
    np.testing.assert_array_equal(maps[0], np.arange(len(samples)))
    spacing = 0.1 / np.sqrt(len(samples))  # mean distance between neighbouring samples, metres
    miss = np.linalg.norm(samples[maps[1]] + samples * [1, 1, -1], axis=1)
    assert miss.mean() < 0.7 * spacing and miss.max() < 3 * spacing  # random points: mean NN ~ 0.5 spacing


def test_bad_sample_maps_are_named(plates):
    samples, poses, depth, masks = plates
    with pytest.raises(ValueError, match=r"`sample_maps` must be non-empty and index `samples_m`"):
        annotate(samples, poses, K, masks, depth, [1.0] * 4, diameter_m=0.14,
                 sample_maps=np.full((1, len(samples)), len(samples)))
