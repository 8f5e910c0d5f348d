import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from prose._neighbours import NeighbourGrid
from prose.icp import icp, icp_batch
from prose.registration import inlier_mask, kabsch, kabsch_batch, ransac, required_iterations, to_matrix


def _pose(seed):
    rng = np.random.default_rng(seed)
    return to_matrix(Rotation.random(random_state=seed).as_matrix(), rng.uniform(-0.1, 0.1, size=3))


def _apply(T, x):
    return x @ T[:3, :3].T + T[:3, 3]


def _correspondences(seed, m=300, outliers=0.7, noise=0.0005):
    rng = np.random.default_rng(seed)
    T = _pose(seed)
    src = rng.uniform(-0.03, 0.03, size=(m, 3)) + [0, 0, 0.6]
    dst = _apply(T, src) + rng.normal(scale=noise, size=(m, 3))
    bad = rng.random(m) < outliers
    dst[bad] = rng.uniform(-0.03, 0.03, size=(bad.sum(), 3)) + _apply(T, np.array([[0, 0, 0.6]]))
    return src, dst, T, ~bad


def test_kabsch_is_exact_on_noise_free_data():
    rng = np.random.default_rng(0)
    for seed in range(5):
        T = _pose(seed)
        src = rng.normal(size=(10, 3))
        np.testing.assert_allclose(kabsch(src, _apply(T, src)), T, atol=1e-12)


def test_kabsch_returns_a_rotation_for_reflected_data():
    src = np.random.default_rng(1).normal(size=(20, 3))
    R, _ = kabsch_batch(src[None], (src * [1, 1, -1])[None])
    np.testing.assert_allclose(np.linalg.det(R), 1.0)
    np.testing.assert_allclose(R[0] @ R[0].T, np.eye(3), atol=1e-12)


def test_ransac_recovers_the_pose_among_outliers():
    src, dst, T, good = _correspondences(0)
    result = ransac(src, dst, rng=np.random.default_rng(0))
    R_err = np.degrees(Rotation.from_matrix(result.T[:3, :3] @ T[:3, :3].T).magnitude())
    assert R_err < 0.5 and np.linalg.norm(_apply(result.T, src[good]) - _apply(T, src[good]), axis=1).max() < 1e-3
    assert result.n_inliers >= 0.9 * good.sum() and result.inliers.shape == (300,)
    assert 0 < result.inlier_ratio < 0.5


def test_ransac_is_deterministic_by_seed():
    src, dst, _, _ = _correspondences(1, outliers=0.85)
    a = ransac(src, dst, rng=np.random.default_rng(7), confidence=1.0, max_iterations=3000)
    b = ransac(src, dst, rng=np.random.default_rng(7), confidence=1.0, max_iterations=3000)
    np.testing.assert_array_equal(a.T, b.T)
    np.testing.assert_array_equal(a.inliers, b.inliers)


def test_ransac_confidence_controls_the_iterations():
    src, dst, _, _ = _correspondences(2, outliers=0.5)
    fixed = ransac(src, dst, rng=np.random.default_rng(0), confidence=1.0, max_iterations=5000, batch_size=700)
    assert fixed.iterations == 5000
    early = ransac(src, dst, rng=np.random.default_rng(0), confidence=0.999, max_iterations=100_000)
    assert early.iterations < 5000
    assert required_iterations(0.5, 0.999) == pytest.approx(np.log(0.001) / np.log(1 - 0.125))
    assert required_iterations(0.5, 1.0) == float("inf")


def test_ransac_needs_three_correspondences():
    with pytest.raises(ValueError, match="at least 3 correspondences; got 2"):
        ransac(np.zeros((2, 3)), np.zeros((2, 3)), rng=np.random.default_rng(0))


def test_icp_refines_a_close_pose():
    rng = np.random.default_rng(4)
    cloud = rng.uniform(-0.03, 0.03, size=(2000, 3)) * [1, 0.6, 0.3] + [0, 0, 0.6]
    T = _pose(4)
    target = _apply(T, cloud)
    nudge = to_matrix(Rotation.from_rotvec([0.01, -0.01, 0.005]).as_matrix(), [0.001, 0, -0.001])
    refined = icp(cloud, target, nudge @ T, max_distance=0.005, max_iterations=50)
    assert np.abs(_apply(refined, cloud) - target).max() < np.abs(_apply(nudge @ T, cloud) - target).max() / 5


