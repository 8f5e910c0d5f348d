"""The candidate set of the sparse synchroniser: which entries of C may be non-zero.

C* of PROSE is a sparse partial permutation. Its non-zeros lie, with few exceptions,

- on the diagonal (C_ii = I),
- on the coarse matches themselves (the non-zeros of W = (S + S^T) / 2),
- on entries that a third instance votes for: (W W)[r, c] > 0 means r -> l -> c for some
  point l of another instance, i.e. the coarse maps, composed along a cycle, propose the
  match r <-> c. The ``votes`` largest such entries are kept per row and column block.

Within an instance's own block the votes mark pairs of points that a third instance maps
to the same point — where MatchALS's projection (diagonal blocks = I) has work to do.
The set is built row block by row block (one instance at a time), so no V x V or W x V
product is ever formed, and it is made symmetric.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from . import _kernels

#: Entry kinds of the pattern: the diagonal, the rest of the diagonal blocks, the off-diagonal blocks.
DIAGONAL, OWN_BLOCK, OTHER_BLOCK = 2, 1, 0


@dataclass(frozen=True)
class Pattern:
    """A symmetric CSR sparsity pattern of a V x V block matrix, with sorted columns.

    Attributes
    ----------
    indptr : (V + 1,) int64
    indices : (nnz,) int32
        Column of every entry.
    rows : (nnz,) int32
        Row of every entry.
    transpose : (nnz,) int64
        ``transpose[p]`` is the entry (c, r) of entry p = (r, c).
    kind : (nnz,) int8
        :data:`DIAGONAL`, :data:`OWN_BLOCK` or :data:`OTHER_BLOCK`.
    offsets : (N + 1,) int64
        Block offsets.
    """

    indptr: np.ndarray
    indices: np.ndarray
    rows: np.ndarray
    transpose: np.ndarray
    kind: np.ndarray
    offsets: np.ndarray

    @property
    def nnz(self) -> int:
        return int(self.indices.shape[0])

    def gather(self, matrix: sp.csr_matrix) -> np.ndarray:
        """Values of a sparse (V, V) matrix on the pattern, (nnz,) float32 (0 off its support)."""
        coo = sp.coo_matrix(matrix)
        lookup = sp.csr_matrix(
            (np.arange(1, self.nnz + 1, dtype=np.int64), self.indices, self.indptr), shape=coo.shape
        )
        where = np.asarray(lookup[coo.row, coo.col]).ravel() - 1
        if np.any(where < 0):
            raise ValueError("matrix has non-zeros outside the candidate pattern")
        out = np.zeros(self.nnz, dtype=np.float32)
        np.add.at(out, where, coo.data.astype(np.float32))
        return out


def candidate_pattern(W: sp.csr_matrix, offsets: np.ndarray, *, votes: int) -> Pattern:
    """The candidate set for a symmetric W with empty diagonal blocks.

    Parameters
    ----------
    W : scipy.sparse.csr_matrix, (V, V) float32
        Symmetrised similarities, non-negative, zero diagonal.
    offsets : (N + 1,) int64
        Block offsets.
    votes : int
        Two-hop entries kept per row and column block (0 = none).

    Returns
    -------
    Pattern
    """
    n = W.shape[0]
    W = sp.csr_matrix(W, dtype=np.float32, copy=True)
    W.eliminate_zeros()  # the vote kernel takes positive values
    W.sort_indices()
    indptr, indices = W.indptr.astype(np.int64), W.indices.astype(np.int64)
    rows = [np.arange(n, dtype=np.int64), np.repeat(np.arange(n, dtype=np.int64), np.diff(indptr))]
    cols = [np.arange(n, dtype=np.int64), indices]
    n_blocks = len(offsets) - 1
    for b in range(n_blocks):
        lo, hi = int(offsets[b]), int(offsets[b + 1])
        if votes > 0:
            capacity = (hi - lo) * n_blocks * votes
            out_r, out_c = np.empty(capacity, np.int64), np.empty(capacity, np.int64)
            m = _kernels.two_hop_votes(indptr, indices, W.data, offsets, lo, hi, votes, out_r, out_c)
            rows.append(out_r[:m])
            cols.append(out_c[:m])
    r, c = np.concatenate(rows), np.concatenate(cols)
    ones = np.ones(2 * r.shape[0], dtype=np.int8)
    M = sp.csr_matrix((ones, (np.concatenate([r, c]), np.concatenate([c, r]))), shape=(n, n))
    M.sum_duplicates()
    M.sort_indices()
    nnz = M.nnz
    entry_rows = np.repeat(np.arange(n, dtype=np.int32), np.diff(M.indptr))
    ids = sp.csr_matrix((np.arange(nnz, dtype=np.int64), M.indices, M.indptr), shape=(n, n))
    transpose = ids.T.tocsr()
    transpose.sort_indices()
    block = np.searchsorted(offsets, np.arange(n), side="right") - 1
    same = block[entry_rows] == block[M.indices]
    kind = np.where(entry_rows == M.indices, DIAGONAL, np.where(same, OWN_BLOCK, OTHER_BLOCK)).astype(np.int8)
    return Pattern(
        indptr=M.indptr.astype(np.int64),
        indices=M.indices.astype(np.int32),
        rows=entry_rows,
        transpose=transpose.data.astype(np.int64),
        kind=kind,
        offsets=np.asarray(offsets, dtype=np.int64),
    )
