import numpy as np

from prose.features.fuse import l2_normalise
from prose.matching import (
    Correspondences,
    block_offsets,
    nearest_neighbours,
    row_argmax,
    sparse_similarity,
    union,
)


def _features(rng, n, dim=16):
    return l2_normalise(rng.normal(size=(n, dim)).astype(np.float32))


def test_nearest_neighbours_finds_permuted_copies():
    rng = np.random.default_rng(0)
    fa = _features(rng, 50)
    perm = rng.permutation(50)
    nn = nearest_neighbours(fa, fa[perm])
    np.testing.assert_array_equal(perm[nn.target], np.arange(50))
    np.testing.assert_allclose(nn.score, 1.0, atol=1e-6)


def test_row_argmax_skips_empty_rows():
    scores = np.array([[0.0, 0.0], [0.2, 0.7], [-1.0, -0.5]], np.float32)
    c = row_argmax(scores)
    assert c.source.tolist() == [1] and c.target.tolist() == [1]
    np.testing.assert_allclose(c.score, [0.7])


def test_sparse_similarity_structure_and_range():
    rng = np.random.default_rng(1)
    feats = [_features(rng, n) for n in (30, 20, 25)]
    S = sparse_similarity(feats)
    off = block_offsets([30, 20, 25])
    assert S.shape == (75, 75) and S.dtype == np.float32
    dense = S.toarray()
    assert dense.min() >= 0.0 and dense.max() == 1.0
    for i in range(3):
        assert not dense[off[i] : off[i + 1], off[i] : off[i + 1]].any()
        for j in range(3):
            if i != j:
                block = S[off[i] : off[i + 1], off[j] : off[j + 1]]
                assert np.all(np.diff(block.indptr) <= 1)  # one nearest neighbour per row
    # every ordered pair contributes one entry per row (minus the single 0-weight minimum)
    assert S.nnz >= 2 * 75 - 1


def test_union_keeps_distinct_pairs_once():
    a = Correspondences(np.array([0, 1, 2]), np.array([5, 6, 7]), np.array([0.9, 0.8, 0.7], np.float32))
    b = Correspondences(np.array([1, 2]), np.array([6, 3]), np.array([0.1, 0.2], np.float32))
    u = union(a, b)
    assert list(zip(u.source.tolist(), u.target.tolist())) == [(0, 5), (1, 6), (2, 3), (2, 7)]
    np.testing.assert_allclose(u.score, [0.9, 0.8, 0.2, 0.7])


def test_sparse_similarity_is_the_same_on_two_threads():
    rng = np.random.default_rng(4)
    feats = [_features(rng, n) for n in (30, 20, 25, 12)]
    one, two = sparse_similarity(feats), sparse_similarity(feats, threads=2)
    for a, b in [(one.data, two.data), (one.indices, two.indices), (one.indptr, two.indptr)]:
        np.testing.assert_array_equal(a, b)
