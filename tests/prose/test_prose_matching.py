import numpy as np
import pytest

from prose.features.fuse import l2_normalise
from prose.matching import (
    Correspondences,
    block_offsets,
    nearest_neighbours,
    read_out,
    row_argmax,
    sparse_similarity,
    top_k_candidates,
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


def test_top_k_candidates_lists_the_best_first():
    rng = np.random.default_rng(0)
    fi = l2_normalise(rng.normal(size=(6, 8)).astype(np.float32))
    fj = l2_normalise(rng.normal(size=(5, 8)).astype(np.float32))
    corr = top_k_candidates(fi, fj, 3)
    assert len(corr) == 18 and (corr.source == np.repeat(np.arange(6), 3)).all()
    sim = fi @ fj.T
    np.testing.assert_array_equal(corr.target[::3], np.argmax(sim, axis=1))
    assert (np.diff(corr.score.reshape(6, 3), axis=1) <= 0).all()
    assert len(top_k_candidates(fi, fj, 10)) == 30  # capped at V_j


def test_read_out_rules():
    block = np.array([[0.9, 0.1, 0.0], [0.2, 0.4, 0.3], [0.0, 0.0, 0.0], [0.1, 0.7, 0.6], [0.55, 0.0, 0.0]], np.float32)
    argmax = read_out(block, "argmax")
    assert argmax.source.tolist() == [0, 1, 3, 4] and argmax.target.tolist() == [0, 1, 1, 0]
    assert read_out(block, "threshold", threshold=0.5).source.tolist() == [0, 3, 4]
    top = read_out(block, "top", fraction=0.6)  # ceil(0.6 * 5) = 3 strongest rows
    assert top.source.tolist() == [0, 3, 4]
    assert len(read_out(block, "top", fraction=0.1)) == 3  # at least 3 rows
    with pytest.raises(ValueError, match="rule must be one of"):
        read_out(block, "best")


def test_union_keeps_distinct_pairs_once():
    a = Correspondences(np.array([0, 1, 2]), np.array([5, 6, 7]), np.array([0.9, 0.8, 0.7], np.float32))
    b = Correspondences(np.array([1, 2]), np.array([6, 3]), np.array([0.1, 0.2], np.float32))
    u = union(a, b)
    assert list(zip(u.source.tolist(), u.target.tolist())) == [(0, 5), (1, 6), (2, 3), (2, 7)]
    np.testing.assert_allclose(u.score, [0.9, 0.8, 0.2, 0.7])
