"""Where every random stream comes from: a scene is reproducible from (scenario, index, seed).

Streams are ``numpy.random.SeedSequence`` children keyed by integers, so adding scenes or
objects never changes the streams of existing ones.
"""

from __future__ import annotations

import numpy as np

_OBJECTS, _SCENES, _OBJECT_ORDER = 1, 2, 3
#: Sub-streams of a scene.
COMPOSITION, PHYSICS, VIEWS, SENSOR = 0, 1, 2, 3


def object_stream(seed: int, obj_index: int) -> np.random.SeedSequence:
    """Stream that fixes the parameters and appearance of object ``obj_index`` (0-based)."""
    return np.random.SeedSequence([seed, _OBJECTS, obj_index])


def object_order_stream(seed: int, block: int) -> np.random.SeedSequence:
    """Stream of the order in which block ``block`` of scenes (one scene per object) takes the objects."""
    return np.random.SeedSequence([seed, _OBJECT_ORDER, block])


def scene_stream(
    seed: int, scene_index: int, part: int, *, replacement: int = 0, candidate: int = 0
) -> np.random.SeedSequence:
    """Stream of one part (COMPOSITION, PHYSICS, VIEWS, SENSOR) of scene ``scene_index``.

    ``replacement`` k >= 1 gives the streams of the k-th re-seeded stand-in for a scene whose
    pile could not be made valid (derived from the same scene key; 0 is the scene itself).
    ``candidate`` c >= 1 gives those of the c-th candidate of a scene chosen for a PRENCH mix
    (``binsim.generation.prench_mix``; 0 is the scene itself).
    """
    key = [seed, _SCENES, scene_index, part]
    if candidate:
        return np.random.SeedSequence(key + [replacement, candidate])
    return np.random.SeedSequence(key + [replacement] if replacement else key)
