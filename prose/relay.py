"""Poses composed through other instances: when an instance shares little surface with the anchor.

In a pile, the anchor and another copy often show different sides of the object: there is
little co-visible surface to match, and their direct relative pose is guessed. A third copy
that shares a side with each can relay it: ``T_aj ≈ T_cj T_ac``, with ``T_ac`` the relay's
own estimate and ``T_cj`` registered between the relay and the instance. A path is as
trustworthy as its weakest step: a composed pose is taken only when both of its steps are
explained by the frame (view score) clearly better than the direct pose is.

Measured on the tuning cartons (docs/prose_accuracy.md, stop 21): judging the candidates by
their summed view score against the anchor and every relay instead lost pairs, since most
relays' own poses are wrong.
"""

from __future__ import annotations

from typing import Callable, Mapping

import numpy as np

#: register(c, j) -> ((4, 4) pose with X_j ≈ T X_c, its view score), or None when the pair cannot
#: be registered. The score must be symmetric (the inverted pose scores the same for j -> c), as
#: :func:`prose.verification.pair_score` is.
Register = Callable[[int, int], "tuple[np.ndarray, float] | None"]

#: How much better (view-score units) a path's weakest step must be than the direct pose's
#: score for the composed pose to replace it (chosen on the tuning cartons: 0.2 and 0.4 alike,
#: 0 and 0.1 worse).
RELAY_MARGIN = 0.2


def choose_relays(confidence: Mapping[int, float], instance: int, count: int) -> list[int]:
    """The ``count`` most confident other instances (ties: lower index), excluding ``instance``.

    Parameters
    ----------
    confidence : dict of int -> float
        Score of each instance's direct pose (the anchor is not a key).
    instance : int
    count : int

    Returns
    -------
    list of int
    """
    others = sorted((c for c in confidence if c != instance), key=lambda c: (-confidence[c], c))
    return others[:count]


def relayed_poses(
    direct: Mapping[int, np.ndarray],
    confidence: Mapping[int, float],
    register: Register,
    relays: int,
    margin: float = RELAY_MARGIN,
) -> dict[int, tuple[np.ndarray, int | None]]:
    """Each instance's pose: the direct one, or its composition through a relay when that path is stronger.

    For instance j the relays are the ``relays`` other instances with the most confident
    direct poses; relay c offers ``T_cj @ direct[c]`` with ``(T_cj, s_cj) = register(c, j)``. The
    path's strength is its weakest step, ``min(confidence[c], s_cj)``; the strongest path
    replaces the direct pose when it beats ``confidence[j]`` by more than ``margin``. Every
    registration c -> j is done once and reused inverted for j -> c.

    Parameters
    ----------
    direct : dict of int -> (4, 4) float64
        Direct pose anchor -> instance (``X_j ≈ T X_a``) of every estimated instance.
    confidence : dict of int -> float
        The view score of each direct pose (same keys).
    register : callable
        :data:`Register`, its scores in the units of ``confidence``.
    relays : int
        Relays per instance (>= 1).
    margin : float, optional

    Returns
    -------
    dict of int -> ((4, 4) float64, int or None)
        Per instance the chosen pose and the relay it came through (None: the direct pose).
    """
    registered: dict[tuple[int, int], tuple[np.ndarray, float] | None] = {}

    def between(c: int, j: int) -> tuple[np.ndarray, float] | None:
        if (c, j) not in registered:
            if (j, c) in registered:
                back = registered[(j, c)]
                registered[(c, j)] = None if back is None else (np.linalg.inv(back[0]), back[1])
            else:
                registered[(c, j)] = register(c, j)
        return registered[(c, j)]

    chosen = {}
    for j in sorted(direct):
        best, best_strength = None, confidence[j] + margin
        for c in choose_relays(confidence, j, relays):
            step = between(c, j)
            if step is None:
                continue
            T_cj, score_cj = step
            strength = min(confidence[c], score_cj)
            if strength > best_strength:
                best, best_strength = (c, T_cj), strength
        chosen[j] = (direct[j], None) if best is None else (best[1] @ direct[best[0]], best[0])
    return chosen
