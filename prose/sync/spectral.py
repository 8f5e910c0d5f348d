"""The spectral synchroniser: the top eigenvectors of the match matrix (MatchEIG-type).

Pachauri, Kondor and Singh (NeurIPS 2013) and MatchEIG (Maset, Arrigoni and Fusiello, ICCVW
2017) synchronise partial permutations in closed form: a cycle-consistent V x V match matrix
of a universe of d points is Q Q^T with Q (V, d) the 0/1 assignment of points to the universe,
so its column space is spanned by its top d eigenvectors. Here, with W = (S + S^T) / 2 and
M = W + I (the diagonal blocks the identity),

    M U = U diag(lambda),  U (V, d) orthonormal, the d largest eigenvalues (ARPACK, Lanczos)
    C*  = U U^T clipped to [0, 1],  C*_ij = U_i U_j^T (U_i: the rows of instance i)

and the read-out Pi_ij is the row argmax of C*_ij. One Lanczos run on the sparse M costs
O(nnz(W) ncv + V ncv^2) per restart (ncv = 2 d + 1 Lanczos vectors); nothing is V x V.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla
from threadpoolctl import threadpool_limits

from ._common import SolveOutcome, symmetrised


@dataclass(frozen=True)
class SpectralSyncResult(SolveOutcome):
    """Synchronised correspondences C* = U U^T from the top eigenvectors of M = W + I.

    Attributes
    ----------
    U : (V, d) float32
        Orthonormal top-d eigenvectors of M.
    eigenvalues : (d,) float32
        Their eigenvalues, ascending.
    offsets : (N + 1,) int64
        Block offsets.
    rank : int
        d, the number of eigenvectors.
    iterations : int
        1 (one Lanczos run).
    converged : bool
        True (ARPACK raises when it does not converge).
    primal_residual : float
        ||M U - U diag(lambda)||_F / V, the eigenvectors' residual.
    dual_residual : float
        0 (no dual problem).
    """

    U: np.ndarray
    eigenvalues: np.ndarray
    offsets: np.ndarray
    rank: int

    def block(self, i: int, j: int) -> np.ndarray:
        """Block C*_ij = U_i U_j^T clipped to [0, 1], (V_i, V_j) float32; the identity for ``i == j``."""
        if i == j:
            return self.identity(i)
        if i > j:  # the product of the lower-numbered block first, so that C*_ji = C*_ij^T bit for bit
            return self.block(j, i).T.copy()
        rows_i = self.U[self.offsets[i]:self.offsets[i + 1]]
        with threadpool_limits(limits=1, user_api="blas"):
            return np.clip(rows_i @ self.U[self.offsets[j]:self.offsets[j + 1]].T, 0.0, 1.0)


def synchronise_spectral(S: sp.spmatrix, offsets: np.ndarray, *, rank: int, rng: np.random.Generator) -> SpectralSyncResult:
    """The top-``rank`` eigenvectors of M = (S + S^T) / 2 + I (see the module docstring).

    Parameters
    ----------
    S : scipy.sparse matrix, (V, V)
        Pairwise similarities (:func:`prose.matching.sparse_similarity`).
    offsets : (N + 1,) int64
        Block offsets of the N instances.
    rank : int
        d, the eigenvectors kept (at most V; from d = V - 1 on, beyond ARPACK, by a dense
        decomposition).
    rng : numpy.random.Generator
        Draws Lanczos's start vector.

    Returns
    -------
    SpectralSyncResult

    Raises
    ------
    RuntimeError
        When ARPACK does not converge (not seen on any problem here).
    """
    offsets = np.asarray(offsets, dtype=np.int64)
    n = int(offsets[-1])
    M = (symmetrised(S) + sp.identity(n, dtype=np.float32, format="csr")).tocsr()
    start = rng.random(n, dtype=np.float32)
    with threadpool_limits(limits=1, user_api="blas"):
        if rank >= n - 1:
            eigenvalues, vectors = np.linalg.eigh(M.toarray())
            eigenvalues, vectors = eigenvalues[-rank:], vectors[:, -rank:]
        else:
            try:
                eigenvalues, vectors = sla.eigsh(M, k=rank, which="LA", v0=start)
            except sla.ArpackNoConvergence as err:
                raise RuntimeError(
                    f"spectral sync: ARPACK found {len(err.eigenvalues)} of the top {rank} eigenvectors of the "
                    f"{n} x {n} match matrix; take a smaller sync_rank or sync_solver='sparse'") from err
        residual = float(np.linalg.norm(M @ vectors - vectors * eigenvalues)) / n
    order = np.argsort(eigenvalues, kind="stable")
    return SpectralSyncResult(
        U=np.ascontiguousarray(vectors[:, order], dtype=np.float32),
        eigenvalues=eigenvalues[order],
        offsets=offsets,
        rank=int(vectors.shape[1]),
        iterations=1,
        converged=True,
        primal_residual=residual,
        dual_residual=0.0,
    )
