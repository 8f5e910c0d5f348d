"""The spectral synchroniser: the top eigenvectors of W + I, against a dense decomposition and planted truth."""

import numpy as np
import pytest
import scipy.sparse as sp

from prose.config import ProseConfig
from prose.sync import SpectralSyncResult, SyncResult, default_rank, synchronise
from prose.sync._common import symmetrised


@pytest.fixture(scope="module")
def pp(planted_problems):
    return planted_problems


def _maps(res, n, pp):
    return {(i, j): res.correspondences(i, j) for i, j in pp.all_pairs(n)}


def test_projector_is_the_dense_decompositions(pp):
    S, off, _ = pp.planted(instances=6, universe=50, visible=40, wrong=0.2, seed=1)
    n = int(off[-1])
    M = symmetrised(S).toarray().astype(np.float64) + np.eye(n)
    eigenvalues, vectors = np.linalg.eigh(M)
    d = 50
    assert eigenvalues[-d] - eigenvalues[-d - 1] > 1e-2  # a gap, so the subspace is well defined
    res = synchronise(S, off, solver="spectral", rank=d, rng=np.random.default_rng(0))
    assert isinstance(res, SpectralSyncResult) and isinstance(res, SyncResult)
    top = vectors[:, -d:]
    np.testing.assert_allclose(res.U.astype(np.float64) @ res.U.T, top @ top.T, atol=2e-4)
    np.testing.assert_allclose(res.eigenvalues, eigenvalues[-d:], rtol=1e-4)
    assert res.rank == d and res.primal_residual < 1e-5


def test_recovers_consistent_matches_and_raises_precision(pp):
    S, off, latent = pp.planted(wrong=0.0)
    n = len(off) - 1
    res = synchronise(S, off, solver="spectral", rank=60, rng=np.random.default_rng(0))  # the universe's size
    assert pp.precision(_maps(res, n, pp), latent) > 0.66  # 2/3 of the rows have a partner: the ceiling
    assert pp.recall(_maps(res, n, pp), latent) > 0.99

    S, off, latent = pp.planted(wrong=0.3)
    res = synchronise(S, off, solver="spectral", rank=60, rng=np.random.default_rng(0))
    p_coarse, p_refined = pp.precision(pp.coarse_maps(S, off), latent), pp.precision(_maps(res, n, pp), latent)
    assert p_coarse < 0.5 and p_refined > 0.6


def test_blocks_deterministic_and_symmetric(pp):
    S, off, _ = pp.planted(instances=4, seed=3)
    a = synchronise(S, off, solver="spectral", rank=30, rng=np.random.default_rng(5))
    b = synchronise(S, off, solver="spectral", rank=30, rng=np.random.default_rng(5))
    np.testing.assert_array_equal(a.U, b.U)
    np.testing.assert_array_equal(a.block(0, 1), a.block(1, 0).T)
    np.testing.assert_array_equal(a.block(2, 2), np.eye(40, dtype=np.float32))
    assert a.block(0, 1).min() >= 0 and a.block(0, 1).max() <= 1
    c = a.correspondences(0, 1)
    np.testing.assert_array_equal(c.target, np.argmax(a.block(0, 1), axis=1)[c.source])


def test_small_problem_takes_the_dense_decomposition():
    S = sp.csr_matrix(np.array([[0, 0, 1, 0], [0, 0, 0, 1], [1, 0, 0, 0], [0, 1, 0, 0]], np.float32))
    res = synchronise(S, np.array([0, 2, 4]), solver="spectral", rank=4, rng=np.random.default_rng(0))
    assert res.rank == 4
    np.testing.assert_allclose(res.U @ res.U.T, np.eye(4), atol=1e-6)  # all eigenvectors: the identity


def test_default_rank_and_config():
    assert default_rank(np.array([400, 380, 400]), "spectral") == 200
    assert default_rank(np.array([1, 1]), "spectral") == 1
    assert ProseConfig(sync_solver="spectral").sync_solver == "spectral"
    with pytest.raises(ValueError, match="sync_solver"):
        ProseConfig(sync_solver="eigen")
    # a MatchALS setting with the spectral solver would do nothing: refused, not ignored
    with pytest.raises(ValueError, match=r"ProseConfig.sync_iterations is a setting of MatchALS .*got sync_iterations=8 \(leave it at 40\)"):
        ProseConfig(sync_iterations=8)
    with pytest.raises(ValueError, match=r"ProseConfig.lambda_ is a setting of MatchALS"):
        ProseConfig(lambda_=10.0)
    assert ProseConfig(sync_solver="sparse", sync_iterations=8).sync_iterations == 8
    assert ProseConfig.paper(sync_iterations=8).sync_iterations == 8


def test_no_convergence_is_a_clear_error(pp, monkeypatch):
    import scipy.sparse.linalg as sla

    def fail(*args, **kwargs):
        raise sla.ArpackNoConvergence("no convergence", np.zeros(3), np.zeros((10, 3)))

    monkeypatch.setattr(sla, "eigsh", fail)
    S, off, _ = pp.planted(instances=4, seed=3)
    with pytest.raises(RuntimeError, match=r"ARPACK found 3 of the top 30 eigenvectors of the 160 x 160 match matrix"):
        synchronise(S, off, solver="spectral", rank=30, rng=np.random.default_rng(0))
