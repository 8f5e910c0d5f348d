"""The compiled FPFH gives Open3D's ``compute_fpfh_feature`` bit for bit."""

import numpy as np
import open3d as o3d
import pytest

from prose.features._fpfh_kernels import fpfh_at
from prose.features.geometry import FpfhParams, fpfh_clouds, object_size
from prose.lift import lift_mask
from prose.testing import frames


def _open3d_fpfh(points, normals, radius, max_nn, described):
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    cloud.normals = o3d.utility.Vector3dVector(normals)
    search = o3d.geometry.KDTreeSearchParamHybrid(radius, max_nn)
    return np.asarray(o3d.pipelines.registration.compute_fpfh_feature(cloud, search, described.tolist()).data).T


def _with_open3d_normals(points, radius):
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    cloud.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius, 200))
    cloud.orient_normals_towards_camera_location(np.zeros(3))
    return np.asarray(cloud.normals)


def _rendered_instances(count=3, seed=0):
    scene = frames.render(frames.random_poses(count, rng=seed))
    obs = scene.observation()
    return [lift_mask(obs.depth, obs.K, m).points for m in obs.masks]


def _bumpy(n, seed):
    rng = np.random.default_rng(seed)
    xy = rng.uniform(-0.03, 0.03, size=(n, 2))
    z = 0.005 * np.sin(xy[:, 0] * 150) * np.cos(xy[:, 1] * 90)
    return np.column_stack([xy, z]) + [0, 0, 0.5]


@pytest.mark.parametrize("max_nn", [2000, 40])  # above every count; below it (the truncated path)
def test_descriptors_are_open3ds_bits_on_rendered_instances(max_nn):
    clouds = _rendered_instances()
    size = object_size(clouds)
    for points in clouds:
        normals = _with_open3d_normals(points, 0.1 * size)
        described = np.arange(0, len(points), 7, dtype=np.int64)
        mine = fpfh_at(points, normals, 0.25 * size, max_nn, described)
        np.testing.assert_array_equal(mine, _open3d_fpfh(points, normals, 0.25 * size, max_nn, described))


def test_descriptors_are_open3ds_on_a_plane_with_equal_angles():
    """On a flat grid every normal is the same, both angles of a pair are equal (no symmetric shortcut),
    and the cross product of a pair can vanish. Neighbours of a grid are at exactly equal distances,
    summed in the tree's order by Open3D: the last bits may differ there."""
    u, v = np.meshgrid(np.arange(12) * 0.002, np.arange(10) * 0.002)
    points = np.column_stack([u.ravel(), v.ravel(), np.full(u.size, 0.4)])
    normals = np.tile([0.0, 0.0, -1.0], (len(points), 1))
    tilted = normals.copy()
    tilted[::5] = [0.0, 0.6, -0.8]  # some pairs in general position too
    described = np.arange(len(points), dtype=np.int64)
    np.testing.assert_array_equal(fpfh_at(points, normals, 0.0061, 2000, described),
                                  _open3d_fpfh(points, normals, 0.0061, 2000, described))
    np.testing.assert_allclose(fpfh_at(points, tilted, 0.0061, 2000, described),
                               _open3d_fpfh(points, tilted, 0.0061, 2000, described), rtol=1e-13, atol=1e-12)


def test_descriptors_are_open3ds_bits_with_duplicate_and_isolated_points():
    points = _bumpy(400, seed=1)
    points = np.vstack([points, points[:5], [[1.0, 1.0, 1.0]]])  # five points twice, one alone
    normals = _with_open3d_normals(points, 0.006)
    described = np.array([0, 3, 200, 400, 404, 405], dtype=np.int64)  # sorted, as Open3D returns them
    np.testing.assert_array_equal(fpfh_at(points, normals, 0.012, 2000, described),
                                  _open3d_fpfh(points, normals, 0.012, 2000, described))


def test_clouds_give_the_same_bits_on_one_thread_and_on_two():
    clouds = _rendered_instances(4, seed=2)
    size = object_size(clouds)
    at = [np.arange(0, len(c), 3) for c in clouds]
    one = fpfh_clouds(clouds, size=size, params=FpfhParams(), at=at, threads=1)
    two = fpfh_clouds(clouds, size=size, params=FpfhParams(), at=at, threads=2)
    assert [d.shape for d in one] == [(len(a), 33) for a in at]
    for a, b in zip(one, two):
        np.testing.assert_array_equal(a, b)
