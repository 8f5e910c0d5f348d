"""The sparse synchroniser: kernels, candidate set, fidelity to dense MatchALS, determinism, config.

Cycle consistency of both solvers: tests/prose/test_prose_sync.py.
"""

import numpy as np
import pytest
import scipy.sparse as sp

import prose
from prose.matching import block_offsets
from prose.sync import (
    RANK_PER_POINT,
    DenseSyncResult,
    SparseSyncResult,
    SpectralSyncResult,
    SyncResult,
    _kernels,
    default_rank,
    synchronise,
)
from prose.sync import _chunks
from prose.sync._chunks import RowChunks, row_chunks
from prose.sync.candidates import DIAGONAL, OTHER_BLOCK, OWN_BLOCK, candidate_pattern


@pytest.fixture(scope="module")
def pp(planted_problems):
    return planted_problems


def _symmetric_w(pp, **kw):
    S, off, latent = pp.planted(**kw)
    W = ((S + S.T) * 0.5).tocsr().astype(np.float32)
    return W, off, latent


def test_kernels_match_dense_products():
    rng = np.random.default_rng(0)
    off = block_offsets([5, 7, 6, 23])  # rows of 0 to > 8 entries per block: full and short groups of four
    n, k = int(off[-1]), 9
    M = sp.random(n, n, density=0.3, format="csr", dtype=np.float32, random_state=1)
    M = (M + M.T).tocsr()
    M.sort_indices()
    bp = _kernels.block_pointers(M.indptr.astype(np.int64), M.indices, off)
    rows = np.repeat(np.arange(n), np.diff(M.indptr))
    for r in range(n):  # row r's entries in block j lie in bp[r, j]:bp[r, j + 1]
        for j in range(4):
            cols = M.indices[bp[r, j] : bp[r, j + 1]]
            assert np.all((cols >= off[j]) & (cols < off[j + 1]))
    assert np.array_equal(bp[:, 0], M.indptr[:-1]) and np.array_equal(bp[:, -1], M.indptr[1:])
    D = rng.random((n, k), dtype=np.float32)
    out = np.full((n, k), np.nan, np.float32)
    row = rng.random(k, dtype=np.float32)
    _kernels.spmm(bp, off, M.indices, M.data, D, row, out, 0, n)
    np.testing.assert_allclose(out, M @ D + row, rtol=1e-5)
    A, B = rng.random((n, k), dtype=np.float32), rng.random((n, k), dtype=np.float32)
    x = np.empty(M.nnz, np.float32)
    _kernels.sddmm(bp, off, M.indices, A, B, x, 0, n)
    np.testing.assert_allclose(x, (A @ B.T)[rows, M.indices], rtol=1e-5)
    # row ranges cutting through blocks give every row the same bits as the whole range
    split_out = np.full((n, k), np.nan, np.float32)
    split_x = np.full(M.nnz, np.nan, np.float32)
    for lo, hi in [(0, 3), (3, 14), (14, 15), (15, n)]:
        _kernels.spmm(bp, off, M.indices, M.data, D, row, split_out, lo, hi)
        _kernels.sddmm(bp, off, M.indices, A, B, split_x, lo, hi)
    np.testing.assert_array_equal(split_out, out)
    np.testing.assert_array_equal(split_x, x)


@pytest.mark.parametrize("n_rows", [1, 3, 1200, 2048, 2049, 4000, 12000])
def test_row_chunks_are_an_even_count_of_near_equal_ranges_that_cover_the_rows(n_rows):
    chunks = row_chunks(n_rows)
    sizes = [hi - lo for lo, hi in chunks]
    assert chunks[0][0] == 0 and chunks[-1][1] == n_rows
    assert all(a[1] == b[0] for a, b in zip(chunks[:-1], chunks[1:]))
    assert min(sizes) >= 1 and max(sizes) <= _chunks.CHUNK_ROWS and max(sizes) - min(sizes) <= 1
    assert len(chunks) % 2 == 0 or n_rows == 1
    with pytest.raises(ValueError, match="n_rows"):
        row_chunks(0)


