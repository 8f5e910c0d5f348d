"""Registration from pairwise-consistent correspondence sets (a deterministic RANSAC alternative).

Two correct correspondences (s_p, d_p), (s_q, d_q) of a rigid motion keep their distance:
``| ||s_p - s_q|| - ||d_p - d_q|| | < tolerance``. Among wrong ones this holds only by
chance, so the correct matches form a large clique of the compatibility graph even when
they are a few per cent of all matches — the regime where 3-point RANSAC cannot find them
(it needs w^3 of its samples to be clean). The search here follows the seed-and-grow idea of
spectral / second-order consistency methods (Leordeanu & Hebert 2005; SC^2-PCR, Chen et al.
2022; TEASER++'s maximum clique, Yang et al. 2020): the correspondences that close most
triangles of the compatibility graph are taken as seeds, each grows greedily into a clique of
mutually compatible matches, every clique gives one Kabsch hypothesis, and the hypothesis with
most inliers over all matches wins (then a least-squares refit on its inliers, as in
:func:`prose.registration.ransac`).
"""

from __future__ import annotations

import numpy as np

from .registration import RansacResult, inlier_mask, kabsch, refit_on_inliers


def compatibility(src: np.ndarray, dst: np.ndarray, tolerance: float) -> np.ndarray:
    """Pairwise length-consistency graph of correspondences.

    Parameters
    ----------
    src, dst : (m, 3) float64
        Corresponding points, metres.
    tolerance : float
        Largest allowed difference of the two pair distances, metres.

    Returns
    -------
    (m, m) bool
        Symmetric, False on the diagonal.
    """
    ds = np.linalg.norm(src[:, None] - src[None], axis=2)
    dd = np.linalg.norm(dst[:, None] - dst[None], axis=2)
    graph = np.abs(ds - dd) < tolerance
    np.fill_diagonal(graph, False)
    return graph


def triangle_scores(graph: np.ndarray) -> np.ndarray:
    """Second-order consistency of every correspondence: the triangles of the graph through it.

    A right match is compatible with the other right ones, which are compatible with each
    other, so it closes many triangles; a wrong one is compatible only by chance, with
    partners that are not compatible with each other (SC^2-PCR's score).

    Parameters
    ----------
    graph : (m, m) bool
        Compatibility graph.

    Returns
    -------
    (m,) float64
    """
    adjacency = graph.astype(np.float32)  # dense: the graphs of compact parts are dense, m is a few thousand
    return np.einsum("ij,ij->i", adjacency @ adjacency, adjacency, dtype=np.float64)


def grow_clique(
    graph: np.ndarray, seed: int, max_size: int, *, scores: np.ndarray | None = None, max_candidates: int = 256
) -> np.ndarray:
    """Greedy clique containing ``seed``: repeatedly add the candidate with most compatible candidates.

    The candidates are the vertices compatible with every member so far; the one with the
    highest degree among the candidates (ties: lowest index) joins, which keeps the
    candidate set as large as possible (the classic greedy maximum-clique heuristic).

    Parameters
    ----------
    graph : (m, m) bool
        Compatibility graph.
    seed : int
        Start vertex.
    max_size : int
        Largest clique returned.
    scores : (m,) float64, optional
        Priority of the vertices (:func:`triangle_scores`); with it only the ``max_candidates``
        best-scored neighbours of the seed are considered, which bounds the cost on the dense
        graphs of compact parts (each step is quadratic in the candidates).
    max_candidates : int, optional

    Returns
    -------
    (c,) int64
        Members, seed first.
    """
    members = [seed]
    candidates = np.flatnonzero(graph[seed])
    if scores is not None and candidates.size > max_candidates:
        keep = np.argsort(-scores[candidates], kind="stable")[:max_candidates]
        candidates = np.sort(candidates[keep])
    while candidates.size and len(members) < max_size:
        degree = graph[np.ix_(candidates, candidates)].sum(axis=1)
        best = int(candidates[int(np.argmax(degree))])
        members.append(best)
        candidates = candidates[graph[best, candidates]]
    return np.asarray(members, dtype=np.int64)


def consistent_registration(
    src: np.ndarray,
    dst: np.ndarray,
    *,
    threshold: float = 0.005,
    tolerance: float = 0.01,
    n_seeds: int = 64,
    max_clique: int = 40,
) -> RansacResult:
    """Rigid pose from the most consistent correspondence set; deterministic.

    Parameters
    ----------
    src, dst : (m, 3) float64
        Corresponding points in metres, m >= 3.
    threshold : float, optional
        Inlier distance of the final count, metres (paper's RANSAC: 5 mm).
    tolerance : float, optional
        Pair-distance tolerance of the compatibility graph, metres.
    n_seeds : int, optional
        Seeds tried: the correspondences with most triangles (:func:`triangle_scores`; ties: lower index).
    max_clique : int, optional
        Largest clique grown per seed.

    Returns
    -------
    RansacResult
        ``iterations`` is the number of hypotheses scored.
    """
    m = src.shape[0]
    if m < 3:
        raise ValueError(f"consistent_registration needs at least 3 correspondences; got {m}")
    graph = compatibility(src, dst, tolerance)
    scores = triangle_scores(graph)
    seeds = np.argsort(-scores, kind="stable")[: min(n_seeds, m)]
    best_T, best_count, tried = np.eye(4), -1, 0
    for seed in seeds:
        clique = grow_clique(graph, int(seed), max_clique, scores=scores)
        if clique.shape[0] < 3:
            continue
        T = kabsch(src[clique], dst[clique])
        count = int(np.count_nonzero(inlier_mask(T, src, dst, threshold)))
        tried += 1
        if count > best_count:
            best_T, best_count = T, count
    T, inliers = refit_on_inliers(best_T, src, dst, threshold)
    return RansacResult(T=T, inliers=inliers, iterations=tried)
