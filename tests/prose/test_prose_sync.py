"""The dense synchroniser (exact MatchALS), the fidelity reference of the sparse one; both on planted problems."""

import numpy as np
import pytest
import scipy.sparse as sp

from prose.matching import block_offsets
from prose.sync import default_rank, synchronise, synchronise_dense


@pytest.fixture(scope="module")
def pp(planted_problems):
    return planted_problems


def test_matches_the_dense_matchals_transcription(pp):
    rng = np.random.default_rng(0)
    sizes = [30, 25, 30, 20]
    off = block_offsets(sizes)
    n = int(off[-1])
    S = np.zeros((n, n), np.float32)
    for i, j in pp.all_pairs(4):
        for a in range(sizes[i]):
            S[off[i] + a, off[j] + rng.integers(sizes[j])] = rng.random()
    k = default_rank(np.array(sizes), "dense")
    assert k == 105  # min(V, 4 x 30)
    A0 = np.random.default_rng(1).random((n, k), dtype=np.float32)
    ref = pp.matchals_dense(S, sizes, l1=0.2, nuc=50.0, iters=40, tol=5e-4, A=A0.astype(np.float64))
    # small chunks: one instance block at a time
    res = synchronise_dense(
        sp.csr_matrix(S), off, alpha=0.2, lambda_=50.0, max_iterations=40, tol=5e-4, mu=64.0, rank=k,
        rng=np.random.default_rng(1), chunk_bytes=4 * n * 30,
    )
    ours = 0.5 * (res.A @ res.B.T + res.B @ res.A.T)
    np.testing.assert_allclose(ours, ref, atol=1e-4)
    assert res.A.dtype == np.float32 and res.iterations == 40


@pytest.mark.parametrize("solver", ["dense", "sparse"])
def test_sync_raises_precision_and_is_cycle_consistent(pp, solver):
    S, off, latent = pp.planted(wrong=0.3)
    n = len(off) - 1
    coarse = pp.coarse_maps(S, off)
    res = synchronise(S, off, solver=solver, rng=np.random.default_rng(0))
    refined = {(i, j): res.correspondences(i, j) for i, j in pp.all_pairs(n)}
    p_coarse, p_refined = pp.precision(coarse, latent), pp.precision(refined, latent)
    # a third of the points have no partner in a given instance, so 2/3 is the ceiling for row-wise maxima
    assert p_coarse < 0.5 and p_refined > 0.64
    confident = {key: pp.strong(c) for key, c in refined.items()}
    assert pp.precision(confident, latent) > 0.98 and pp.recall(confident, latent) > 0.9
    assert pp.cycle_consistency(confident, n) > 0.99 > 0.3 > pp.cycle_consistency(coarse, n)


def test_alpha_makes_the_output_a_sparse_partial_permutation(pp):
    """Paper: alpha = 0 makes the refinement ineffective; the l1 term is what makes C* sparse."""
    S, off, latent = pp.planted(wrong=0.3)
    n = len(off) - 1
    true_row_mass = 1 + (n - 1) * 40 / 60  # identity + expected partners in the other instances
    mass, spread = {}, {}
    for alpha in (0.0, 0.2):
        res = synchronise(S, off, solver="dense", alpha=alpha, rng=np.random.default_rng(0))
        C = np.block([[res.block(i, j) for j in range(n)] for i in range(n)])
        mass[alpha] = C.sum(axis=1).mean()
        spread[alpha] = int(np.count_nonzero((C > 0.1) & (C < 0.5)))
    assert abs(mass[0.2] - true_row_mass) < 0.5 * abs(mass[0.0] - true_row_mass)
    assert spread[0.2] < 0.5 * spread[0.0]


def test_sync_is_deterministic_by_seed_and_symmetric(pp):
    S, off, _ = pp.planted(instances=4, seed=3)
    a = synchronise(S, off, solver="dense", rng=np.random.default_rng(5), max_iterations=10)
    b = synchronise(S, off, solver="dense", rng=np.random.default_rng(5), max_iterations=10)
    np.testing.assert_array_equal(a.A, b.A)
    np.testing.assert_array_equal(a.B, b.B)
    np.testing.assert_array_equal(a.block(0, 1), a.block(1, 0).T)
    np.testing.assert_array_equal(a.block(2, 2), np.eye(40, dtype=np.float32))
    assert a.block(0, 1).min() >= 0 and a.block(0, 1).max() <= 1
