"""Soda can: a drawn aluminium can with a necked top and a domed, recessed base, wrapped label.

Geometry is a solid of revolution about z, so a plain can (``label_richness = 0``) is
continuously symmetric about z (BOP continuous axis); the label breaks every symmetry.
Mid-plane flips are not symmetries (the neck is only at the top).
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from assets_procedural.asset import ContinuousSymmetry, Symmetries
from assets_procedural.geometry import revolve
from assets_procedural.materials import LABEL_STOCKS
from assets_procedural.params import ParamSpec
from assets_procedural.recipe import Recipe, finish_visual
from assets_procedural.texture import wrap_label, wrap_uv

PARAMS = (
    ParamSpec("radius", 0.026, 0.04, 0.033, "m", "outer radius of the body"),
    ParamSpec("height", 0.08, 0.17, 0.122, "m", "overall height"),
    ParamSpec("neck_fraction", 0.7, 0.9, 0.82, "1", "top lid radius as a fraction of the body radius"),
    ParamSpec("label_richness", 0.0, 1.0, 1.0, "1", "label structure: 0 plain (symmetric), 1 busy"),
)


def make_visual(params: Mapping[str, float], rng: np.random.Generator):
    r, h = params["radius"], params["height"]
    r_top = r * params["neck_fraction"]
    neck = 0.1 * h
    dome = 0.06 * h
    profile = [
        (0.0, dome),
        (0.78 * r, 0.0),
        (0.92 * r, 0.0),
        (r, 0.04 * h),
        (r, h - neck),
        (r_top, h - 0.015 * h),
        (r_top, h),
        (0.0, h - 0.02 * h),
    ]
    solid = revolve(profile)
    richness = params["label_richness"]
    texture = wrap_label(rng, richness=richness, aspect=2.0 * np.pi * r / h)
    symmetries = Symmetries(
        continuous=(ContinuousSymmetry(axis=np.array([0.0, 0.0, 1.0]), offset_m=np.zeros(3)),)
    ) if richness == 0.0 else Symmetries()
    label_v, plain_v = wrap_uv(texture)
    return finish_visual(
        solid, uv="cylindrical", material=LABEL_STOCKS["printed_aluminium"], texture_rgb=texture, symmetries=symmetries,
        label_v=label_v, plain_v=plain_v,
    )


RECIPE = Recipe(
    name="soda_can",
    textured=True,
    params=PARAMS,
    collision="hull",
    make_visual=make_visual,
    doc="drawn aluminium can with label; continuous z symmetry only when plain",
)
