"""Scene lighting: presets as data, per-view randomisation from an explicit Generator.

A scenario's ``lighting`` section picks presets (one is drawn per view) and scales them::

    lighting:
      presets: [overhead_lamp, window, ring_light]   # see PRESETS
      intensity: [0.8, 1.2]          # factor on every lamp's intensity
      colour_temperature_k: [3000, 6500]   # optional: replaces every lamp's own range
      ambient: [0.05, 0.2]           # optional: replaces the preset's ambient range
      shadows: true                  # lamps that cast shadows do so (renderer permitting)

A preset is a tuple of :class:`Lamp` specifications: directional lights or spot lights,
anchored in the world (their direction drawn as elevation / azimuth ranges towards the scene
centre) or at the camera (a ring light around the lens). :func:`sample_lighting` draws one
view's :class:`~binsim.generation.render.base.Lighting` (world-frame lights with RGB colours from
colour temperatures) from a ``numpy.random.Generator``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from assets_procedural.asset import readonly
from binsim.io.messages import shorten, warn

if TYPE_CHECKING:
    from binsim.generation.camera import Camera


@dataclass(frozen=True, eq=False)
class Light:
    """One light of a view, world frame.

    Attributes
    ----------
    direction : (3,) float64
        Unit vector from the light into the scene (a spot light's axis).
    diffuse : float
        Intensity, 0-1 in MuJoCo's units (the pyrender backend scales it to its own).
    specular : float
        Strength of the highlights it makes, 0-1.
    colour_rgb : (3,) floats in [0, 1]
        Light colour (brightest channel 1 for a colour temperature).
    position_m : (3,) float64 or None
        Position of a spot light, world metres; None for a directional light.
    cutoff_deg : float
        Half-angle of a spot light's cone, degrees.
    shadows : bool
        Whether it casts shadows (where the renderer supports them).
    """

    direction: np.ndarray
    diffuse: float
    specular: float = 0.3
    colour_rgb: tuple[float, float, float] = (1.0, 1.0, 1.0)
    position_m: np.ndarray | None = None
    cutoff_deg: float = 45.0
    shadows: bool = False

    def __post_init__(self) -> None:
        direction = np.asarray(self.direction, dtype=np.float64).reshape(3)
        norm = np.linalg.norm(direction)
        if not np.isfinite(norm) or norm < 1e-12:
            raise ValueError(f"light direction must be a non-zero 3-vector; got {shorten(self.direction)}")
        object.__setattr__(self, "direction", readonly(direction / norm))
        if self.position_m is not None:
            object.__setattr__(self, "position_m", readonly(np.asarray(self.position_m, dtype=np.float64).reshape(3)))
        if len(self.colour_rgb) != 3 or not all(0.0 <= c <= 1.0 for c in self.colour_rgb):
            raise ValueError(f"colour_rgb must be 3 values in [0, 1]; got {shorten(self.colour_rgb)}")
        object.__setattr__(self, "colour_rgb", tuple(float(c) for c in self.colour_rgb))

    @property
    def is_spot(self) -> bool:
        return self.position_m is not None


@dataclass(frozen=True)
class Lighting:
    """Lights of one view plus an ambient term (0-1)."""

    lights: tuple[Light, ...]
    ambient: float


@dataclass(frozen=True)
class Lamp:
    """One light of a preset. Ranges are (min, max), drawn uniformly per view.

    Attributes
    ----------
    kind : {"directional", "spot"}
    anchor : {"world", "camera"}
        ``world``: the light comes from ``elevation_deg`` above the horizon at ``azimuth_deg``
        (world frame) towards the scene centre; ``camera``: it sits at the camera and points
        along its view (ring light, camera-side fill).
    elevation_deg, azimuth_deg : (float, float), degrees
    distance_m : (float, float), metres
        Spot lights: distance from the scene centre (``world``) or ignored (``camera``).
    intensity : (float, float)
        Diffuse intensity (0-1 in MuJoCo's units; the renderers map it to their own).
    colour_temperature_k : (float, float), kelvin
    specular : float
        Strength of the highlights the lamp makes (0-1).
    cutoff_deg : float
        Half-angle of a spot light's cone, degrees.
    shadows : bool
        Whether the lamp casts shadows (when the scenario allows shadows).
    count : (int, int)
        How many such lamps (each drawn independently).
    """

    kind: str
    anchor: str
    elevation_deg: tuple[float, float] = (90.0, 90.0)
    azimuth_deg: tuple[float, float] = (0.0, 360.0)
    distance_m: tuple[float, float] = (1.5, 1.5)
    intensity: tuple[float, float] = (0.5, 0.5)
    colour_temperature_k: tuple[float, float] = (6500.0, 6500.0)
    specular: float = 0.3
    cutoff_deg: float = 45.0
    shadows: bool = False
    count: tuple[int, int] = (1, 1)


@dataclass(frozen=True)
class Preset:
    """Lamps of a lighting situation and its ambient range."""

    lamps: tuple[Lamp, ...]
    ambient: tuple[float, float]
    doc: str


#: The lighting situations a scenario can name.
PRESETS = {
    "overhead_lamp": Preset(
        lamps=(
            Lamp("spot", "world", elevation_deg=(65.0, 90.0), distance_m=(1.2, 2.0), intensity=(0.7, 0.95),
                 colour_temperature_k=(2800.0, 4500.0), specular=0.5, cutoff_deg=40.0, shadows=True),
            Lamp("directional", "camera", intensity=(0.1, 0.2), colour_temperature_k=(4000.0, 5000.0), specular=0.1),
        ),
        ambient=(0.08, 0.18),
        doc="a ceiling lamp above the bin (warm to neutral), hard shadows, a weak camera-side fill",
    ),
    "window": Preset(
        lamps=(
            Lamp("directional", "world", elevation_deg=(20.0, 45.0), intensity=(1.0, 1.4),
                 colour_temperature_k=(5000.0, 7500.0), specular=0.6, shadows=True),
            Lamp("directional", "world", elevation_deg=(70.0, 90.0), intensity=(0.1, 0.25),
                 colour_temperature_k=(8000.0, 11000.0), specular=0.05),
        ),
        ambient=(0.15, 0.3),
        doc="low daylight from one side through a window (long shadows) plus blue sky light from above",
    ),
    "ring_light": Preset(
        lamps=(
            Lamp("spot", "camera", intensity=(0.75, 0.95), colour_temperature_k=(5500.0, 6500.0), specular=0.8,
                 cutoff_deg=35.0),
        ),
        ambient=(0.04, 0.1),
        doc="the ring light around a structured-light sensor's lens: frontal, strong highlights, darker edges",
    ),
    "random": Preset(
        lamps=(
            Lamp("directional", "world", elevation_deg=(30.0, 90.0), intensity=(0.3, 0.7), count=(1, 3)),
            Lamp("directional", "camera", intensity=(0.25, 0.25), specular=0.1),
        ),
        ambient=(0.1, 0.3),
        doc="1-3 neutral directional lights within 60 deg of vertical and a camera-side fill, no shadows",
    ),
}


@dataclass(frozen=True)
class LightingConfig:
    """The ``lighting`` section of a scenario (module docstring).

    Attributes
    ----------
    presets : tuple of str
        Names from :data:`PRESETS`; one is drawn uniformly per view.
    intensity : (float, float)
        Range of a per-view factor on every lamp's intensity.
    colour_temperature_k : (float, float) or None
        Replaces every lamp's colour-temperature range (kelvin) when given.
    ambient : (float, float) or None
        Replaces the preset's ambient range when given.
    shadows : bool
        False turns every lamp's shadows off.
    """

    presets: tuple[str, ...] = ("overhead_lamp", "window", "ring_light")
    intensity: tuple[float, float] = (0.85, 1.15)
    colour_temperature_k: tuple[float, float] | None = None
    ambient: tuple[float, float] | None = None
    shadows: bool = True


#: Keys of the ``lighting`` section.
LIGHTING_KEYS = ("presets", "intensity", "colour_temperature_k", "ambient", "shadows")


def read_lighting(reader) -> LightingConfig:
    """Validate the ``lighting`` section through a ``binsim.generation.scenario.KeyReader`` (errors name file and key).

    An ``intensity`` range from 0 is accepted with a :class:`binsim.io.messages.BinsimWarning`:
    its views have every lamp off (black images without ambient light)."""
    presets = reader.raw("presets", list(LightingConfig.presets))
    if isinstance(presets, str):
        presets = [presets]
    if not isinstance(presets, (list, tuple)) or not presets:
        raise reader.error("presets", f"must be a non-empty list of preset names {sorted(PRESETS)}; got {shorten(presets)}")
    for name in presets:
        if name not in PRESETS:
            raise reader.error("presets", f"contains {shorten(name)}, not a preset; allowed: {sorted(PRESETS)}")
    shadows = reader.raw("shadows", True)
    if not isinstance(shadows, bool):
        raise reader.error("shadows", f"must be true or false; got {shorten(shadows)}")
    optional = {
        name: reader.range(name, None, low=low, high=high) if reader.raw(name) is not None else None
        for name, low, high in (("colour_temperature_k", 1500.0, 15000.0), ("ambient", 0.0, 1.0))
    }
    intensity = reader.range("intensity", list(LightingConfig.intensity), low=0.0, high=3.0)
    if intensity[0] == 0.0:
        lit = ("lit by the ambient light alone" if optional["ambient"] is None or optional["ambient"][1] > 0
               else "black (ambient 0 too)")
        every = "every view" if intensity[1] == 0.0 else "views drawn near 0"
        warn(f"{reader.source}: {reader.key('intensity')} = {list(intensity)} turns every lamp off in {every}: "
             f"those images are {lit}")
    return LightingConfig(presets=tuple(presets), intensity=intensity, shadows=shadows, **optional)


def colour_of_temperature(kelvin: float) -> np.ndarray:
    """(3,) float RGB in [0, 1] of a black body at ``kelvin`` (1000-40000 K), brightest channel 1.

    Tanner Helland's fit of the Planckian locus in sRGB (within a few per cent of the CIE
    values, plenty for light colours).
    """
    if not 1000.0 <= kelvin <= 40000.0:
        raise ValueError(f"colour temperature must be in [1000, 40000] K; got {shorten(kelvin)}")
    t = kelvin / 100.0
    red = 255.0 if t <= 66 else 329.698727446 * (t - 60) ** -0.1332047592
    green = 99.4708025861 * np.log(t) - 161.1195681661 if t <= 66 else 288.1221695283 * (t - 60) ** -0.0755148492
    blue = 255.0 if t >= 66 else (0.0 if t <= 19 else 138.5177312231 * np.log(t - 10) - 305.0447927307)
    rgb = np.clip(np.array([red, green, blue]), 0.0, 255.0)
    return rgb / rgb.max()


def sample_lighting(config: LightingConfig, camera: "Camera", target_m: np.ndarray, *, rng: np.random.Generator) -> Lighting:
    """One view's lights (world frame): a preset drawn from ``config.presets``, its ranges sampled.

    Parameters
    ----------
    config : LightingConfig
    camera : Camera
        The view (camera-anchored lamps sit at its centre and point along its optical axis).
    target_m : (3,) float
        Scene centre the world-anchored lamps aim at, world metres.
    rng : numpy.random.Generator
    """
    preset = PRESETS[config.presets[int(rng.integers(len(config.presets)))]]
    scale = rng.uniform(*config.intensity)
    target = np.asarray(target_m, dtype=np.float64)
    eye = camera.cam_to_world[:3, 3]
    lights = []
    for lamp in preset.lamps:
        for _ in range(int(rng.integers(lamp.count[0], lamp.count[1] + 1))):
            if lamp.anchor == "camera":
                position, direction = eye, camera.cam_to_world[:3, 2]  # along the optical axis
            else:
                e, a = np.radians(rng.uniform(*lamp.elevation_deg)), np.radians(rng.uniform(*lamp.azimuth_deg))
                towards_lamp = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
                position = target + rng.uniform(*lamp.distance_m) * towards_lamp
                direction = -towards_lamp
            kelvin = rng.uniform(*(config.colour_temperature_k or lamp.colour_temperature_k))
            lights.append(Light(
                direction=direction,
                diffuse=float(scale * rng.uniform(*lamp.intensity)),
                specular=lamp.specular,
                colour_rgb=tuple(colour_of_temperature(kelvin)),
                position_m=position if lamp.kind == "spot" else None,
                cutoff_deg=lamp.cutoff_deg,
                shadows=lamp.shadows and config.shadows,
            ))
    return Lighting(lights=tuple(lights), ambient=float(rng.uniform(*(config.ambient or preset.ambient))))