@pytest.mark.parametrize("threads", [1, 3])
def test_row_chunks_gram_and_ridge_solve(monkeypatch, threads):
    monkeypatch.setattr(_chunks, "CHUNK_ROWS", 64)  # 6 chunks of 300 rows
    rng = np.random.default_rng(0)
    F = rng.random((300, 40), dtype=np.float32)
    rhs = rng.standard_normal((300, 40), dtype=np.float32)
    expected = rhs @ np.linalg.inv(F.T.astype(np.float64) @ F + 0.7 * np.eye(40))
    with RowChunks(300, threads) as chunks:
        assert len(chunks.chunks) == 6
        gram = chunks.gram(F)
        np.testing.assert_allclose(gram, F.T.astype(np.float64) @ F, rtol=1e-5)
        out = chunks.ridge_solve(rhs, gram, 0.7)
        assert out is rhs
        np.testing.assert_allclose(out, expected, rtol=1e-4, atol=1e-5 * np.abs(expected).max())
        with pytest.raises(ValueError, match="C-contiguous float32"):
            chunks.ridge_solve(rhs.T, gram, 0.7)
        source = rng.standard_normal((300, 40), dtype=np.float32)
        filled = np.zeros_like(source)

        def fill(lo, hi):
            filled[lo:hi] = source[lo:hi]

        # the right-hand side written beside the factor: the same bits as written before it
        want = chunks.ridge_solve(source.copy(), gram, 0.7)
        np.testing.assert_array_equal(chunks.ridge_solve(filled, gram, 0.7, fill=fill), want)
    for bad in (0, 1.5, True):
        with pytest.raises(ValueError, match="threads"):
            RowChunks(300, bad)


def test_upper_triangular_solve_is_scipys_strsm_bit_for_bit():
    from scipy.linalg import blas

    from prose.sync._fortran import upper_triangular_solve

    rng = np.random.default_rng(1)
    F = rng.random((257, 33), dtype=np.float32)
    upper = np.linalg.cholesky(F.T.astype(np.float64) @ F + 0.5 * np.eye(33)).T.astype(np.float32)
    for transposed in (True, False):
        want, got = F.copy(), F.copy()
        blas.strsm(1.0, upper, want.T, side=0, lower=0, trans_a=int(transposed), overwrite_b=1)
        upper_triangular_solve(np.asfortranarray(upper), got, transposed=transposed)
        np.testing.assert_array_equal(got, want)
    with pytest.raises(ValueError, match="Fortran-ordered"):
        upper_triangular_solve(np.ascontiguousarray(upper), F.copy(), transposed=True)
    with pytest.raises(ValueError, match=r"\(33, 33\) to match"):
        upper_triangular_solve(np.asfortranarray(upper[:5, :5]), F.copy(), transposed=True)


def test_upper_cholesky_is_scipys_dpotrf_bit_for_bit():
    from scipy.linalg import lapack

    from prose.sync._fortran import upper_cholesky

    rng = np.random.default_rng(2)
    F = rng.random((90, 37))
    spd = F.T @ F + 0.3 * np.eye(37)
    want, info = lapack.dpotrf(spd, lower=False)
    got = np.asfortranarray(spd)
    assert info == 0 and upper_cholesky(got) == 0
    np.testing.assert_array_equal(got, want)
    indefinite = np.asfortranarray(np.diag([1.0, -1.0, 2.0]))
    assert upper_cholesky(indefinite) == 2
    with pytest.raises(ValueError, match="square Fortran-ordered float64"):
        upper_cholesky(np.ascontiguousarray(spd[:, :5]))
    with pytest.raises(ValueError, match="square Fortran-ordered float64"):
        upper_cholesky(np.asfortranarray(spd, dtype=np.float32))


def test_sparse_sync_is_the_same_bits_at_any_thread_count(pp, monkeypatch):
    monkeypatch.setattr(_chunks, "CHUNK_ROWS", 24)  # 10 chunks of V = 200, cutting through the blocks of 40
    S, off, _ = pp.planted(instances=5, seed=3)
    runs = [synchronise(S, off, solver="sparse", threads=t, max_iterations=8, rng=np.random.default_rng(5))
            for t in (1, 2, 3)]
    for other in runs[1:]:
        assert other.C.nnz == runs[0].C.nnz
        np.testing.assert_array_equal(other.C.toarray(), runs[0].C.toarray())
        assert (other.primal_residual, other.dual_residual) == (runs[0].primal_residual, runs[0].dual_residual)


