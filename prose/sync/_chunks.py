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

import ctypes
import functools
from concurrent.futures import ThreadPoolExecutor
from typing import Callable

import numpy as np
from scipy.linalg import cython_blas

from ._common import ridge_factor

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

    def ridge_solve(self, rhs: np.ndarray, gram: np.ndarray, ridge: float) -> np.ndarray:
        """rhs (G + ridge I)^-1 in place, chunk by chunk: with the Cholesky factor U^T U = G + ridge I
        (:func:`prose.sync._common.ridge_factor`), two triangular solves per chunk, no k x k inverse.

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
        upper = np.asfortranarray(ridge_factor(gram, ridge))

        def solve(lo: int, hi: int) -> None:
            # rows lo:hi of rhs, transposed: a Fortran-ordered (k, hi - lo) matrix solved in place
            # from the left, U^T U X = B
            upper_triangular_solve(upper, rhs[lo:hi], transposed=True)
            upper_triangular_solve(upper, rhs[lo:hi], transposed=False)

        self.map(solve)
        return rhs


def upper_triangular_solve(upper: np.ndarray, rows: np.ndarray, *, transposed: bool) -> None:
    """B := op(U)^-1 B in place for B = ``rows``^T, op(U) = U^T or U: BLAS strsm, the GIL released.

    The routine is scipy's own strsm (the one ``scipy.linalg.blas.strsm`` wraps, reached through
    ``scipy.linalg.cython_blas``), so the bits are those of
    ``blas.strsm(1.0, upper, rows.T, side=0, lower=0, trans_a=transposed, overwrite_b=1)``;
    called through ctypes, it lets other threads run meanwhile, which the f2py wrapper does not
    (two threads took as long as one).

    Parameters
    ----------
    upper : (k, k) float32, Fortran-ordered
        Upper triangular U.
    rows : (n, k) float32, C-contiguous
        Overwritten: row r becomes op(U)^-1 applied to row r.
    transposed : bool
        Solve with U^T (True) or U (False).
    """
    if upper.dtype != np.float32 or not upper.flags.f_contiguous or rows.dtype != np.float32 or not rows.flags.c_contiguous:
        raise ValueError("upper must be a Fortran-ordered and rows a C-contiguous float32 array")
    n, k = rows.shape
    if upper.shape != (k, k):
        raise ValueError(f"upper must be ({k}, {k}) to match rows {rows.shape}; got {upper.shape}")
    m_, n_, ld = ctypes.c_int(k), ctypes.c_int(n), ctypes.c_int(k)
    _fortran_strsm()(b"L", b"U", b"T" if transposed else b"N", b"N", ctypes.byref(m_), ctypes.byref(n_),
                     ctypes.byref(ctypes.c_float(1.0)), upper.ctypes.data, ctypes.byref(ld), rows.ctypes.data,
                     ctypes.byref(ld))


@functools.cache
def _fortran_strsm():
    """scipy's Fortran strsm as a ctypes function (which releases the GIL while it runs)."""
    capsule = cython_blas.__pyx_capi__["strsm"]
    get_name = ctypes.pythonapi.PyCapsule_GetName
    get_name.restype, get_name.argtypes = ctypes.c_char_p, [ctypes.py_object]
    get_pointer = ctypes.pythonapi.PyCapsule_GetPointer
    get_pointer.restype, get_pointer.argtypes = ctypes.c_void_p, [ctypes.py_object, ctypes.c_char_p]
    address = get_pointer(capsule, get_name(capsule))
    char, integer, real = ctypes.c_char_p, ctypes.POINTER(ctypes.c_int), ctypes.POINTER(ctypes.c_float)
    signature = ctypes.CFUNCTYPE(None, char, char, char, char, integer, integer, real, ctypes.c_void_p, integer,
                                 ctypes.c_void_p, integer)
    return signature(address)
