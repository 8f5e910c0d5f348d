"""Compiled (numba) kernels of the sparse synchroniser: products restricted to a sparsity pattern.

All kernels take a CSR pattern ``(indptr, indices)`` of a V x V matrix, run on one thread
and release the GIL: the solver shares the rows of the two products among its threads
(:mod:`prose.sync._chunks`), each row summed in the same order whichever thread takes it.

- :func:`block_pointers`: where each row's entries of each column block start;
- :func:`spmm`: ``out = M D + 1 c^T`` for a sparse M on the pattern, a dense D (V x k) and a
  row c (k,), in a range of rows;
- :func:`sddmm`: ``out[p] = A[r] . B[c]`` for every pattern entry p = (r, c) in a range of rows
  (sampled dense-dense product: X = A B^T evaluated on the pattern only);
- :func:`penalised_target` and :func:`project_and_update`: the element-wise steps of the
  ADMM iteration on the pattern, one pass each;
- :func:`two_hop_votes`: the strongest two-hop entries of W W per row and column block.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def block_pointers(indptr, indices, offsets):
    """Start of every row's entries in every column block of a CSR pattern with sorted columns.

    Parameters
    ----------
    indptr : (V + 1,) int64
    indices : (nnz,) int32, sorted within each row
    offsets : (N + 1,) int64
        Block offsets.

    Returns
    -------
    (V, N + 1) int64
        Row r's entries in column block j are ``bp[r, j]:bp[r, j + 1]``.
    """
    n = indptr.shape[0] - 1
    n_blocks = offsets.shape[0] - 1
    bp = np.empty((n, n_blocks + 1), dtype=np.int64)
    for r in range(n):
        lo, hi = indptr[r], indptr[r + 1]
        for j in range(n_blocks + 1):
            bp[r, j] = lo + np.searchsorted(indices[lo:hi], offsets[j])
    return bp


# Both products walk the pattern block pair by block pair (row block i, column block j), so
# that the rows of the dense operand in block j (W_j x k: 1.3 MB at W = 400, k = 800) stay in
# cache while block i's rows are processed; row by row over all blocks, every entry fetched a
# row from anywhere in the V x k operand and ran 1.3-1.5x slower at 30 instances.
# Within a row and column block, four entries are taken at once (about 4.7 per row and block
# at W = 400): SpMM loads and stores its output row once per four, and both fetch four dense
# rows side by side; 1.3-1.4x faster than one entry at a time at 30 instances.


@numba.njit(cache=True, fastmath=True, nogil=True)
def spmm(bp, offsets, indices, values, dense, row, out, rows_lo, rows_hi):
    """out = M @ dense + 1 row^T for M = the pattern with ``values``, in rows [rows_lo, rows_hi).

    A row's sum is taken in the same order whatever the row range, so the rows may be split
    among threads without changing a bit.

    Parameters
    ----------
    bp : (V, N + 1) int64
        :func:`block_pointers` of the pattern.
    offsets : (N + 1,) int64
    indices : (nnz,) int32
    values : (nnz,) float32
    dense : (V, k) float32, C-contiguous
    row : (k,) float32
        Added to every row of the product (the solver's rank-one correction).
    out : (V, k) float32
        Rows [rows_lo, rows_hi) overwritten.
    rows_lo, rows_hi : int
        The rows to compute.
    """
    k = out.shape[1]
    n_blocks = offsets.shape[0] - 1
    out[rows_lo:rows_hi] = row
    for i in range(n_blocks):
        r0, r1 = max(offsets[i], rows_lo), min(offsets[i + 1], rows_hi)
        for j in range(n_blocks):
            for r in range(r0, r1):
                o = out[r]
                lo, hi = bp[r, j], bp[r, j + 1]
                for p in range(lo, hi, 4):
                    # a short last group repeats the last entry with weight 0
                    last = hi - 1
                    v0 = values[p]
                    v1 = values[p + 1] if p + 1 < hi else np.float32(0.0)
                    v2 = values[p + 2] if p + 2 < hi else np.float32(0.0)
                    v3 = values[p + 3] if p + 3 < hi else np.float32(0.0)
                    d0, d1 = dense[indices[p]], dense[indices[min(p + 1, last)]]
                    d2, d3 = dense[indices[min(p + 2, last)]], dense[indices[min(p + 3, last)]]
                    for t in range(k):
                        o[t] += v0 * d0[t] + v1 * d1[t] + v2 * d2[t] + v3 * d3[t]


@numba.njit(cache=True, fastmath=True, nogil=True)
def sddmm(bp, offsets, indices, A, B, out, rows_lo, rows_hi):
    """out[p] = A[r] . B[c] for every pattern entry p = (r, c) with r in [rows_lo, rows_hi).

    Parameters
    ----------
    bp : (V, N + 1) int64
        :func:`block_pointers` of the pattern.
    offsets : (N + 1,) int64
    indices : (nnz,) int32
    A, B : (V, k) float32, C-contiguous
    out : (nnz,) float32
        The entries of rows [rows_lo, rows_hi) overwritten.
    rows_lo, rows_hi : int
        The rows to compute.
    """
    k = A.shape[1]
    n_blocks = offsets.shape[0] - 1
    for i in range(n_blocks):
        r0, r1 = max(offsets[i], rows_lo), min(offsets[i + 1], rows_hi)
        for j in range(n_blocks):
            for r in range(r0, r1):
                a = A[r]
                lo, hi = bp[r, j], bp[r, j + 1]
                for p in range(lo, hi, 4):
                    # a short last group reads the last entry's row again and does not store it twice
                    last = hi - 1
                    b0, b1 = B[indices[p]], B[indices[min(p + 1, last)]]
                    b2, b3 = B[indices[min(p + 2, last)]], B[indices[min(p + 3, last)]]
                    s0 = s1 = s2 = s3 = np.float32(0.0)
                    for t in range(k):
                        s0 += a[t] * b0[t]
                        s1 += a[t] * b1[t]
                        s2 += a[t] * b2[t]
                        s3 += a[t] * b3[t]
                    out[p] = s0
                    if p + 1 < hi:
                        out[p + 1] = s1
                    if p + 2 < hi:
                        out[p + 2] = s2
                    if p + 3 < hi:
                        out[p + 3] = s3


@numba.njit(cache=True, nogil=True)
def penalised_target(z, y, w, mu, transpose, q, q_transposed):
    """q = Z - (Y - W) / mu on the pattern, and q at the transposed entries.

    Parameters
    ----------
    z, y, w : (nnz,) float32
        ADMM variable, multiplier and data on the pattern.
    mu : float
        Penalty.
    transpose : (nnz,) int64
        Entry (c, r) of every entry (r, c).
    q, q_transposed : (nnz,) float32
        Overwritten with q and ``q[transpose]``.
    """
    mu32 = np.float32(mu)
    for p in range(z.shape[0]):
        q[p] = z[p] - (y[p] - w[p]) / mu32
    for p in range(z.shape[0]):
        q_transposed[p] = q[transpose[p]]


@numba.njit(cache=True, nogil=True)
def project_and_update(x, x_prev, y, own, diagonal, mu, z):
    """Projection, multiplier update and residual sums on the pattern, in one pass.

    z = proj(x + y / mu) (1 on the diagonal, 0 in the rest of the diagonal blocks, else
    clipped to [0, 1]); then y += mu (x - z).

    Parameters
    ----------
    x, x_prev : (nnz,) float32
        X = A B^T on the pattern, this iteration and the last.
    y : (nnz,) float32
        Multiplier, updated in place.
    own, diagonal : (nnz,) bool
        Entries in a diagonal block off the diagonal; entries on the diagonal.
    mu : float
        Penalty.
    z : (nnz,) float32
        Overwritten.

    Returns
    -------
    (float, float)
        sum (x - z)^2 and sum (x - x_prev)^2 (float64 sums of float32 squares).
    """
    mu32 = np.float32(mu)
    primal = 0.0
    dual = 0.0
    for p in range(x.shape[0]):
        xp = x[p]
        if diagonal[p]:
            zp = np.float32(1.0)
        elif own[p]:
            zp = np.float32(0.0)
        else:
            zp = min(max(xp + y[p] / mu32, np.float32(0.0)), np.float32(1.0))
        z[p] = zp
        d = xp - zp
        y[p] += mu32 * d
        primal += d * d
        e = xp - x_prev[p]
        dual += e * e
    return primal, dual


@numba.njit(cache=True, nogil=True)
def two_hop_votes(indptr, indices, values, offsets, rows_lo, rows_hi, votes, out_rows, out_cols):
    """The ``votes`` largest positive entries of (W W)[r, block j] for rows r in [rows_lo, rows_hi).

    (W W)[r, c] = sum_l W[r, l] W[l, c] sums the paths r -> l -> c through a third point:
    a cycle vote that r and c correspond. The diagonal (c = r) is skipped; ties go to the
    lowest column, so the result does not depend on the order of the sums.

    Parameters
    ----------
    indptr, indices, values : CSR of W, (V, V) float32, positive (no explicit zeros)
    offsets : (N + 1,) int64
        Column block offsets.
    rows_lo, rows_hi : int
        The rows to scan (one instance block).
    votes : int
        Entries kept per row and block, at most.
    out_rows, out_cols : (capacity,) int64
        Filled with the kept entries; capacity >= (rows_hi - rows_lo) * N * votes.

    Returns
    -------
    int
        Number of entries written.
    """
    n = indptr.shape[0] - 1
    n_blocks = offsets.shape[0] - 1
    acc = np.zeros(n, dtype=np.float64)
    touched = np.empty(n, dtype=np.int64)
    best_val = np.zeros((n_blocks, votes), dtype=np.float64)
    best_col = np.full((n_blocks, votes), -1, dtype=np.int64)
    block_of = np.empty(n, dtype=np.int64)
    for b in range(n_blocks):
        block_of[offsets[b] : offsets[b + 1]] = b
    written = 0
    for r in range(rows_lo, rows_hi):
        n_touched = 0
        for p in range(indptr[r], indptr[r + 1]):
            l, w_rl = indices[p], values[p]
            for q in range(indptr[l], indptr[l + 1]):
                c = indices[q]
                # c joins the touched list on its first path (acc[c] is 0 until then: the
                # products are positive); without a branch, 1.5x faster at 30 instances
                touched[n_touched] = c
                n_touched += acc[c] == 0.0
                acc[c] += w_rl * values[q]
        for t in range(n_touched):
            c = touched[t]
            v = acc[c]
            acc[c] = 0.0
            if c == r:
                continue
            b = block_of[c]
            pos = votes
            while pos > 0 and (best_col[b, pos - 1] < 0 or v > best_val[b, pos - 1]
                               or (v == best_val[b, pos - 1] and c < best_col[b, pos - 1])):
                pos -= 1
            if pos < votes:
                for s in range(votes - 1, pos, -1):
                    best_val[b, s], best_col[b, s] = best_val[b, s - 1], best_col[b, s - 1]
                best_val[b, pos], best_col[b, pos] = v, c
        for b in range(n_blocks):
            for s in range(votes):
                if best_col[b, s] >= 0:
                    out_rows[written] = r
                    out_cols[written] = best_col[b, s]
                    written += 1
                    best_col[b, s] = -1
    return written
