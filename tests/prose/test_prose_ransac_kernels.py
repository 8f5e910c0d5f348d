"""RANSAC's compiled 3-point Kabsch against the SVD route it replaces."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from prose._ransac_kernels import column_counts_below, triplet_kabsch
from prose.registration import _sample_triplets, kabsch_batch


def _cost(R, t, src, dst, triplets):
    """Sum of squared residuals of each triplet under (R, t), (b,)."""
    moved = np.einsum("bij,bmj->bmi", R, src[triplets]) + t[:, None]
    return np.sum((moved - dst[triplets]) ** 2, axis=(1, 2))


def _check_proper(R):
    np.testing.assert_allclose(np.einsum("bji,bjk->bik", R, R), np.broadcast_to(np.eye(3), R.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)


def test_random_triplets_give_the_svd_route_s_transforms():
    rng = np.random.default_rng(0)
    src = rng.normal(size=(500, 3)) * 0.03 + [0.0, 0.0, 0.6]
    dst = rng.normal(size=(500, 3)) * 0.03 + [0.1, 0.0, 0.7]
    triplets = _sample_triplets(500, 5000, rng)
    R, t = triplet_kabsch(src, dst, triplets)
    R_svd, t_svd = kabsch_batch(src[triplets], dst[triplets])
    _check_proper(R)
    np.testing.assert_allclose(R, R_svd, atol=1e-10)
    np.testing.assert_allclose(t, t_svd, atol=1e-11)


def test_a_rigid_motion_is_recovered_exactly():
    rng = np.random.default_rng(1)
    src = rng.uniform(-0.05, 0.05, size=(50, 3))
    R0 = Rotation.random(random_state=2).as_matrix()
    t0 = np.array([0.02, -0.01, 0.5])
    triplets = _sample_triplets(50, 200, rng)
    R, t = triplet_kabsch(src, src @ R0.T + t0, triplets)
    np.testing.assert_allclose(R, np.broadcast_to(R0, R.shape), atol=1e-12)
    np.testing.assert_allclose(t, np.broadcast_to(t0, t.shape), atol=1e-12)


def test_mirrored_triangles_get_the_best_proper_rotation():
    """A triangle and its mirror image: no rotation maps one onto the other, the best fits as the SVD's does."""
    rng = np.random.default_rng(3)
    src = rng.normal(size=(60, 3))
    dst = src * [1.0, 1.0, -1.0]
    triplets = _sample_triplets(60, 300, rng)
    R, t = triplet_kabsch(src, dst, triplets)
    R_svd, t_svd = kabsch_batch(src[triplets], dst[triplets])
    _check_proper(R)
    np.testing.assert_allclose(_cost(R, t, src, dst, triplets), _cost(R_svd, t_svd, src, dst, triplets), atol=1e-12)


@pytest.mark.parametrize("case", ["collinear", "repeated", "one point"])
def test_flat_triplets_get_an_optimal_proper_rotation(case):
    """Collinear or repeated points: every rotation about the line is optimal; one of them is returned."""
    rng = np.random.default_rng(4)
    direction = rng.normal(size=3)
    if case == "collinear":
        src = np.outer([0.0, 0.01, 0.03], direction) + [0.0, 0.0, 0.5]
    elif case == "repeated":
        src = np.array([[0.0, 0.0, 0.5], [0.0, 0.0, 0.5], [0.02, 0.01, 0.5]])
    else:
        src = np.full((3, 3), 0.5)
    dst = src @ Rotation.random(random_state=5).as_matrix().T + [0.1, 0.0, 0.0] + rng.normal(scale=1e-3, size=(3, 3))
    triplets = np.array([[0, 1, 2], [2, 0, 1]])
    R, t = triplet_kabsch(src, dst, triplets)
    R_svd, t_svd = kabsch_batch(src[triplets], dst[triplets])
    assert np.all(np.isfinite(R)) and np.all(np.isfinite(t))
    _check_proper(R)
    np.testing.assert_allclose(_cost(R, t, src, dst, triplets), _cost(R_svd, t_svd, src, dst, triplets), atol=1e-12)


def test_bad_input_is_named():
    points = np.zeros((5, 3))
    with pytest.raises(ValueError, match="triplets must index rows"):
        triplet_kabsch(points, points, np.array([[0, 1, 5]]))
    with pytest.raises(ValueError, match=r"triplets must be \(b, 3\)"):
        triplet_kabsch(points, points, np.array([0, 1, 2]))
    with pytest.raises(ValueError, match="one shape"):
        triplet_kabsch(points, points[:4], np.array([[0, 1, 2]]))


def test_column_counts_equal_numpy_s():
    values = np.random.default_rng(6).random((300, 70))
    values[3, 5] = np.nan
    np.testing.assert_array_equal(column_counts_below(values, 0.25), np.count_nonzero(values < 0.25, axis=0))
    with pytest.raises(ValueError, match=r"values must be \(m, b\)"):
        column_counts_below(values[0], 0.5)
