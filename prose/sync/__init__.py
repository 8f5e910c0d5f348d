"""Cycle-consistency synchronisation of correspondences across all instances, by one of three solvers:

- ``"spectral"`` (:mod:`prose.sync.spectral`): C* = U U^T from the top eigenvectors U of the
  match matrix (Pachauri et al. 2013; MatchEIG), one Lanczos run, no iteration state. The
  default of ``ProseConfig``.
- ``"sparse"`` (:mod:`prose.sync.sparse`): the PROSE problem (paper Eq. 4),

      min_C  -<S, C> + alpha ||C||_1 + lambda ||C||_*   s.t.  0 <= C <= 1,  C = C^T,  C_ii = I,

  solved with MatchALS's alternating-least-squares ADMM with Z, Y, W restricted to a candidate set
  of C (:mod:`prose.sync.candidates`), O(nnz k + V k^2) per iteration and no V x V state. The
  paper's method (``ProseConfig.paper()``).
- ``"dense"`` (:mod:`prose.sync.dense`): MatchALS exactly, V x V state, O(V^2 k) per
  iteration — the fidelity reference of the sparse one.

All return an object with the :class:`SyncResult` interface.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
import scipy.sparse as sp

from ..matching import Correspondences
from .dense import DenseSyncResult, synchronise_dense
from .sparse import SparseSyncResult, synchronise_sparse
from .spectral import SpectralSyncResult, synchronise_spectral

#: Solver name -> default rank as a multiple of the largest instance. MatchALS's default is
#: 4 x. The sparse solver matched dense MatchALS's row-argmax precision and recall within 0.02
#: on every planted problem tried at 3 x; at 2 x it lost up to 0.04 recall on the hardest
#: ones (few instances, 60-80 % wrong coarse matches) at half the cost per iteration
#: (README, "Synchronisation"; ``sync_rank`` overrides). The spectral solver keeps W / 2
#: eigenvectors, chosen on tuning frames (docs/sync.md, "The spectral synchroniser"): as many right
#: anchor matches as 40 MatchALS iterations, with more of them new against Pi^0 than at W or more.
RANK_PER_POINT = {"dense": 4, "sparse": 3, "spectral": 0.5}
SOLVERS = tuple(RANK_PER_POINT)


@runtime_checkable
class SyncResult(Protocol):
    """What a synchroniser returns: C* by blocks, its row-argmax maps and the solve's state."""

    iterations: int
    converged: bool
    primal_residual: float
    dual_residual: float

    def block(self, i: int, j: int) -> np.ndarray:
        """C*_ij = symmetrised output clipped to [0, 1], (V_i, V_j) float32 (identity for i == j)."""

    def correspondences(self, i: int, j: int) -> Correspondences:
        """Row-wise maximum of :meth:`block` over its non-empty rows."""


def default_rank(sizes: np.ndarray, solver: str) -> int:
    """The solver's default rank: :data:`RANK_PER_POINT` x the largest instance (at least 1), capped at V.

    Partial views share only part of the object, so the latent universe is larger than one
    instance's W samples; a rank of W alone cannot represent it.
    """
    _check_solver(solver)
    return int(min(int(np.sum(sizes)), max(1, int(RANK_PER_POINT[solver] * int(np.max(sizes))))))


def _check_solver(solver: str) -> None:
    if solver not in RANK_PER_POINT:
        raise ValueError(f"solver must be one of {sorted(RANK_PER_POINT)}; got {solver!r}")


def synchronise(
    S: sp.spmatrix,
    offsets: np.ndarray,
    *,
    solver: str = "sparse",
    alpha: float = 0.2,
    lambda_: float = 50.0,
    max_iterations: int = 40,
    tol: float = 5e-4,
    mu: float = 64.0,
    rank: int | None = None,
    threads: int = 1,
    rng: np.random.Generator,
) -> SyncResult:
    """Synchronise the coarse similarities S with the chosen solver.

    Parameters
    ----------
    S : scipy.sparse matrix, (V, V)
        Pairwise similarities in [0, 1] with empty diagonal blocks
        (:func:`prose.matching.sparse_similarity`).
    offsets : (N + 1,) int64
        Block offsets of the N instances.
    solver : {"spectral", "sparse", "dense"}, optional
        See the module docstring. The spectral solver uses ``rank`` and ``rng`` only.
    alpha : float, optional
        l1 (sparsity) weight, the paper's alpha (MatchALS's ``beta``).
    lambda_ : float, optional
        Nuclear-norm (low-rank) weight, the paper's lambda (MatchALS's ``alpha``).
    max_iterations : int, optional
        Iteration cap.
    tol : float, optional
        Tolerance on both residuals.
    mu : float, optional
        Initial ADMM penalty.
    rank : int, optional
        Factor rank k, or the spectral solver's eigenvectors; default :func:`default_rank` for
        the solver (capped at V).
    threads : int, optional
        Threads of the sparse solver (the same bits at any count: :mod:`prose.sync._chunks`);
        the dense reference and the spectral solver run on one.
    rng : numpy.random.Generator
        Draws the initial factor (MatchALS) or the Lanczos start vector (spectral).

    Returns
    -------
    SpectralSyncResult, SparseSyncResult or DenseSyncResult
        All follow the :class:`SyncResult` protocol.
    """
    _check_solver(solver)
    offsets = np.asarray(offsets, dtype=np.int64)
    if offsets.ndim != 1 or offsets.size < 2 or offsets[0] != 0 or np.any(np.diff(offsets) < 0):
        raise ValueError(f"offsets must be non-decreasing block offsets starting at 0, shape (N + 1,); got {offsets.tolist()}")
    n = int(offsets[-1])
    if S.ndim != 2 or S.shape != (n, n):
        raise ValueError(f"S must have shape (V, V) = ({n}, {n}) to match offsets; got {S.shape}")
    if rank is not None and (not isinstance(rank, (int, np.integer)) or rank < 1):
        raise ValueError(f"rank must be an integer >= 1 or None; got {rank!r}")
    k = rank if rank is not None else default_rank(np.diff(offsets), solver)
    if solver == "spectral":
        return synchronise_spectral(S, offsets, rank=k, rng=rng)
    options = dict(alpha=alpha, lambda_=lambda_, max_iterations=max_iterations, tol=tol, mu=mu, rank=k, rng=rng)
    if solver == "dense":
        return synchronise_dense(S, offsets, **options)
    return synchronise_sparse(S, offsets, threads=threads, **options)


__all__ = [
    "DenseSyncResult",
    "RANK_PER_POINT",
    "SOLVERS",
    "SparseSyncResult",
    "SpectralSyncResult",
    "SyncResult",
    "default_rank",
    "synchronise",
    "synchronise_dense",
    "synchronise_sparse",
    "synchronise_spectral",
]
