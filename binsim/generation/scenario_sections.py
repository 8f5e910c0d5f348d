"""The sections of a scenario: its objects, where they are placed, the camera, the physics
acceptance and the PRENCH metadata (frozen dataclasses with validated fields).

:class:`binsim.generation.scenario.Scenario` composes them with the lighting
(:class:`binsim.generation.lighting.LightingConfig`) and the sensor choice, and
:func:`binsim.generation.scenario.scenario_from_dict` reads them from YAML.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from binsim.eval.params import PRENCH_DIFFICULTIES, PRENCH_OVERLAP_DEFAULT, PRENCH_OVERLAPS
from binsim.io.config_reader import one_of, setting, span


@dataclass(frozen=True)
class InstanceCounts:
    """How many copies of one target object a scene holds.

    Attributes
    ----------
    span : (int, int)
        Smallest and largest count; the count is uniform over it when ``distribution`` is None.
    distribution : tuple of (int, float) or None
        (count, probability) pairs the count is drawn from (probabilities sum to 1).
    """

    span: tuple[int, int]
    distribution: tuple[tuple[int, float], ...] | None = None

    def draw(self, rng: np.random.Generator) -> int:
        """One count, from ``rng`` (one ``integers`` draw for a span, one ``choice`` for a distribution)."""
        if self.distribution is None:
            return int(rng.integers(self.span[0], self.span[1] + 1))
        return int(rng.choice([v for v, _ in self.distribution], p=[w for _, w in self.distribution]))

    def to_data(self) -> list[int] | dict[str, list]:
        """The YAML form: ``[min, max]`` or ``{values: [...], weights: [...]}``."""
        if self.distribution is None:
            return list(self.span)
        return {"values": [v for v, _ in self.distribution], "weights": [w for _, w in self.distribution]}


@dataclass(frozen=True)
class ObjectConfig:
    """One object of the dataset (one BOP obj_id).

    Attributes
    ----------
    family : str
        Recipe name (``binsim assets list``).
    params : mapping name -> value
        Fixed parameters (SI units); the rest are drawn once per dataset from the scenario seed.
    instances : InstanceCounts or None
        This object's instance counts when it is a target; None: the scenario's ``instances``.
        (Bulky parts fill a tote with fewer copies than small ones.)
    """

    family: str
    params: Mapping[str, float] = field(default_factory=dict)
    instances: InstanceCounts | None = None


@dataclass(frozen=True)
class PlacementConfig:
    """Where instances go.

    Attributes
    ----------
    mode : {"bin", "table"}
        ``bin``: dropped into a tote; ``table``: dropped onto a plane from a low height over an
        area of ``inner_size_m`` (no walls).
    inner_size_m : (2,) floats
        Inner length and width of the bin (or the drop area on the table), metres.
    wall_height_m, wall_thickness_m : float
        Bin wall size, metres.
    distractors : (int, int)
        Range of single instances of other families added to each scene (not annotated as
        targets); most useful in ``table`` mode (IC-MI-like).
    distractor_families : tuple of str
        Families the distractors are drawn from (default: every family not among the objects).
    release : {"spread", "heap"}
        How instances enter a bin (``binsim.generation.physics.release_plan``). ``spread``: each
        batch into the lowest spots over the whole floor (one even layer after another).
        ``heap``: smaller batches into the lowest spots of a drop zone over the floor's centre,
        the way a bin is filled from a chute: the pile heaps up in the middle and spills
        towards the walls. Only in ``bin`` mode.
    drop_zone_fraction : float
        ``heap`` only: length and width of the drop zone as a fraction of the bin's inner
        length and width (the zone is centred; its spots rise with the pile).
    table_pose : {"drop", "standing"}
        ``table`` mode only. ``drop``: uniformly random orientations dropped from a low height.
        ``standing``: each object starts in one of its stable resting poses (drawn by their
        quasi-static probability, ``binsim.generation.physics.stable_poses``) on
        non-overlapping footprints, then settles briefly.
    yaw_spread_deg : float
        ``standing`` only: the turn of each object about the vertical is uniform in
        [-yaw_spread_deg / 2, +yaw_spread_deg / 2] (360: any heading), degrees.
    upright_fraction : float
        ``standing`` only: the fraction of objects set on their base (the stable face nearest
        the model's -z) as a person sets things down; the others rest on a drawn stable face.
    """

    mode: str = one_of("bin", ("bin", "table"))
    inner_size_m: tuple[float, float] = (0.4, 0.3)
    wall_height_m: float = setting(0.12, low=0.0, high=1.0, unit="m")
    wall_thickness_m: float = setting(0.01, low=0.002, high=0.1, unit="m")
    distractors: tuple[int, int] = span((0, 0), low=0, high=100, integer=True)
    distractor_families: tuple[str, ...] = ()
    release: str = one_of("spread", ("spread", "heap"))
    drop_zone_fraction: float = setting(0.4, low=0.05, high=1.0)
    table_pose: str = one_of("drop", ("drop", "standing"))
    yaw_spread_deg: float = setting(360.0, low=0.0, high=360.0, unit="deg")
    upright_fraction: float = setting(0.0, low=0.0, high=1.0)


@dataclass(frozen=True)
class CameraConfig:
    """The camera looking into the scene.

    Attributes
    ----------
    resolution : (width, height) pixels
    fx, fy, cx, cy : float, pixels
        Pinhole intrinsics; cx, cy default to the image centre ((W - 1) / 2, (H - 1) / 2).
        A loaded scenario fills all of them from its sensor preset unless given (module
        docstring).
    distance_m : (float, float)
        Range of the distance from the camera to the look-at point, metres.
    elevation_deg : (float, float)
        Range of the angle between the viewing ray and the floor plane (90 = straight down).
    azimuth_deg : (float, float)
        Range of the azimuth of the camera about the vertical axis.
    target_jitter_m : float
        The look-at point is the bin floor centre plus a uniform jitter of this half-width.
    """

    resolution: tuple[int, int] = (640, 480)
    fx: float = setting(550.0, low=10.0, high=1e5, unit="px")
    fy: float = setting(550.0, low=10.0, high=1e5, unit="px")
    cx: float | None = None
    cy: float | None = None
    distance_m: tuple[float, float] = span((0.7, 0.9), low=0.1, high=10.0, unit="m")
    elevation_deg: tuple[float, float] = span((65.0, 90.0), low=10.0, high=90.0, unit="deg")
    azimuth_deg: tuple[float, float] = span((0.0, 360.0), low=-360.0, high=720.0, unit="deg")
    target_jitter_m: float = setting(0.02, low=0.0, high=1.0, unit="m")

    @property
    def principal_point(self) -> tuple[float, float]:
        """(cx, cy) in pixels, defaults resolved."""
        w, h = self.resolution
        return (
            (w - 1) / 2.0 if self.cx is None else self.cx,
            (h - 1) / 2.0 if self.cy is None else self.cy,
        )


@dataclass(frozen=True)
class PhysicsConfig:
    """Drop-and-settle settings (see ``binsim.generation.physics.settle``).

    Attributes
    ----------
    timestep_s : float
    max_time_s : float
        Simulated settle allowance after the last batch is released; a drop's cap adds one
        release interval per batch and the rest checks (``binsim.generation.physics.settle.simulated_time_cap_s``).
        A pile not at rest by then counts as a failure and is retried from a derived seed.
    settle_linear_mps, settle_angular_radps : float
        Speed thresholds below which every body must stay for ``settle_window_s`` before the
        rest check (``binsim.generation.physics.pile_checks``).
    settle_window_s : float
    max_attempts : int
        Attempts per seed before the scene is replaced by a re-seeded stand-in
        (``binsim.generation.pipeline.settle_scene``).
    """

    timestep_s: float = setting(0.004, low=1e-4, high=0.01, unit="s")
    max_time_s: float = setting(6.0, low=0.1, high=120.0, unit="s")
    settle_linear_mps: float = setting(0.01, low=1e-5, high=1.0, unit="m/s")
    settle_angular_radps: float = setting(0.1, low=1e-4, high=10.0, unit="rad/s")
    settle_window_s: float = setting(0.2, low=0.0, high=10.0, unit="s")
    max_attempts: int = setting(4, low=1, high=50, integer=True)


#: How far from 1 the fractions of a PRENCH mix may sum (published percentages are rounded); they are normalised.
MIX_SUM_TOLERANCE = 0.01


@dataclass(frozen=True)
class PrenchConfig:
    """The PRENCH metadata of the scenes, and the difficulty mix they should reach.

    Attributes
    ----------
    overlap : {"symmetric", "plain"}
        Overlap definition of the difficulty (``binsim.eval.prench``).
    mix : (3,) floats or None
        Fractions of anchor -> instance pairs to aim at, easy / medium / hard (normalised to
        sum 1); None builds each scene once (``binsim.generation.prench_mix``).
    candidates : int
        With ``mix``: candidate scenes built per written scene.
    """

    overlap: str = one_of(PRENCH_OVERLAP_DEFAULT, PRENCH_OVERLAPS)
    mix: tuple[float, float, float] | None = None
    candidates: int = setting(4, low=2, high=64, integer=True)

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form; ``mix`` and ``candidates`` only when a mix is asked for."""
        if self.mix is None:
            return {"overlap": self.overlap}
        return {"overlap": self.overlap, "mix": dict(zip(PRENCH_DIFFICULTIES, self.mix)),
                "candidates": self.candidates}
