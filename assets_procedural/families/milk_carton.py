"""Milk carton: a square-based gable-top carton with the sealed fin along the ridge.

The carton is one prism along x whose (y, z) section is the square body, the two roof panels
rising to a ridge at y = 0 and the fin (``fin_thickness`` thick, ``fin_height`` above the
ridge) on top; being one extrusion, the fin runs flush with the gable ends.

Symmetry: the section is mirror-symmetric in y and the prism in x, so the 180-degree turn about
the vertical (z) axis maps the carton onto itself; the other half-turns turn it upside down,
and a quarter turn swaps the roof panels with the gable ends. A plain carton
(``label_richness = 0``) therefore declares that one turn; a label breaks it.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from assets_procedural.asset import Symmetries
from assets_procedural.geometry import extent_m, extrude, rigid, rotational_symmetries, transformed
from assets_procedural.materials import LABEL_STOCKS
from assets_procedural.params import ParamSpec
from assets_procedural.recipe import Recipe, finish_visual
from assets_procedural.texture import box_label

PARAMS = (
    ParamSpec("side", 0.06, 0.1, 0.07, "m", "side of the square base"),
    ParamSpec("body_height", 0.1, 0.2, 0.19, "m", "height of the vertical walls"),
    ParamSpec("gable_ratio", 0.3, 0.5, 0.4, "1", "roof height (eaves to ridge) / side"),
    ParamSpec("fin_height", 0.008, 0.016, 0.012, "m", "height of the sealed fin above the ridge"),
    ParamSpec("fin_thickness", 0.003, 0.005, 0.004, "m", "thickness of the fin"),
    ParamSpec("label_richness", 0.0, 1.0, 1.0, "1", "label structure: 0 plain (one half-turn symmetry), 1 busy"),
)

#: (x, y, z) <- (section u, section v, extrusion w): turns a prism extruded along z into one along x.
_ALONG_X = rigid(np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]))


def make_visual(params: Mapping[str, float], rng: np.random.Generator):
    a, h = params["side"], params["body_height"]
    g = params["gable_ratio"] * a
    t, f = params["fin_thickness"], params["fin_height"]
    z_fin_foot = h + g * (1.0 - t / a)  # where the roof panels meet the fin sides
    section = [
        (-0.5 * a, 0.0),
        (0.5 * a, 0.0),
        (0.5 * a, h),
        (0.5 * t, z_fin_foot),
        (0.5 * t, h + g + f),
        (-0.5 * t, h + g + f),
        (-0.5 * t, z_fin_foot),
        (-0.5 * a, h),
    ]
    place = rigid(None, (-0.5 * a, 0.0, 0.0)) @ _ALONG_X
    solid = transformed(extrude(section, a), place)
    # Collision: the body with its roof (the section without the fin is convex) and the fin,
    # which reaches 1 mm down into the roof.
    roof = section[:4] + section[6:]
    fin = [(-0.5 * t, z_fin_foot - 1e-3), (0.5 * t, z_fin_foot - 1e-3), (0.5 * t, h + g + f), (-0.5 * t, h + g + f)]
    parts = [transformed(extrude(roof, a), place), transformed(extrude(fin, a), place)]

    richness = params["label_richness"]
    texture = box_label(rng, richness=richness, extent_m=extent_m(solid))
    symmetries = (
        Symmetries(discrete=rotational_symmetries((0.0, 0.0, 1.0), 2)) if richness == 0.0 else Symmetries()
    )
    return finish_visual(
        solid, uv="box", material=LABEL_STOCKS["coated_board"], texture_rgb=texture, symmetries=symmetries, convex_parts=parts
    )


RECIPE = Recipe(
    name="milk_carton",
    textured=True,
    params=PARAMS,
    collision="coacd",
    make_visual=make_visual,
    doc="gable-top carton with ridge fin, label; 180-degree z turn only when plain",
)
