"""Material tables: reflectance presets for label stock and for metal finishes."""

from __future__ import annotations

import numpy as np

from assets_procedural.asset import Material

#: What a printed label is printed on (white base under the texture): from matte paper board to
#: varnished metal. Roughness and specular set the highlight the renderers draw and the
#: sensors' dropout on shiny packaging.
LABEL_STOCKS = {
    "matte_board": Material(albedo_rgb=(1.0, 1.0, 1.0), metallic=0.0, roughness=0.8, specular=0.15),  # cereal box
    "coated_board": Material(albedo_rgb=(1.0, 1.0, 1.0), metallic=0.0, roughness=0.5, specular=0.35),  # drink cartons
    "glossy_plastic": Material(albedo_rgb=(1.0, 1.0, 1.0), metallic=0.0, roughness=0.3, specular=0.55),  # bottles
    "glazed_ceramic": Material(albedo_rgb=(1.0, 1.0, 1.0), metallic=0.0, roughness=0.15, specular=0.7),  # cups
    "printed_aluminium": Material(albedo_rgb=(1.0, 1.0, 1.0), metallic=0.4, roughness=0.25, specular=0.75),  # cans
}

#: Metal finishes of industrial parts: (albedo_rgb, metallic, roughness range, specular).
METAL_FINISHES = {
    "machined_steel": ((0.62, 0.63, 0.65), 1.0, (0.15, 0.35), 0.9),
    "zinc_plated": ((0.74, 0.75, 0.78), 1.0, (0.2, 0.45), 0.8),
    "aluminium": ((0.80, 0.81, 0.83), 1.0, (0.25, 0.5), 0.7),
    "brass": ((0.78, 0.64, 0.36), 1.0, (0.2, 0.4), 0.85),
    "black_oxide": ((0.12, 0.12, 0.13), 1.0, (0.35, 0.6), 0.5),
}


def metal_material(rng: np.random.Generator, *, finishes: tuple[str, ...] = tuple(METAL_FINISHES)) -> Material:
    """Draw one of ``finishes`` and a roughness inside its range."""
    name = finishes[int(rng.integers(len(finishes)))]
    albedo, metallic, (r_lo, r_hi), specular = METAL_FINISHES[name]
    return Material(albedo_rgb=albedo, metallic=metallic, roughness=float(rng.uniform(r_lo, r_hi)), specular=specular)
