"""The dense synchroniser: MatchALS exactly, the fidelity reference of :mod:`prose.sync`.

Solves the PROSE problem (paper Eq. 4)

    min_C  -<S, C> + alpha ||C||_1 + lambda ||C||_*   s.t.  0 <= C <= 1,  C = C^T,
                                                       C_ii = I (diagonal blocks)

with the alternating-least-squares ADMM of MatchALS (Zhou, Zhu, Daniilidis, ICCV 2015;
``mmatch_CVX_ALS.m`` of zju-3dv/multiway). Note the naming: the MatchALS code calls the
nuclear weight ``alpha`` and the l1 weight ``beta``; here, as in the PROSE paper,
``alpha`` is the l1 weight (0.2) and ``lambda_`` the nuclear weight (50).

The iteration, with W = (S + S^T) / 2, X = Z = W, Y = 0, mu = 64, A ~ U[0, 1]^{V x k}:

    Xt = Z - (Y - W + alpha) / mu
    B  = Xt^T A (A^T A + lambda/mu I)^-1
    A  = Xt B (B^T B + lambda/mu I)^-1
    X  = A B^T
    Z  = proj(X + Y / mu)       zero diagonal blocks, diag(Z) = 1, clip to [0, 1]
    Y  = Y + mu (X - Z)
    r_p = ||X - Z||_F / V,  r_d = mu ||X - X_prev||_F / V;  stop when both < tol
    mu = 2 mu if r_p > 10 r_d;  mu = mu / 2 if r_d > 10 r_p

Output C* = (X + X^T) / 2 (clipped to [0, 1] when read out).

Memory. The equations are followed exactly, but only one dense V x V float32 matrix is
kept: the ADMM state ``U = X + Y_prev / mu_prev`` before projection. Because
Z = proj(U) and Y = mu_prev (U - proj(U)) both follow from it element-wise, Z, Y and
Xt are rebuilt row block by row block when needed, and X lives as its factors A B^T
(V x k each). ``r_p`` and ``r_d`` are summed (in float64) over the same row blocks of
X = A B^T that update the state, with X0 rebuilt from the previous factors.
Per iteration this costs four V x V x k matrix products (MatchALS's three plus X0) and
two k x k Gram matrices and inverses for the ridge solves; memory is 4 V^2 bytes + O(V k)
+ one row block of temporaries.
At 59 instances x 400 points (V = 23,600) the state is 2.2 GB.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ._common import SolveOutcome, adapt_penalty, ridge_inverse, symmetrised


@dataclass(frozen=True)
class DenseSyncResult(SolveOutcome):
    """Synchronised correspondences C* = (A B^T + B A^T) / 2 in factored form.

    Attributes
    ----------
    A, B : (V, k) float32
        Final factors, X = A B^T.
    offsets : (N + 1,) int64
        Block offsets (rows of instance i: ``offsets[i]:offsets[i + 1]``).
    iterations : int
        Iterations run.
    converged : bool
        Whether both residuals fell below the tolerance.
    primal_residual, dual_residual : float
        r_p and r_d of the last iteration.
    """

    A: np.ndarray
    B: np.ndarray
    offsets: np.ndarray

    def block(self, i: int, j: int) -> np.ndarray:
        """Block C*_ij of the symmetrised output, clipped to [0, 1].

        Returns
        -------
        (V_i, V_j) float32
            The identity for ``i == j``.
        """
        si = slice(self.offsets[i], self.offsets[i + 1])
        sj = slice(self.offsets[j], self.offsets[j + 1])
        if i == j:
            return self.identity(i)
        if i > j:  # the transpose of block (j, i) bit for bit (BLAS rounds the two products differently)
            return np.ascontiguousarray(self.block(j, i).T)
        c = 0.5 * (self.A[si] @ self.B[sj].T + self.B[si] @ self.A[sj].T)
        return np.clip(c, 0.0, 1.0)


def _row_chunks(offsets: np.ndarray, max_rows: int) -> list[tuple[int, int, list[int]]]:
    """Split rows into runs of whole instance blocks of at most ``max_rows`` rows (at least one block)."""
    chunks, start, blocks = [], 0, []
    for b in range(len(offsets) - 1):
        if blocks and offsets[b + 1] - start > max_rows:
            chunks.append((int(start), int(offsets[b]), blocks))
            start, blocks = offsets[b], []
        blocks.append(b)
    chunks.append((int(start), int(offsets[-1]), blocks))
    return chunks


def _project(u: np.ndarray, r0: int, blocks: list[int], offsets: np.ndarray) -> np.ndarray:
    """proj of rows ``r0:`` of U: zero the diagonal blocks, set diag to 1, clip to [0, 1]."""
    z = np.clip(u, 0.0, 1.0)
    for b in blocks:
        lo, hi = offsets[b], offsets[b + 1]
        z[lo - r0 : hi - r0, lo:hi] = 0.0
    rows = np.arange(z.shape[0])
    z[rows, rows + r0] = 1.0
    return z


def synchronise_dense(
    S: sp.spmatrix,
    offsets: np.ndarray,
    *,
    alpha: float,
    lambda_: float,
    max_iterations: int,
    tol: float,
    mu: float,
    rank: int,
    chunk_bytes: int = 64 * 2**20,
    rng: np.random.Generator,
) -> DenseSyncResult:
    """Run the MatchALS-style ADMM on the sparse similarity matrix S.

    Parameters
    ----------
    S, offsets, alpha, lambda_, max_iterations, tol, mu
        As :func:`prose.sync.synchronise`.
    rank : int
        Factor rank k (capped at V).
    chunk_bytes : int, optional
        Size of the row blocks of temporaries (whole instance blocks, at least one).
    rng : numpy.random.Generator
        Draws the initial factor A ~ U[0, 1].

    Returns
    -------
    DenseSyncResult
    """
    offsets = np.asarray(offsets, dtype=np.int64)
    n = int(offsets[-1])
    k = int(min(n, rank))
    W = symmetrised(S)

    chunks = _row_chunks(offsets, max(1, chunk_bytes // (4 * max(n, 1))))
    state = W.toarray()  # U = X + Y_prev / mu_prev; initially X = Z = W, Y = 0
    projected, mu_y = False, 0.0
    A = rng.random((n, k), dtype=np.float32)
    mu = float(mu)
    r_p = r_d = float("inf")
    converged = False
    iteration = 0

    def xt_rows(r0, r1, blocks):
        """Rows r0:r1 of Xt = Z - (Y - W + alpha) / mu."""
        u = state[r0:r1]
        w_minus_alpha = W[r0:r1].toarray() - np.float32(alpha)
        if not projected:  # first iteration: Z = W = U, Y = 0
            return u + w_minus_alpha / np.float32(mu)
        z = _project(u, r0, blocks, offsets)
        ratio = np.float32(mu_y / mu)
        return z * (1 + ratio) - ratio * u + w_minus_alpha / np.float32(mu)

    gram_A = A.T @ A
    for iteration in range(1, max_iterations + 1):
        ridge = lambda_ / mu
        xta = np.zeros((n, k), dtype=np.float32)
        for r0, r1, blocks in chunks:
            xta += xt_rows(r0, r1, blocks).T @ A[r0:r1]
        B_new = xta @ ridge_inverse(gram_A, ridge)
        del xta
        h_inv = ridge_inverse(B_new.T @ B_new, ridge)
        A_new = np.empty_like(A)
        for r0, r1, blocks in chunks:
            A_new[r0:r1] = (xt_rows(r0, r1, blocks) @ B_new) @ h_inv
        gram_A = A_new.T @ A_new

        # Z = proj(X + Y / mu), Y = Y + mu (X - Z): store U = X + Y / mu. The residuals
        # ||X - Z|| and ||X - X0|| are summed from the same row blocks of X = A B^T.
        primal_sq = dual_sq = 0.0
        ratio = np.float32(mu_y / mu)
        for r0, r1, blocks in chunks:
            x = A_new[r0:r1] @ B_new.T
            x_old = A[r0:r1] @ B.T if projected else W[r0:r1].toarray()
            dual_sq += float(np.sum(np.square(x - x_old), dtype=np.float64))
            u = state[r0:r1]
            u_new = x + ratio * (u - _project(u, r0, blocks, offsets)) if projected else x
            primal_sq += float(np.sum(np.square(x - _project(u_new, r0, blocks, offsets)), dtype=np.float64))
            state[r0:r1] = u_new
        A, B = A_new, B_new
        projected, mu_y = True, mu

        r_p = np.sqrt(primal_sq) / n
        r_d = mu * np.sqrt(dual_sq) / n
        if r_p < tol and r_d < tol:
            converged = True
            break
        mu = adapt_penalty(mu, r_p, r_d)

    return DenseSyncResult(
        A=A,
        B=B,
        offsets=offsets,
        iterations=iteration,
        converged=converged,
        primal_residual=float(r_p),
        dual_residual=float(r_d),
    )