def test_candidate_pattern_is_symmetric_and_holds_diagonal_matches_and_votes(pp):
    W, off, _ = _symmetric_w(pp, instances=4, universe=30, visible=20, wrong=0.4, seed=1)
    pattern = candidate_pattern(W, off, votes=2)
    n = W.shape[0]
    P = sp.csr_matrix((np.ones(pattern.nnz), pattern.indices, pattern.indptr), shape=(n, n))
    assert (P != P.T).nnz == 0
    assert np.all(P.diagonal() == 1)
    assert (W.astype(bool) > P.astype(bool)).nnz == 0  # every coarse match is a candidate
    # the transpose map sends (r, c) to (c, r)
    assert np.array_equal(pattern.rows[pattern.transpose], pattern.indices)
    assert np.array_equal(pattern.indices[pattern.transpose], pattern.rows)
    block = np.searchsorted(off, np.arange(n), side="right") - 1
    same = block[pattern.rows] == block[pattern.indices]
    assert np.array_equal(pattern.kind == DIAGONAL, pattern.rows == pattern.indices)
    assert np.array_equal(pattern.kind == OWN_BLOCK, same & (pattern.rows != pattern.indices))
    assert np.array_equal(pattern.kind == OTHER_BLOCK, ~same)
    # every extra candidate is a two-hop entry of W W, at most `votes` per row and block (before symmetrising)
    WW = (W @ W).tocsr()
    extra = (P - W.astype(bool) - sp.eye(n)).tocoo()
    extra = extra.multiply(extra > 0).tocoo()
    both = np.asarray(WW[extra.row, extra.col]).ravel()
    assert extra.nnz > 0 and np.all(both > 0)
    none = candidate_pattern(W, off, votes=0)
    assert none.nnz == W.nnz + n


def test_gather_reads_values_and_refuses_entries_outside_the_pattern(pp):
    W, off, _ = _symmetric_w(pp, instances=3, universe=20, visible=10, seed=2)
    pattern = candidate_pattern(W, off, votes=0)
    values = pattern.gather(W)
    np.testing.assert_array_equal(values[pattern.kind == DIAGONAL], 0)
    np.testing.assert_array_equal(values, np.asarray(W[pattern.rows, pattern.indices]).ravel())
    P = sp.csr_matrix((np.ones(pattern.nnz), pattern.indices, pattern.indptr), shape=W.shape).toarray()
    r, c = np.argwhere(P == 0)[0]
    with pytest.raises(ValueError, match="outside the candidate pattern"):
        pattern.gather(sp.csr_matrix(([1.0], ([r], [c])), shape=W.shape))


def _metrics(pp, res, latent):
    n = len(latent)
    maps = {(i, j): res.correspondences(i, j) for i, j in pp.all_pairs(n)}
    strong = {key: pp.strong(c) for key, c in maps.items()}
    return dict(
        precision=pp.precision(maps, latent),
        recall=pp.recall(maps, latent),
        precision_05=pp.precision(strong, latent),
        recall_05=pp.recall(strong, latent),
    )


# (instances, visible points W, universe, wrong-match rate, seed)
FIDELITY_CASES = [
    (4, 40, 60, 0.3, 0),
    (8, 40, 60, 0.3, 1),
    (10, 30, 50, 0.5, 3),
    (12, 40, 80, 0.5, 5),
    (6, 80, 100, 0.5, 6),
    (6, 50, 100, 0.6, 2),
    (5, 60, 120, 0.7, 4),
    (3, 40, 60, 0.5, 7),
]


@pytest.mark.parametrize("instances, visible, universe, wrong, seed", FIDELITY_CASES)
def test_row_argmax_matches_dense_matchals_within_002(pp, instances, visible, universe, wrong, seed):
    S, off, latent = pp.planted(instances=instances, universe=universe, visible=visible, wrong=wrong, seed=seed)
    dense = _metrics(pp, synchronise(S, off, solver="dense", rng=np.random.default_rng(0)), latent)
    sparse = _metrics(pp, synchronise(S, off, solver="sparse", rng=np.random.default_rng(0)), latent)
    assert sparse["precision"] >= dense["precision"] - 0.02, (sparse, dense)
    assert sparse["recall"] >= dense["recall"] - 0.02, (sparse, dense)
    # C* > 0.5 is a different readout: reported in the benchmark, only sanity-checked here
    assert sparse["precision_05"] > 0.25 and sparse["recall_05"] > 0.25


