"""Cereal box: a thin cardboard box whose large front and back faces bulge out a little.

A box ``width_ratio * height`` (x) by ``depth`` (y) by ``height`` (z) is subdivided and its
points pushed out along y by ``bulge * g(x, z)`` with g = sqrt((1 - s^2)(1 - t^2)) in normalised
face coordinates s, t in [-1, 1]: zero on the edges, largest at the face centre. As the
geometric mean of two concave functions g is concave, so the bulged box stays convex (one hull
for collision). The label is laid out on the six faces through the box UV atlas.

Symmetry: the box and the bulge are symmetric under the three 180-degree turns about the
x, y and z axes through the centre (the group D2, 4 transforms with the identity); quarter
turns are excluded because the sides differ. A plain box (``label_richness = 0``) declares
those three; a label breaks them.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from assets_procedural.asset import Symmetries
from assets_procedural.geometry import box, extent_m, rigid, rotation_matrix
from assets_procedural.materials import LABEL_STOCKS
from assets_procedural.params import ParamSpec
from assets_procedural.recipe import Recipe, finish_visual
from assets_procedural.texture import box_label

PARAMS = (
    ParamSpec("height", 0.2, 0.3, 0.28, "m", "height of the box (z)"),
    ParamSpec("width_ratio", 0.55, 0.85, 0.7, "1", "width of the front face (x) / height"),
    ParamSpec("depth", 0.045, 0.09, 0.065, "m", "depth of the box (y), before the bulge"),
    ParamSpec("bulge", 0.0, 0.006, 0.003, "m", "outward bulge at the centre of the front and back faces"),
    ParamSpec("label_richness", 0.0, 1.0, 1.0, "1", "label structure: 0 plain (three half-turn symmetries), 1 busy"),
)

#: Subdivisions of each box edge, so that the bulge is resolved.
_REFINE = 16


def make_visual(params: Mapping[str, float], rng: np.random.Generator):
    h, d, bulge = params["height"], params["depth"], params["bulge"]
    w = h * params["width_ratio"]

    def push(points: np.ndarray) -> np.ndarray:
        points = np.array(points, dtype=np.float64)
        s = np.clip(2.0 * points[:, 0] / w, -1.0, 1.0)
        t = np.clip(2.0 * points[:, 2] / h, -1.0, 1.0)
        g = np.sqrt((1.0 - s * s) * (1.0 - t * t))
        points[:, 1] *= 1.0 + (2.0 * bulge / d) * g
        return points

    solid = box((w, d, h)).refine(_REFINE).warp_batch(push)

    richness = params["label_richness"]
    texture = box_label(rng, richness=richness, extent_m=extent_m(solid))
    half_turns = tuple(rigid(rotation_matrix(axis, np.pi)) for axis in np.eye(3))
    symmetries = Symmetries(discrete=half_turns) if richness == 0.0 else Symmetries()
    return finish_visual(solid, uv="box", material=LABEL_STOCKS["matte_board"], texture_rgb=texture, symmetries=symmetries)


RECIPE = Recipe(
    name="cereal_box",
    textured=True,
    params=PARAMS,
    collision="hull",
    make_visual=make_visual,
    doc="cardboard box with bulged front and back, label on every face; D2 (3 half-turns) when plain",
)
