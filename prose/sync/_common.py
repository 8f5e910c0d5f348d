"""Steps shared by the dense and the sparse synchroniser."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.linalg import lapack

from ._fortran import upper_cholesky
from ..matching import Correspondences, row_argmax


@dataclass(frozen=True)
class SolveOutcome:
    """What every synchroniser's result holds beside its C*: the solve's state, and the read-out
    over the result's own ``block(i, j)`` (C*_ij) and ``offsets`` ((N + 1,) block offsets).

    Attributes
    ----------
    iterations : int
        Iterations run (1 for a closed-form solve).
    converged : bool
        Whether the solve reached its tolerance.
    primal_residual, dual_residual : float
        The solve's last residuals (see each solver).
    """

    iterations: int
    converged: bool
    primal_residual: float
    dual_residual: float

    def identity(self, i: int) -> np.ndarray:
        """The diagonal block C*_ii = I, (V_i, V_i) float32."""
        return np.eye(int(self.offsets[i + 1] - self.offsets[i]), dtype=np.float32)

    def correspondences(self, i: int, j: int) -> Correspondences:
        """Refined map Pi_ij: row-wise maximum of C*_ij over its non-empty rows."""
        return row_argmax(self.block(i, j))


def symmetrised(S: sp.spmatrix) -> sp.csr_matrix:
    """MatchALS's data term W = (S + S^T) / 2 with a zero diagonal, (V, V) float32 CSR."""
    W = sp.csr_matrix(S, dtype=np.float32, copy=True)
    W.setdiag(0.0)
    W.eliminate_zeros()
    return ((W + W.T) * 0.5).tocsr().astype(np.float32)


def _ridge_cholesky(gram: np.ndarray, ridge: float) -> np.ndarray:
    """Upper Cholesky factor U of G + ridge I = U^T U, (k, k) float64, for a Gram matrix G = F^T F.

    G + ridge I is symmetric positive definite (ridge > 0); factorised in float64 (LAPACK potrf,
    with the GIL released: :func:`prose.sync._fortran.upper_cholesky`).
    """
    g = np.array(gram, dtype=np.float64, order="F", copy=True)  # never the caller's array
    g[np.diag_indices_from(g)] += ridge
    info = upper_cholesky(g)
    if info != 0:
        raise np.linalg.LinAlgError(f"ridge Gram matrix is not positive definite (LAPACK info {info})")
    return g


def ridge_inverse(gram: np.ndarray, ridge: float) -> np.ndarray:
    """(G + ridge I)^-1 as float32 for a Gram matrix G = F^T F, (k, k), by Cholesky in float64.

    LAPACK's potrf + potri take a third of the flops of an LU inverse.
    """
    inverse, info = lapack.dpotri(_ridge_cholesky(gram, ridge), lower=False)
    if info != 0:
        raise np.linalg.LinAlgError(f"ridge Gram matrix is not positive definite (LAPACK info {info})")
    upper = np.triu(inverse)
    return (upper + np.triu(upper, 1).T).astype(np.float32)


def ridge_factor(gram: np.ndarray, ridge: float) -> np.ndarray:
    """The upper Cholesky factor U of G + ridge I, (k, k) float32 (factorised in float64, then rounded).

    Parameters
    ----------
    gram : (k, k) float32
        A Gram matrix G = F^T F.
    ridge : float
        > 0.

    Returns
    -------
    (k, k) float32
    """
    return _ridge_cholesky(gram, ridge).astype(np.float32)


def adapt_penalty(mu: float, primal_residual: float, dual_residual: float) -> float:
    """MatchALS's penalty rule: double mu when r_p > 10 r_d, halve it when r_d > 10 r_p."""
    if primal_residual > 10 * dual_residual:
        return 2.0 * mu
    if dual_residual > 10 * primal_residual:
        return mu / 2.0
    return mu
