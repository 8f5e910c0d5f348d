import numpy as np
from scipy.spatial.transform import Rotation

from prose.sampling import farthest_point_sampling


def test_fps_is_deterministic_distinct_and_spread():
    rng = np.random.default_rng(0)
    points = rng.uniform(size=(2000, 3))
    idx = farthest_point_sampling(points, 100)
    assert idx.dtype == np.int64 and len(np.unique(idx)) == 100
    np.testing.assert_array_equal(idx, farthest_point_sampling(points, 100))
    # FPS covers the cloud better than the first 100 points do.
    def coverage(sel):
        d = np.linalg.norm(points[:, None] - points[sel][None], axis=2).min(axis=1)
        return d.max()
    assert coverage(idx) < 0.6 * coverage(np.arange(100))


def test_fps_start_is_independent_of_order_and_moves_with_the_cloud():
    rng = np.random.default_rng(1)
    points = rng.normal(size=(500, 3))
    perm = rng.permutation(500)
    a = points[farthest_point_sampling(points, 50)]
    b = points[perm][farthest_point_sampling(points[perm], 50)]
    np.testing.assert_allclose(a, b)
    R = Rotation.random(random_state=2).as_matrix()
    moved = points @ R.T + [0.1, 0.2, 0.3]
    np.testing.assert_array_equal(farthest_point_sampling(points, 50), farthest_point_sampling(moved, 50))


def test_fps_returns_everything_for_small_clouds():
    points = np.random.default_rng(2).normal(size=(7, 3))
    idx = farthest_point_sampling(points, 400)
    assert sorted(idx.tolist()) == list(range(7))
    assert farthest_point_sampling(np.zeros((0, 3)), 10).shape == (0,)


def test_fps_is_the_greedy_rule_with_ties_to_the_lowest_index():
    """On integer points every squared distance is exact, so a plain greedy FPS written here must
    give the same order, ties included."""
    points = np.stack(np.meshgrid(np.arange(6.0), np.arange(5.0), np.arange(3.0), indexing="ij"), -1).reshape(-1, 3)
    centred = points - points.mean(axis=0)
    chosen = [int(np.argmax((centred**2).sum(axis=1)))]
    nearest = np.full(len(points), np.inf)
    for _ in range(39):
        nearest = np.minimum(nearest, ((points - points[chosen[-1]]) ** 2).sum(axis=1))
        chosen.append(int(np.argmax(nearest)))
    np.testing.assert_array_equal(farthest_point_sampling(points, 40), chosen)