def test_icp_batch_refines_close_poses_and_leaves_unpaired_ones():
    rng = np.random.default_rng(4)
    cloud = rng.uniform(-0.03, 0.03, size=(2000, 3)) * [1, 0.6, 0.3] + [0, 0, 0.6]
    T = _pose(4)
    target = _apply(T, cloud)
    nudges = [to_matrix(Rotation.from_rotvec(v).as_matrix(), u) for v, u in (
        ([0.01, -0.01, 0.005], [0.001, 0, -0.001]), ([0.005, 0.005, -0.005], [0, 0, 0.001]), ([0, 0.012, 0], [-0.001, 0, 0]))]
    far = to_matrix(np.eye(3), [1.0, 0.0, 0.0]) @ T  # 1 m away: no pairs within 5 mm
    start = np.stack([n @ T for n in nudges] + [far])
    refined = icp_batch(start, cloud, target, max_distance=0.005, iterations=30)
    for before, after in zip(start[:3], refined[:3]):
        assert np.abs(_apply(after, cloud) - _apply(T, cloud)).max() < np.abs(_apply(before, cloud) - _apply(T, cloud)).max() / 5
    np.testing.assert_array_equal(refined[3], far)
    np.testing.assert_array_equal(refined, icp_batch(start, cloud, target, max_distance=0.005, iterations=30))


def test_icp_batch_steps_each_hypothesis_as_if_it_were_alone():
    # the hypotheses that stop moving are no longer stepped: the batch must not notice
    rng = np.random.default_rng(6)
    cloud = rng.uniform(-0.03, 0.03, size=(400, 3)) + [0, 0, 0.6]
    T = _pose(6)
    nudges = [to_matrix(Rotation.from_rotvec(rng.normal(0, 0.03, 3)).as_matrix(), rng.normal(0, 0.003, 3)) for _ in range(6)]
    start = np.stack([n @ T for n in nudges])
    refined = icp_batch(start, cloud, _apply(T, cloud), max_distance=0.01, iterations=20)
    for one, batched in zip(start, refined):
        np.testing.assert_array_equal(icp_batch(one[None], cloud, _apply(T, cloud), max_distance=0.01, iterations=20)[0], batched)


def test_icp_batch_coarse_steps_pair_the_first_points_then_every_point():
    rng = np.random.default_rng(7)
    cloud = rng.uniform(-0.03, 0.03, size=(400, 3)) + [0, 0, 0.6]
    T = _pose(7)
    target = _apply(T, cloud)
    start = np.stack([to_matrix(Rotation.from_rotvec(rng.normal(0, 0.03, 3)).as_matrix(), rng.normal(0, 0.003, 3)) @ T
                      for _ in range(4)])
    staged = icp_batch(start, cloud, target, max_distance=0.01, iterations=12, coarse_iterations=8, coarse_points=100)
    by_hand = icp_batch(icp_batch(start, cloud[:100], target, max_distance=0.01, iterations=8), cloud, target,
                        max_distance=0.01, iterations=4)
    np.testing.assert_array_equal(staged, by_hand)
    assert not np.array_equal(staged, icp_batch(start, cloud, target, max_distance=0.01, iterations=12))
    with pytest.raises(ValueError, match=r"coarse_iterations must be in \[0, iterations = 12\]; got 13"):
        icp_batch(start, cloud, target, max_distance=0.01, iterations=12, coarse_iterations=13, coarse_points=100)
    with pytest.raises(ValueError, match="coarse_points must be at least 3 for coarse steps; got 2"):
        icp_batch(start, cloud, target, max_distance=0.01, iterations=12, coarse_iterations=4, coarse_points=2)


def test_neighbour_grid_answers_as_the_kd_tree():
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(7)
    points = rng.uniform(-0.03, 0.03, size=(400, 3)) * [1, 0.6, 0.3] + [0, 0, 0.6]
    points[1] = points[0]  # two points exactly as near to every query: the kd-tree's choice is kept
    queries = np.concatenate([
        points + rng.normal(0, 0.004, points.shape), rng.uniform(-0.08, 0.08, (3000, 3)) + [0, 0, 0.6], points[:2],
    ])
    for max_distance in (0.01, 0.003, 1e-5):  # 1e-5: cells larger than the distance (MAX_CELLS_PER_AXIS)
        distance, index = cKDTree(points).query(queries, distance_upper_bound=max_distance)
        expected = np.where(np.isfinite(distance), index, -1)
        np.testing.assert_array_equal(NeighbourGrid(points, max_distance).nearest(queries), expected)
    with pytest.raises(ValueError, match="max_distance"):
        NeighbourGrid(points, 0.0)
    with pytest.raises(ValueError, match="finite"):  # as the kd-tree
        NeighbourGrid(points, 0.01).nearest(np.array([[np.nan, 0.0, 0.6]]))


def test_weighted_kabsch_with_a_mask_equals_kabsch_on_the_subset():
    src, dst, _, good = _correspondences(4, m=60, outliers=0.5, noise=0.001)
    R, t = kabsch_batch(src[None], dst[None], good[None].astype(float))
    np.testing.assert_allclose(to_matrix(R[0], t[0]), kabsch(src[good], dst[good]), atol=1e-10)
