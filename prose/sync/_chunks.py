"""The sparse synchroniser's steps on its V x k factors, in fixed row chunks run on any number of threads.

Each step of an iteration is a map over rows (the sparse products, the triangular solves) or a
sum over rows (the Gram matrices F^T F). Here those rows are cut into chunks fixed by V alone
(:func:`row_chunks`), each chunk is done by one-threaded BLAS or a compiled kernel that releases
the GIL, and the sums are added up chunk after chunk in order. The result is therefore the same
bits whether one thread does every chunk or several share them. BLAS's own threads would split
the products by thread count instead, and OpenBLAS's bits change with that split
(docs/reproducibility.md), so BLAS stays pinned to one thread.
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from typing import Callable

import numpy as np

from ._common import ridge_factor
from ._fortran import upper_triangular_solve

#: Most rows in a chunk. The chunk count is even (two cores share it evenly) and grows with V,
#: so V = 4000 is 4 chunks of 1000 rows and V = 12,000 is 12 chunks.
CHUNK_ROWS = 1024


def row_chunks(n_rows: int) -> tuple[tuple[int, int], ...]:
    """The fixed row ranges of V = ``n_rows`` rows: 2 ceil(V / (2 CHUNK_ROWS)) near-equal [lo, hi), none empty."""
    if n_rows < 1:
        raise ValueError(f"n_rows must be >= 1; got {n_rows}")
    count = min(n_rows, 2 * -(-n_rows // (2 * CHUNK_ROWS)))
    bounds = np.linspace(0, n_rows, count + 1).round().astype(int)
    return tuple((int(lo), int(hi)) for lo, hi in zip(bounds[:-1], bounds[1:]))


class RowChunks:
    """The chunks of V rows and the threads that run them (a context manager: the pool is closed on exit).

    Parameters
    ----------
    n_rows : int
        V.
    threads : int
        Threads sharing the chunks (>= 1); the results do not depend on it.
    """

    def __init__(self, n_rows: int, threads: int):
        if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1:
            raise ValueError(f"threads must be an integer >= 1; got {threads!r}")
        self.chunks = row_chunks(n_rows)
        workers = min(int(threads), len(self.chunks))
        self._pool = ThreadPoolExecutor(max_workers=workers) if workers > 1 else None

    def __enter__(self) -> "RowChunks":
        return self

    def __exit__(self, *exc) -> None:
        if self._pool is not None:
            self._pool.shutdown()

    def map(self, step: Callable[[int, int], object]) -> list:
        """``[step(lo, hi) for (lo, hi) in chunks]``, the chunks shared by the threads, results in chunk order."""
        if self._pool is None:
            return [step(lo, hi) for lo, hi in self.chunks]
        return list(self._pool.map(lambda chunk: step(*chunk), self.chunks))

    def gram(self, factor: np.ndarray) -> np.ndarray:
        """F^T F of a (V, k) float32 factor, (k, k) float32: the chunks' Gram matrices added in chunk order."""
        parts = self.map(lambda lo, hi: factor[lo:hi].T @ factor[lo:hi])
        total = parts[0]
        for part in parts[1:]:
            total += part
        return total

    def ridge_solve(self, rhs: np.ndarray, gram: np.ndarray, ridge: float,
                    fill: Callable[[int, int], object] | None = None) -> np.ndarray:
        """rhs (G + ridge I)^-1 in place, chunk by chunk: with the Cholesky factor U^T U = G + ridge I
        (:func:`prose.sync._common.ridge_factor`), two triangular solves per chunk, no k x k inverse.

        The factor is one serial k^3 / 3 step; with ``fill``, the chunks of the right-hand side are
        written meanwhile by the other threads, so the factor costs no idle thread. The result is
        the same bits either way.

        Parameters
        ----------
        rhs : (V, k) float32, C-contiguous
            Overwritten with the result.
        gram : (k, k) float32
        ridge : float
            > 0.
        fill : callable (lo, hi), optional
            Writes rows lo:hi of ``rhs`` (run for every chunk before the solves, beside the factor);
            without it ``rhs`` holds the right-hand side already.

        Returns
        -------
        (V, k) float32
            ``rhs`` itself.
        """
        if rhs.dtype != np.float32 or not rhs.flags.c_contiguous:
            raise ValueError("rhs must be a C-contiguous float32 array")
        parallel = fill is not None and self._pool is not None
        factored = self._pool.submit(ridge_factor, gram, ridge) if parallel else None  # queued before the fills
        if fill is not None:
            self.map(fill)
        upper = np.asfortranarray(factored.result() if factored else ridge_factor(gram, ridge))

        def solve(lo: int, hi: int) -> None:
            # rows lo:hi of rhs, transposed: a Fortran-ordered (k, hi - lo) matrix solved in place
            # from the left, U^T U X = B
            upper_triangular_solve(upper, rhs[lo:hi], transposed=True)
            upper_triangular_solve(upper, rhs[lo:hi], transposed=False)

        self.map(solve)
        return rhs
