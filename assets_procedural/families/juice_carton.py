"""Juice carton: a brick-shaped carton with a slanted top panel and an off-centre screw cap.

The carton is a prism along x whose (y, z) section is a trapezoid: the back edge (-y) stands
``height`` tall and the top panel slopes down to the front by ``top_slope``. The screw cap (a
pour-spout flange plus a cap with a rounded top edge, both solids of revolution) stands normal
to the slanted panel, centred on it in y and shifted towards +x by ``cap_offset``.

Symmetry: none. The slanted panel rules out every rotation of the box except the identity (the
180-degree turn about z would put the low edge at the back, the other half-turns turn the
carton over), and the off-centre cap would break the remaining ones anyway.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from assets_procedural.asset import Symmetries
from assets_procedural.geometry import extent_m, extrude, revolve, rigid, rotation_matrix, transformed
from assets_procedural.materials import LABEL_STOCKS
from assets_procedural.params import ParamSpec
from assets_procedural.recipe import Recipe, finish_visual
from assets_procedural.texture import box_label

PARAMS = (
    ParamSpec("width", 0.065, 0.1, 0.09, "m", "carton width along x (the cap is shifted along it)"),
    ParamSpec("depth", 0.045, 0.065, 0.058, "m", "carton depth along y"),
    ParamSpec("height", 0.12, 0.24, 0.2, "m", "height of the back edge"),
    ParamSpec(
        "top_slope", np.radians(10.0), np.radians(30.0), np.radians(20.0), "rad", "slope of the top panel, down towards +y"
    ),
    ParamSpec("cap_radius", 0.01, 0.014, 0.012, "m", "outer radius of the screw cap"),
    ParamSpec("cap_height", 0.01, 0.018, 0.014, "m", "height of the cap above the panel"),
    ParamSpec("cap_offset", 0.5, 1.0, 0.8, "1", "cap centre shift towards +x, as a fraction of the room on the panel"),
    ParamSpec("label_richness", 0.0, 1.0, 1.0, "1", "label structure: 0 plain, 1 busy (no symmetry either way)"),
)

#: (x, y, z) <- (section u, section v, extrusion w): turns a prism extruded along z into one along x.
_ALONG_X = rigid(np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]))


def make_visual(params: Mapping[str, float], rng: np.random.Generator):
    w, d, h = params["width"], params["depth"], params["height"]
    alpha = params["top_slope"]
    drop = d * np.tan(alpha)
    section = [(-0.5 * d, 0.0), (0.5 * d, 0.0), (0.5 * d, h - drop), (-0.5 * d, h)]
    body = transformed(extrude(section, w), rigid(None, (-0.5 * w, 0.0, 0.0)) @ _ALONG_X)

    r_cap, cap_h = params["cap_radius"], params["cap_height"]
    r_flange = r_cap + 0.003
    sink = 0.003
    cap = revolve(
        [
            (0.0, -sink),
            (r_flange, -sink),
            (r_flange, 0.0015),
            (r_cap, 0.0015),
            (r_cap, cap_h - 0.0015),
            (r_cap - 0.0015, cap_h),
            (0.0, cap_h),
        ],
        segments=48,
    )
    room = 0.5 * w - r_flange - 0.004
    centre = (params["cap_offset"] * room, 0.0, h - 0.5 * drop)
    place_cap = rigid(rotation_matrix((1.0, 0.0, 0.0), -alpha), centre)
    cap = transformed(cap, place_cap)
    solid = body + cap
    # Collision: the brick (convex), the spout flange disc and the cap (both convex revolves).
    flange = revolve([(0.0, -sink), (r_flange, -sink), (r_flange, 0.0015), (0.0, 0.0015)], segments=48)
    cap_top = revolve(
        [(0.0, 0.0), (r_cap, 0.0), (r_cap, cap_h - 0.0015), (r_cap - 0.0015, cap_h), (0.0, cap_h)], segments=48
    )
    parts = [body, transformed(flange, place_cap), transformed(cap_top, place_cap)]

    texture = box_label(rng, richness=params["label_richness"], extent_m=extent_m(solid))
    return finish_visual(
        solid, uv="box", material=LABEL_STOCKS["coated_board"], texture_rgb=texture, symmetries=Symmetries(), convex_parts=parts
    )


RECIPE = Recipe(
    name="juice_carton",
    textured=True,
    params=PARAMS,
    collision="coacd",
    make_visual=make_visual,
    doc="brick carton with slanted top and off-centre screw cap, label; no symmetry",
)
