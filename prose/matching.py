"""Feature similarity, coarse nearest-neighbour correspondences and the sparse matrix S.

Features are row-wise L2-normalised (see :mod:`prose.features.fuse`), so the dot product
is the cosine similarity.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import scipy.sparse as sp

from ._threads import map_on_threads


@dataclass(frozen=True)
class Correspondences:
    """Point correspondences from instance i to instance j.

    Attributes
    ----------
    source : (m,) int64
        Indices into the sampled points of instance i.
    target : (m,) int64
        Indices into the sampled points of instance j.
    score : (m,) float32
        Strength of each match (cosine similarity for coarse matches, the entry of the
        synchronised matrix C* for refined ones).
    """

    source: np.ndarray
    target: np.ndarray
    score: np.ndarray

    def __len__(self) -> int:
        return self.source.shape[0]

    def subset(self, keep: np.ndarray) -> "Correspondences":
        """The matches selected by ``keep`` ((m,) bool or int indices), in their order."""
        return Correspondences(self.source[keep], self.target[keep], self.score[keep])


def block_offsets(sizes: Sequence[int]) -> np.ndarray:
    """Start row of every instance block in the stacked matrices, plus the total.

    Parameters
    ----------
    sizes : sequence of int
        Points per instance, V_i.

    Returns
    -------
    (N + 1,) int64
        ``offsets[i]:offsets[i + 1]`` are the rows of instance i; ``offsets[-1] = V``.
    """
    return np.concatenate([[0], np.cumsum(np.asarray(sizes, dtype=np.int64))])


def row_argmax(scores: np.ndarray) -> Correspondences:
    """One correspondence per non-empty row at the row's maximum.

    Parameters
    ----------
    scores : (V_i, V_j) float32
        A soft correspondence block (similarity S_ij or synchronised C*_ij).
        A row is empty when its maximum is <= 0.

    Returns
    -------
    Correspondences
        Ties go to the lowest column index.
    """
    if scores.shape[1] == 0:
        empty = np.empty(0, dtype=np.int64)
        return Correspondences(empty, empty, np.empty(0, dtype=np.float32))
    target = np.argmax(scores, axis=1)
    best = scores[np.arange(scores.shape[0]), target]
    keep = best > 0
    return Correspondences(
        source=np.flatnonzero(keep).astype(np.int64),
        target=target[keep].astype(np.int64),
        score=best[keep].astype(np.float32),
    )


def nearest_neighbours(features_i: np.ndarray, features_j: np.ndarray) -> Correspondences:
    """Coarse map Pi^0_ij: every point of i matched to its most similar point of j.

    Parameters
    ----------
    features_i : (V_i, F) float32
        Row-normalised features of instance i.
    features_j : (V_j, F) float32
        Row-normalised features of instance j.

    Returns
    -------
    Correspondences
        V_i matches (every row is non-empty), score = cosine similarity in [-1, 1].
    """
    sim = features_i @ features_j.T
    target = np.argmax(sim, axis=1).astype(np.int64)
    return Correspondences(
        source=np.arange(features_i.shape[0], dtype=np.int64),
        target=target,
        score=sim[np.arange(sim.shape[0]), target].astype(np.float32),
    )


def sparse_similarity(features: Sequence[np.ndarray], threads: int = 1) -> sp.csr_matrix:
    """The sparse block matrix S of the synchronisation problem.

    For every ordered pair i != j, each point of i gets one entry at its nearest
    neighbour in j, weighted by the cosine similarity; diagonal blocks are empty. The
    weights are then mapped to [0, 1] by min-max normalisation over all entries, so
    the weakest nearest-neighbour match gets 0 and the strongest 1 (the paper says
    "weighted by cosine similarity and normalized to [0, 1]" without the formula; a
    fixed map such as (1 + cos) / 2 would leave all weights near 1 for non-negative
    descriptors such as FPFH, and the l1 weight alpha would then not separate good
    from bad matches). S is not symmetrised here; the synchroniser does that.

    Parameters
    ----------
    features : sequence of (V_i, F) float32
        Row-normalised features per instance, N >= 2.
    threads : int, optional
        Instances whose rows of S are found side by side (each product is the same at any count
        as long as BLAS runs it on one thread, which the caller sets).

    Returns
    -------
    scipy.sparse.csr_matrix, (V, V) float32
        V = sum V_i, blocks ordered as ``features``.
    """
    offsets = block_offsets([f.shape[0] for f in features])

    def block_row(i: int) -> list[tuple[int, Correspondences]]:
        fi = features[i]
        return [(j, nearest_neighbours(fi, fj)) for j, fj in enumerate(features)
                if i != j and fi.shape[0] and fj.shape[0]]

    rows, cols, vals = [], [], []
    for i, matches in enumerate(map_on_threads(block_row, range(len(features)), threads)):
        for j, nn in matches:
            rows.append(nn.source + offsets[i])
            cols.append(nn.target + offsets[j])
            vals.append(nn.score)
    n = int(offsets[-1])
    if not vals:
        return sp.csr_matrix((n, n), dtype=np.float32)
    values = np.concatenate(vals).astype(np.float64)
    low, high = values.min(), values.max()
    values = (values - low) / (high - low) if high > low else np.ones_like(values)
    return sp.csr_matrix(
        (values.astype(np.float32), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n), dtype=np.float32
    )


def union(*sets: Correspondences) -> Correspondences:
    """The distinct (source, target) pairs of several correspondence sets, first occurrence kept.

    Returns
    -------
    Correspondences
        Ordered by (source, target); the score is the one of the first set holding the pair.
    """
    source = np.concatenate([c.source for c in sets])
    target = np.concatenate([c.target for c in sets])
    score = np.concatenate([c.score for c in sets])
    pairs = np.stack([source, target], axis=1)
    _, first = np.unique(pairs, axis=0, return_index=True)
    return Correspondences(source[first], target[first], score[first])
