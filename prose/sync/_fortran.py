"""scipy's own BLAS and LAPACK routines called through ctypes, which releases the GIL while they run.

scipy's f2py wrappers (``scipy.linalg.blas.strsm``, ``scipy.linalg.lapack.dpotrf``) hold the GIL
for the whole call, so a thread running one stops every other Python thread from starting work
(two threads solving took as long as one). The same Fortran routines are exported by
``scipy.linalg.cython_blas`` / ``cython_lapack`` as capsules; called through ctypes, the GIL is
released. The bits are those of the f2py wrappers: the same routine on the same arrays (tested).
"""

from __future__ import annotations

import ctypes
import functools

import numpy as np
from scipy.linalg import cython_blas, cython_lapack

_CHAR, _INT = ctypes.c_char_p, ctypes.POINTER(ctypes.c_int)


def upper_triangular_solve(upper: np.ndarray, rows: np.ndarray, *, transposed: bool) -> None:
    """B := op(U)^-1 B in place for B = ``rows``^T, op(U) = U^T or U: BLAS strsm.

    The bits are those of
    ``scipy.linalg.blas.strsm(1.0, upper, rows.T, side=0, lower=0, trans_a=transposed, overwrite_b=1)``.

    Parameters
    ----------
    upper : (k, k) float32, Fortran-ordered
        Upper triangular U (its strict lower triangle is not read).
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
    _strsm()(b"L", b"U", b"T" if transposed else b"N", b"N", ctypes.byref(m_), ctypes.byref(n_),
             ctypes.byref(ctypes.c_float(1.0)), upper.ctypes.data, ctypes.byref(ld), rows.ctypes.data, ctypes.byref(ld))


def upper_cholesky(matrix: np.ndarray) -> int:
    """U with U^T U = ``matrix``, in place: LAPACK dpotrf on the upper triangle, the strict lower one zeroed.

    The bits are those of ``scipy.linalg.lapack.dpotrf(matrix, lower=False)`` (which also zeroes
    the strict lower triangle).

    Parameters
    ----------
    matrix : (k, k) float64, Fortran-ordered
        Symmetric positive definite (only its upper triangle is read); overwritten with U.

    Returns
    -------
    int
        LAPACK's info: 0 on success, i > 0 when the leading minor of order i is not positive definite.
    """
    if matrix.dtype != np.float64 or not matrix.flags.f_contiguous or matrix.ndim != 2 or matrix.shape[0] != matrix.shape[1]:
        raise ValueError(f"matrix must be a square Fortran-ordered float64 array; got {matrix.dtype} {matrix.shape}")
    k = matrix.shape[0]
    n_, info = ctypes.c_int(k), ctypes.c_int(0)
    _dpotrf()(b"U", ctypes.byref(n_), matrix.ctypes.data, ctypes.byref(n_), ctypes.byref(info))
    for column in range(k - 1):  # contiguous in Fortran order: 0.7 ms at k = 1200 (fancy indexing: 4.3)
        matrix[column + 1:, column] = 0.0
    return int(info.value)


def _routine(module, name: str, signature: ctypes.CFUNCTYPE):
    """The Fortran routine ``name`` of a ``scipy.linalg.cython_*`` module as a ctypes function."""
    capsule = module.__pyx_capi__[name]
    get_name = ctypes.pythonapi.PyCapsule_GetName
    get_name.restype, get_name.argtypes = ctypes.c_char_p, [ctypes.py_object]
    get_pointer = ctypes.pythonapi.PyCapsule_GetPointer
    get_pointer.restype, get_pointer.argtypes = ctypes.c_void_p, [ctypes.py_object, ctypes.c_char_p]
    return signature(get_pointer(capsule, get_name(capsule)))


@functools.cache
def _strsm():
    real = ctypes.POINTER(ctypes.c_float)
    return _routine(cython_blas, "strsm", ctypes.CFUNCTYPE(
        None, _CHAR, _CHAR, _CHAR, _CHAR, _INT, _INT, real, ctypes.c_void_p, _INT, ctypes.c_void_p, _INT))


@functools.cache
def _dpotrf():
    return _routine(cython_lapack, "dpotrf", ctypes.CFUNCTYPE(None, _CHAR, _INT, ctypes.c_void_p, _INT, _INT))
