"""MatchALS restricted to a candidate set: the scalable synchroniser.

The dense solver (:mod:`prose.sync.dense`) follows MatchALS exactly and keeps a V x V
state, so one iteration costs O(V^2 k). Here the ADMM variables Z and Y, and the data W,
live on a candidate set Omega (:func:`prose.sync.candidates.candidate_pattern`: the
diagonal, the coarse matches, their two-hop cycle votes, symmetric); outside Omega,
Z = Y = W = 0 (C* is taken to vanish there, and no multiplier is kept). The MatchALS iteration then
reads, with Q = Z - (Y - W) / mu on Omega (0 outside) and 1 the all-ones vector,

    Xt     = Q - (alpha / mu) 1 1^T                      (sparse + rank one)
    B      = (Q^T A - (alpha / mu) 1 (1^T A)) (A^T A + lambda/mu I)^-1
    A      = (Q B   - (alpha / mu) 1 (1^T B)) (B^T B + lambda/mu I)^-1
    X_Omega = rows of A . rows of B on Omega             (sampled dense-dense product)
    Z      = proj(X + Y / mu) on Omega                   (diagonal blocks: I; else clip to [0, 1])
    Y      = Y + mu (X - Z) on Omega
    r_p = ||X - Z||_Omega / V,  r_d = mu ||X - X_prev||_Omega / V;  mu adapted as MatchALS

and C* = (X + X^T) / 2 on Omega, clipped to [0, 1]; 0 outside. Per iteration: two sparse
products and one sampled product over nnz(Omega) entries of length k (compiled kernels,
:mod:`prose.sync._kernels`), two V x k x k Gram matrices and two pairs of k x k triangular
solves with V x k right-hand sides (BLAS), no V x V state; each step in fixed row chunks that
any number of threads share with the same bits (:mod:`prose.sync._chunks`). Memory:
O(nnz(Omega) + V k).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from threadpoolctl import threadpool_limits

from . import _kernels
from ._chunks import RowChunks
from ._common import SolveOutcome, adapt_penalty, symmetrised
from .candidates import DIAGONAL, OTHER_BLOCK, OWN_BLOCK, candidate_pattern


@dataclass(frozen=True)
class SparseSyncResult(SolveOutcome):
    """Synchronised correspondences C* on the candidate set.

    Attributes
    ----------
    C : scipy.sparse.csr_matrix, (V, V) float32
        C* = (X + X^T) / 2 clipped to [0, 1] on the off-diagonal blocks of the candidate set
        (the diagonal blocks are the identity by construction and not stored).
    offsets : (N + 1,) int64
        Block offsets.
    rank : int
        Factor rank k used.
    candidates : int
        Size of the candidate set (entries, diagonal blocks included).
    iterations : int
    converged : bool
    primal_residual, dual_residual : float
        r_p and r_d of the last iteration (on the candidate set).
    """

    C: sp.csr_matrix
    offsets: np.ndarray
    rank: int
    candidates: int

    def block(self, i: int, j: int) -> np.ndarray:
        """Block C*_ij, (V_i, V_j) float32 in [0, 1]; the identity for ``i == j``, 0 off the candidates."""
        if i == j:
            return self.identity(i)
        return self.C[self.offsets[i]:self.offsets[i + 1], self.offsets[j]:self.offsets[j + 1]].toarray()


def synchronise_sparse(
    S: sp.spmatrix,
    offsets: np.ndarray,
    *,
    alpha: float,
    lambda_: float,
    max_iterations: int,
    tol: float,
    mu: float,
    rank: int,
    votes: int = 2,
    threads: int = 1,
    rng: np.random.Generator,
) -> SparseSyncResult:
    """MatchALS on the candidate set of S (see the module docstring).

    Parameters
    ----------
    S, offsets, alpha, lambda_, max_iterations, tol, mu
        As :func:`prose.sync.synchronise`.
    rank : int
        Factor rank k (capped at V).
    votes : int, optional
        Two-hop candidates per row and column block.
    threads : int, optional
        Threads that share the rows of every step (:mod:`prose.sync._chunks`); the result is the
        same bits at any count. BLAS runs on one thread inside each.
    rng : numpy.random.Generator
        Draws the initial factor A ~ U[0, 1].

    Returns
    -------
    SparseSyncResult
    """
    offsets = np.asarray(offsets, dtype=np.int64)
    n = int(offsets[-1])
    k = int(min(n, rank))
    W = symmetrised(S)
    with threadpool_limits(limits=1, user_api="blas"), RowChunks(n, threads) as chunks:
        return _solve(W, offsets, n, k, alpha, lambda_, max_iterations, tol, mu, votes, rng, chunks)


def _solve(W, offsets, n, k, alpha, lambda_, max_iterations, tol, mu, votes, rng, chunks):
    pattern = candidate_pattern(W, offsets, votes=votes)
    indices, transpose = pattern.indices, pattern.transpose
    bp = _kernels.block_pointers(pattern.indptr, indices, offsets)
    diagonal = pattern.kind == DIAGONAL
    own = pattern.kind == OWN_BLOCK
    w = pattern.gather(W)
    z, y, x_prev = w.copy(), np.zeros_like(w), w.copy()
    x, q, q_transposed = np.empty_like(w), np.empty_like(w), np.empty_like(w)
    A = rng.random((n, k), dtype=np.float32)
    # the ridge solves work in place: B lives in xta, A (after the first iteration) in xtb
    xta, xtb = np.empty((n, k), np.float32), np.empty((n, k), np.float32)
    mu = float(mu)
    r_p = r_d = float("inf")
    converged = False
    iteration = 0
    for iteration in range(1, max_iterations + 1):
        ridge = lambda_ / mu
        shift = np.float32(alpha / mu)
        _kernels.penalised_target(z, y, w, mu, transpose, q, q_transposed)
        correction = -shift * A.sum(axis=0, dtype=np.float32)
        B = chunks.ridge_solve(xta, chunks.gram(A), ridge, fill=lambda lo, hi: _kernels.spmm(
            bp, offsets, indices, q_transposed, A, correction, xta, lo, hi))
        correction = -shift * B.sum(axis=0, dtype=np.float32)
        A = chunks.ridge_solve(xtb, chunks.gram(B), ridge, fill=lambda lo, hi: _kernels.spmm(
            bp, offsets, indices, q, B, correction, xtb, lo, hi))
        chunks.map(lambda lo, hi: _kernels.sddmm(bp, offsets, indices, A, B, x, lo, hi))

        primal, dual = _kernels.project_and_update(x, x_prev, y, own, diagonal, mu, z)
        r_p = float(np.sqrt(primal)) / n
        r_d = mu * float(np.sqrt(dual)) / n
        x_prev, x = x, x_prev
        if r_p < tol and r_d < tol:
            converged = True
            break
        mu = adapt_penalty(mu, r_p, r_d)

    c = np.clip(0.5 * (x_prev + x_prev[transpose]), 0.0, 1.0)
    keep = pattern.kind == OTHER_BLOCK
    C = sp.csr_matrix((c[keep], (pattern.rows[keep], indices[keep])), shape=(n, n), dtype=np.float32)
    return SparseSyncResult(
        C=C,
        offsets=offsets,
        rank=k,
        candidates=pattern.nnz,
        iterations=iteration,
        converged=converged,
        primal_residual=float(r_p),
        dual_residual=float(r_d),
    )
