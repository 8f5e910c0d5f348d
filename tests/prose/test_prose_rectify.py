import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from prose.features.appearance import ViTExtractor
from prose.features.rectify import Plane, apply_homography, dominant_plane, face_on_view, rectifying_homography

K = np.array([[600.0, 0.0, 320.0], [0.0, 600.0, 240.0], [0.0, 0.0, 1.0]])


def _tilted_square(tilt_deg, side_m=0.1, depth_m=0.8, n=400, rng=None):
    """Points of a square on a plane tilted about the camera x axis, and its corners."""
    R = Rotation.from_euler("x", tilt_deg, degrees=True).as_matrix()
    uv = (rng.uniform(-0.5, 0.5, (n, 2)) if rng is not None else np.zeros((0, 2))) * side_m
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * side_m / 2
    lift = lambda xy: np.column_stack([xy, np.zeros(len(xy))]) @ R.T + [0.0, 0.0, depth_m]
    return lift(uv), lift(corners), R[:, 2]


def _project(points):
    p = points @ K.T
    return p[:, :2] / p[:, 2:3]


def test_dominant_plane_finds_the_face_among_clutter():
    rng = np.random.default_rng(0)
    face, _, normal = _tilted_square(40, rng=rng)
    clutter = rng.uniform([-0.05, -0.05, 0.75], [0.05, 0.05, 0.85], (150, 3))
    plane = dominant_plane(np.vstack([face, clutter]), 0.002, np.random.default_rng(1))
    # The normal points towards the camera (the face's centre is in front of it).
    assert abs(abs(plane.normal @ normal) - 1) < 1e-6 and plane.normal @ plane.centre < 0
    assert plane.inlier_share == pytest.approx(400 / 550, abs=0.02)


@pytest.mark.parametrize("tilt_deg", [25, 50])
def test_the_face_on_view_shows_a_tilted_square_as_a_square(tilt_deg):
    rng = np.random.default_rng(2)
    face, corners, _ = _tilted_square(tilt_deg, rng=rng)
    plane = dominant_plane(face, 0.002, rng)
    seen = _project(corners)
    sides = lambda c: np.linalg.norm(np.roll(c, -1, axis=0) - c, axis=1)
    assert sides(seen).max() / sides(seen).min() > 1.1  # foreshortened in the image
    face_on = apply_homography(rectifying_homography(K, plane, np.deg2rad(80)), seen)
    np.testing.assert_allclose(sides(face_on) / sides(face_on).mean(), 1.0, atol=1e-6)
    diagonals = np.linalg.norm(face_on[2] - face_on[0]), np.linalg.norm(face_on[3] - face_on[1])
    assert diagonals[0] == pytest.approx(diagonals[1], rel=1e-6)
    # A capped turn goes part of the way only.
    part = apply_homography(rectifying_homography(K, plane, np.deg2rad(tilt_deg / 2)), seen)
    assert 1.0 + 1e-3 < sides(part).max() / sides(part).min() < sides(seen).max() / sides(seen).min()


def test_a_face_already_facing_the_camera_keeps_the_image():
    plane = Plane(normal=np.array([0.0, 0.0, -1.0]), centre=np.array([0.0, 0.0, 1.0]), inlier_share=1.0)
    np.testing.assert_array_equal(rectifying_homography(K, plane, 1.0), np.eye(3))


def test_a_curved_instance_has_no_face_to_turn_to():
    rng = np.random.default_rng(3)
    directions = rng.normal(size=(2000, 3))
    ball = 0.05 * directions / np.linalg.norm(directions, axis=1, keepdims=True) + [0.0, 0.0, 0.8]
    assert face_on_view(K, ball, _project(ball), distance_m=0.002, min_inlier_share=0.25, max_turn_rad=1.0,
                        rng=np.random.default_rng(4)) is None
    face, _, _ = _tilted_square(40, rng=rng)
    H = face_on_view(K, face, _project(face), distance_m=0.002, min_inlier_share=0.25, max_turn_rad=1.0,
                     rng=np.random.default_rng(4))
    assert H is not None and H.shape == (3, 3)


def test_dominant_plane_rejects_bad_input():
    with pytest.raises(ValueError, match=r"points_m must have shape \(n >= 3, 3\)"):
        dominant_plane(np.zeros((2, 3)), 0.01, np.random.default_rng(0))


def test_crops_through_the_identity_view_are_the_plain_crops(tmp_path, tiny_models):
    vit = ViTExtractor(tiny_models.tiny_vit(tmp_path / "vit.onnx", channels=8), crop_size=112, padding=0.1)
    rng = np.random.default_rng(5)
    image = rng.integers(0, 255, (120, 160, 3), dtype=np.uint8)
    mask = np.zeros((120, 160), bool)
    mask[20:100, 40:120] = True
    pixels = np.argwhere(mask)[::41][:, ::-1].astype(np.float64)
    plain = vit(image, [mask], [pixels], (0.0, 1.0))[0]
    through = vit(image, [mask], [pixels], (0.0, 1.0), homographies=[np.eye(3)])[0]
    np.testing.assert_allclose(through, plain, atol=2e-3)  # warpPerspective vs warpAffine rounding