def test_sparse_sync_is_deterministic_symmetric_and_follows_the_protocol(pp):
    S, off, _ = pp.planted(instances=5, seed=3)
    a = synchronise(S, off, solver="sparse", rng=np.random.default_rng(5), max_iterations=10)
    b = synchronise(S, off, solver="sparse", rng=np.random.default_rng(5), max_iterations=10)
    assert isinstance(a, SparseSyncResult) and isinstance(a, SyncResult)
    assert isinstance(synchronise(S, off, solver="dense", rng=np.random.default_rng(5), max_iterations=2), DenseSyncResult)
    assert (a.C != b.C).nnz == 0 and a.iterations == b.iterations == 10 and not a.converged
    assert a.rank == default_rank(np.diff(off), "sparse") == RANK_PER_POINT["sparse"] * 40
    for i, j in [(0, 1), (3, 2)]:
        block = a.block(i, j)
        assert block.dtype == np.float32 and block.shape == (40, 40)
        assert block.min() >= 0 and block.max() <= 1
        np.testing.assert_array_equal(block, a.block(j, i).T)
        c = a.correspondences(i, j)
        np.testing.assert_array_equal(c.target, np.argmax(block[c.source], axis=1))
    np.testing.assert_array_equal(a.block(2, 2), np.eye(40, dtype=np.float32))
    assert np.isfinite(a.primal_residual) and np.isfinite(a.dual_residual)


def test_rank_overrides_the_solver_default(pp):
    S, off, _ = pp.planted(instances=3, seed=4)
    assert synchronise(S, off, solver="sparse", rank=17, max_iterations=2, rng=np.random.default_rng(0)).rank == 17
    assert default_rank(np.array([30, 50]), "dense") == 80 and default_rank(np.array([30, 50]), "sparse") == 80
    assert default_rank(np.array([300, 500, 400]), "sparse") == 1200


def test_solver_inputs_are_validated(pp):
    S, off, _ = pp.planted(instances=3, seed=4)
    with pytest.raises(ValueError, match=r"solver must be one of \['dense', 'sparse', 'spectral'\]; got 'fast'"):
        synchronise(S, off, solver="fast", rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match=r"S must have shape \(V, V\) = \(120, 120\) to match offsets; got \(119, 119\)"):
        synchronise(S[:119, :119], off, rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="offsets must be non-decreasing block offsets starting at 0"):
        synchronise(S, off[::-1], rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="rank must be an integer >= 1 or None; got 0"):
        synchronise(S, off, rank=0, rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match=r"ProseConfig.sync_solver must be one of \['dense', 'sparse', 'spectral'\]; got 'admm'"):
        prose.ProseConfig(sync_solver="admm")
    assert prose.ProseConfig().sync_solver == "spectral" and prose.ProseConfig.paper().sync_solver == "sparse"


@pytest.mark.parametrize("solver, kind, iterations", [
    ("dense", DenseSyncResult, 3), ("sparse", SparseSyncResult, 3), ("spectral", SpectralSyncResult, 1)])
def test_the_pipeline_runs_the_configured_solver(solver, kind, iterations):
    rng = np.random.default_rng(0)
    samples = {i: rng.normal(scale=0.02, size=(30, 3)) for i in range(3)}
    features = {i: rng.normal(size=(30, 8)).astype(np.float32) for i in range(3)}
    features = {i: f / np.linalg.norm(f, axis=1, keepdims=True) for i, f in features.items()}
    matchals = {} if solver == "spectral" else {"sync_iterations": 3}  # the spectral solver has no iterations
    config = prose.ProseConfig(n_samples=30, sync_solver=solver, ransac_iterations=50, verification="inliers", **matchals)
    est = prose.relative_poses(samples, features, 0, config)
    assert isinstance(est.diagnostics.sync, kind)
    assert est.diagnostics.sync.iterations == iterations
