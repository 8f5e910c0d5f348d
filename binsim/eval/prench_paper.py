"""The paper's PRENCH statistics as data, shaped like :func:`binsim.eval.prench_stats.prench_stats`.

Source: the PROSE paper's supplementary material, Tab. "PRENCH statistics across individual
datasets" (``tab:prench_stats``, rows 1-3; ``prose_paper.tex``). Per dataset: objects, images,
instances (total, per-image average and maximum), anchor-instance pairs and their easy (IoU >
0.6) / medium (0.3 <= IoU <= 0.6) / hard (IoU < 0.3) counts.

What the numbers say about the counting (checked in the tests): ``pairs = instances total -
images`` and ``avg = total / images`` in every row, i.e. one anchor entry per image. The
difficulty counts of IC-BIN (1002) and XYZ-IBD (19084) add up to fewer than their pairs (1018,
19149); shares are given of all pairs, so those rows' shares sum below 100 %. The table's overall
row (4) is not kept: its average 13.0 is the mean of the three averages, not total / images.
The paper gives the distributions only as a figure, so they are None here.
"""

from __future__ import annotations

from types import MappingProxyType
from typing import Any

from binsim.eval.params import PRENCH_DIFFICULTIES

#: Where the rows come from.
CITATION = ("PROSE (Prior-free relative 6D pose estimation of multiple object instances), supplementary "
            "material, Tab. 'PRENCH statistics across individual datasets', rows 1-3")

#: name -> (objects, images, instances total, instances avg, instances max, pairs, easy, medium, hard),
#: as printed in the paper.
PAPER_ROWS = MappingProxyType({
    "IC-BIN": (2, 116, 1134, 9.8, 17, 1018, 15, 230, 757),
    "IC-MI": (6, 300, 800, 2.7, 3, 500, 140, 318, 42),
    "XYZ-IBD": (15, 750, 19899, 26.5, 59, 19149, 7592, 8445, 3047),
})

_DISTRIBUTIONS = ("visib_fract_instances", "visib_fract_anchors", "relative_rotation_deg", "overlap")


def paper_stats(name: str) -> dict[str, Any]:
    """One paper row in the shape of :func:`~binsim.eval.prench_stats.prench_stats` (entries =
    images; distributions None), with ``source`` = :data:`CITATION`."""
    if name not in PAPER_ROWS:
        raise KeyError(f"no PRENCH dataset {name!r} in the paper's table; known: {list(PAPER_ROWS)}")
    objects, images, total, avg, most, pairs, *bins = PAPER_ROWS[name]
    return {
        "images": images,
        "objects": objects,
        "entries": images,
        "instances": {"total": total, "avg": avg, "max": most},
        "pairs": pairs,
        "difficulty": {d: {"count": n, "share": n / pairs} for d, n in zip(PRENCH_DIFFICULTIES, bins)},
        **dict.fromkeys(_DISTRIBUTIONS),
        "source": CITATION,
    }


#: Where the AR figures come from.
AR_CITATION = ("PROSE, Tab. 'Quantitative results on PRENCH' (row 3), the supplementary table of the "
               "synchronisation's effect (before / after) and Sec. 'Extended ablation studies' (per difficulty)")

#: name -> {"with sync" / "without sync": BOP AR in % of the paper's PROSE on the real dataset}
#: (its "after" and "before" synchronisation). binsim's ``prose-paper`` implements the paper's
#: configuration; ``prose`` departs from it where measured to help (docs/prose_accuracy.md); the
#: ``-coarse`` methods are the ones without synchronisation.
PAPER_AR = MappingProxyType({
    "IC-BIN": MappingProxyType({"with sync": 38.0, "without sync": 37.6}),
    "IC-MI": MappingProxyType({"with sync": 70.3, "without sync": 71.2}),
    "XYZ-IBD": MappingProxyType({"with sync": 55.8, "without sync": 53.2}),
})

#: name -> {difficulty: BOP AR in % of the paper's PROSE (with sync)}, only where the paper's text gives the number
#: (its per-difficulty figure is not in the source).
PAPER_AR_BY_DIFFICULTY = MappingProxyType({
    "IC-BIN": MappingProxyType({}),
    "IC-MI": MappingProxyType({"hard": 37.8}),
    "XYZ-IBD": MappingProxyType({"easy": 72.9, "medium": 48.8}),
})
