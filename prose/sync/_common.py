"""Steps shared by the dense and the sparse synchroniser."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.linalg import blas, lapack


def symmetrised(S: sp.spmatrix) -> sp.csr_matrix:
    """MatchALS's data term W = (S + S^T) / 2 with a zero diagonal, (V, V) float32 CSR."""
    W = sp.csr_matrix(S, dtype=np.float32, copy=True)
    W.setdiag(0.0)
    W.eliminate_zeros()
    return ((W + W.T) * 0.5).tocsr().astype(np.float32)


def _ridge_cholesky(gram: np.ndarray, ridge: float) -> np.ndarray:
    """Upper Cholesky factor U of G + ridge I = U^T U, (k, k) float64, for a Gram matrix G = F^T F.

    G + ridge I is symmetric positive definite (ridge > 0); factorised in float64 (LAPACK potrf).
    """
    g = gram.astype(np.float64)
    g[np.diag_indices_from(g)] += ridge
    factor, info = lapack.dpotrf(g, lower=False, overwrite_a=True)
    if info != 0:
        raise np.linalg.LinAlgError(f"ridge Gram matrix is not positive definite (LAPACK info {info})")
    return factor


def ridge_inverse(gram: np.ndarray, ridge: float) -> np.ndarray:
    """(G + ridge I)^-1 as float32 for a Gram matrix G = F^T F, (k, k), by Cholesky in float64.

    LAPACK's potrf + potri take a third of the flops of an LU inverse.
    """
    inverse, info = lapack.dpotri(_ridge_cholesky(gram, ridge), lower=False)
    if info != 0:
        raise np.linalg.LinAlgError(f"ridge Gram matrix is not positive definite (LAPACK info {info})")
    upper = np.triu(inverse)
    return (upper + np.triu(upper, 1).T).astype(np.float32)


def ridge_solve(rhs: np.ndarray, gram: np.ndarray, ridge: float) -> np.ndarray:
    """rhs (G + ridge I)^-1 in place, for a Gram matrix G = F^T F.

    Two float32 triangular solves (BLAS trsm) with the float64 Cholesky factor of
    G + ridge I rounded to float32: no k x k inverse is formed (potri and the V x k x k
    product cost more than the solves).

    Parameters
    ----------
    rhs : (V, k) float32, C-contiguous
        Overwritten with the result.
    gram : (k, k) float32
    ridge : float
        > 0.

    Returns
    -------
    (V, k) float32
        ``rhs`` itself.
    """
    if rhs.dtype != np.float32 or not rhs.flags.c_contiguous:
        raise ValueError("rhs must be a C-contiguous float32 array")
    upper = _ridge_cholesky(gram, ridge).astype(np.float32)
    # rhs^T is a Fortran-ordered (k, V) view: solve U^T U rhs^T = rhs^T from the left, in place
    blas.strsm(1.0, upper, rhs.T, side=0, lower=0, trans_a=1, overwrite_b=1)
    blas.strsm(1.0, upper, rhs.T, side=0, lower=0, trans_a=0, overwrite_b=1)
    return rhs


def adapt_penalty(mu: float, primal_residual: float, dual_residual: float) -> float:
    """MatchALS's penalty rule: double mu when r_p > 10 r_d, halve it when r_d > 10 r_p."""
    if primal_residual > 10 * dual_residual:
        return 2.0 * mu
    if dual_residual > 10 * primal_residual:
        return mu / 2.0
    return mu
