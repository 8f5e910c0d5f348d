"""Point-to-plane refinement: sample normals, the linearised step and icp_batch with target normals."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from prose.registration import icp_batch, point_to_plane_step, sample_normals


def three_faces(spacing_m=0.0015, half_m=0.01, centre=(0.0, 0.0, 0.5)):
    """Points on three faces of a cube corner (a partial view of a box), metres."""
    g = np.arange(-half_m, half_m + 1e-9, spacing_m)
    X, Y = (a.ravel() for a in np.meshgrid(g, g))
    low = np.full(X.size, -half_m)
    return np.concatenate([np.c_[X, Y, low], np.c_[X, low, Y], np.c_[low, X, Y]]) + np.asarray(centre)


def moved_copy(points, rotvec, shift_m):
    """points turned about their centroid by rotvec and shifted; the pose mapping points onto it."""
    R = Rotation.from_rotvec(rotvec).as_matrix()
    c = points.mean(axis=0)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, c + np.asarray(shift_m) - R @ c
    return points @ T[:3, :3].T + T[:3, 3], T


def pose_error(T, T_true):
    """(rotation error deg, translation error mm at the points' centroid) of T against T_true."""
    angle = np.degrees(Rotation.from_matrix(T[:3, :3] @ T_true[:3, :3].T).magnitude())
    return angle, 1000 * np.linalg.norm(T[:3, 3] - T_true[:3, 3])


def test_sample_normals_of_a_tilted_plane_face_the_camera():
    rng = np.random.default_rng(0)
    xy = rng.uniform(-0.02, 0.02, size=(300, 2))
    normal = np.array([0.3, -0.2, -1.0]) / np.linalg.norm([0.3, -0.2, -1.0])
    z = 0.6 - (normal[0] * xy[:, 0] + normal[1] * xy[:, 1]) / normal[2]
    points = np.c_[xy, z]
    normals = sample_normals(points)
    assert normals.shape == (300, 3)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-9)
    np.testing.assert_allclose(normals @ normal, 1.0, atol=1e-6)
    # the same plane with the normals computed on a flipped copy still faces the camera
    assert np.all(np.einsum("ni,ni->n", sample_normals(points[::-1]), points[::-1]) <= 0)


def test_one_step_recovers_a_small_motion_exactly_to_first_order():
    source = three_faces()
    target, T_true = moved_copy(source, [0.002, -0.001, 0.0015], [0.0004, -0.0002, 0.0003])
    normals = sample_normals(target)
    motion = point_to_plane_step(source[None], target[None], normals[None], np.ones((1, len(source))))[0]
    angle, shift_mm = pose_error(motion, T_true)
    assert angle < 0.01 and shift_mm < 0.01


@pytest.mark.parametrize("rotvec", [[0.05, -0.08, 0.1], [0.15, -0.2, 0.1], [0.3, -0.2, 0.1]])
def test_point_to_plane_icp_converges_where_point_to_point_stalls(rotvec):
    """A corner turned by 8-21 deg: point-to-plane ICP lands on the pose within 3 steps, to 0.01 deg."""
    source = three_faces()
    target, T_true = moved_copy(source, rotvec, [0.002, -0.001, 0.003])
    plane = icp_batch(np.eye(4)[None], source, target, max_distance=0.01, iterations=5,
                      target_normals=sample_normals(target))[0]
    angle, shift_mm = pose_error(plane, T_true)
    assert angle < 0.01 and shift_mm < 0.01
    point = icp_batch(np.eye(4)[None], source, target, max_distance=0.01, iterations=5)[0]
    assert pose_error(point, T_true)[0] > 1.0  # the grid's nearest neighbours hold point-to-point back


def test_point_to_plane_leaves_unpaired_hypotheses_and_is_deterministic():
    source = three_faces()
    target, T_true = moved_copy(source, [0.1, 0.0, 0.05], [0.001, 0.0, 0.0])
    far = np.eye(4)
    far[:3, 3] = [1.0, 0.0, 0.0]  # no target point within max_distance
    T_init = np.stack([np.eye(4), far])
    normals = sample_normals(target)
    first = icp_batch(T_init, source, target, max_distance=0.01, iterations=10, target_normals=normals)
    second = icp_batch(T_init, source, target, max_distance=0.01, iterations=10, target_normals=normals)
    np.testing.assert_array_equal(first, second)
    np.testing.assert_array_equal(first[1], far)
    assert pose_error(first[0], T_true)[0] < 0.01

