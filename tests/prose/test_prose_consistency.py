import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from prose.consistency import compatibility, consistent_registration, grow_clique, triangle_scores
from prose.registration import ransac, to_matrix


def _problem(seed, m=400, inlier_fraction=0.04, noise=0.0005, structured=0.0):
    """Correspondences with a few per cent right: the regime of PROSE's coarse matches."""
    rng = np.random.default_rng(seed)
    T = to_matrix(Rotation.random(random_state=seed).as_matrix(), rng.uniform(-0.1, 0.1, size=3))
    src = rng.uniform(-0.04, 0.04, size=(m, 3)) + [0, 0, 0.7]
    dst_true = src @ T[:3, :3].T + T[:3, 3]
    good = np.zeros(m, bool)
    good[rng.choice(m, size=int(round(inlier_fraction * m)), replace=False)] = True
    # wrong matches point at other places on the same object (as nearest neighbours in feature space do)
    dst = dst_true[rng.integers(0, m, size=m)]
    if structured:  # a fraction of the wrong ones follow one wrong rigid motion (a symmetric face, repeated teeth)
        wrong = to_matrix(Rotation.random(random_state=seed + 100).as_matrix(), T[:3, 3])
        follow = np.flatnonzero(~good)[: int(round(structured * m))]
        dst[follow] = src[follow] @ wrong[:3, :3].T + wrong[:3, 3]
    dst[good] = dst_true[good]
    dst += rng.normal(scale=noise, size=dst.shape)
    return src, dst, T, good


def _point_error(T_est, T, src):
    """Mean distance between the points moved by the estimate and by the truth, metres."""
    return float(np.mean(np.linalg.norm(src @ (T_est[:3, :3] - T[:3, :3]).T + T_est[:3, 3] - T[:3, 3], axis=1)))


def test_compatibility_keeps_rigid_pairs():
    src, dst, _, good = _problem(0, m=100, inlier_fraction=0.3, noise=0.0)
    graph = compatibility(src, dst, 0.002)
    assert graph.dtype == bool and (graph == graph.T).all() and not graph.diagonal().any()
    assert graph[np.ix_(good, good)].sum() == good.sum() * (good.sum() - 1)  # right matches: a clique


def test_triangle_scores_count_triangles():
    graph = np.zeros((5, 5), bool)
    for a, b in [(0, 1), (1, 2), (0, 2), (2, 3)]:
        graph[a, b] = graph[b, a] = True
    np.testing.assert_array_equal(triangle_scores(graph), [2, 2, 2, 0, 0])  # ordered pairs closing a triangle


def test_grow_clique_returns_mutually_compatible_members():
    rng = np.random.default_rng(1)
    graph = rng.random((60, 60)) < 0.3
    graph = graph & graph.T
    np.fill_diagonal(graph, False)
    clique = grow_clique(graph, 5, 10)
    assert clique[0] == 5 and len(set(clique.tolist())) == len(clique)
    sub = graph[np.ix_(clique, clique)]
    assert sub[~np.eye(len(clique), dtype=bool)].all()
    scores = np.arange(60, dtype=float)  # prefer high indices
    bounded = grow_clique(graph, 5, 10, scores=scores, max_candidates=4)
    neighbours = np.flatnonzero(graph[5])
    assert set(bounded[1:].tolist()) <= set(neighbours[-4:].tolist())


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_consistent_registration_recovers_the_pose_from_4_percent_right_matches(seed):
    src, dst, T, good = _problem(seed)
    result = consistent_registration(src, dst, threshold=0.003, tolerance=0.004)
    assert _point_error(result.T, T, src) < 0.001
    assert result.inliers[good].mean() > 0.9


def test_consistent_registration_works_where_ransac_draws_no_clean_sample():
    # 10 right matches of 400 (2.5 %): 100k 3-point samples hold 1.5 clean ones on average,
    # and a structured wrong motion with 6 supporters competes.
    hits = {"consistent": 0, "ransac": 0}
    for seed in range(4):
        src, dst, T, good = _problem(seed, inlier_fraction=0.025, structured=0.015)
        results = {
            "consistent": consistent_registration(src, dst, threshold=0.003, tolerance=0.004),
            "ransac": ransac(src, dst, threshold=0.003, rng=np.random.default_rng(seed)),
        }
        for name, r in results.items():
            hits[name] += int(_point_error(r.T, T, src) < 0.001 and r.inliers[good].mean() > 0.9)
    assert hits["consistent"] == 4 and hits["ransac"] <= 2


def test_consistent_registration_is_deterministic_and_checks_its_input():
    src, dst, _, _ = _problem(3)
    a = consistent_registration(src, dst)
    b = consistent_registration(src.copy(), dst.copy())
    np.testing.assert_array_equal(a.T, b.T)
    np.testing.assert_array_equal(a.inliers, b.inliers)
    with pytest.raises(ValueError, match="at least 3 correspondences; got 2"):
        consistent_registration(src[:2], dst[:2])
