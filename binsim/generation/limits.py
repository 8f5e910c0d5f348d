"""Size limits of binsim's inputs, in one place, and the memory a scene needs against what the
machine has.

The limits are checked where a file or option is read, by the reader of that file
(scenario: :mod:`binsim.generation.scenario`; sweep: :mod:`binsim.study.spec`; ``--scenes``:
the commands), and the messages name the file and the field. The limits of prose's own
inputs (instances per frame, its count options) are prose's (:mod:`prose.limits`).

Memory:

Generation holds every view of a scene until the scene is written, and renders and simulates
the sensor of one view at a time through float64 stages. Measured peak RSS of one-scene
``generate_dataset`` runs (10 instances; 640 x 480 to 2560 x 1920, 1 and 3 views): about
300 MB fixed, 180 bytes per pixel for the first view and 33 for each further one; so:

    bytes = FIXED + pixels x (WORKING + views x (HELD + instances))

(8192 x 8192 with 20 instances and one view: 12.7 GB, as the reliability survey found.) A
scenario with a PRENCH mix target holds two candidate scenes' views at a time
(``binsim.generation.prench_mix``; counted twice by construction, not measured).
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

from binsim.io.config_reader import ConfigError

if TYPE_CHECKING:  # the scenario reader imports the limits below
    from binsim.generation.scenario import Scenario

#: Instances of one object in a scene (a scenario's ``instances``).
MAX_INSTANCES = 200
#: Width and height of a camera image, pixels (a scenario's ``camera.resolution``).
RESOLUTION_PX = (16, 8192)
#: Views of one scene (a scenario's ``images_per_scene``).
MAX_IMAGES_PER_SCENE = 1000
#: Scenes of a dataset or of a sweep point (``--scenes``, a sweep's ``scenes`` and its axis values).
MAX_SCENES = 100_000
#: Points a sweep expands into (the product of its axes' lengths in grid mode).
MAX_SWEEP_POINTS = 1000
#: Fraction of a sensor's native resolution the sensor commands render at (``--scale``).
SENSOR_SCALE = (0.05, 1.0)
#: Frames per condition of ``binsim sensors check`` (``--frames``).
SENSOR_CHECK_FRAMES = (1, 1000)


def check_option(option: str, value: float, bounds: tuple[float, float]) -> None:
    """Refuse a command-line ``option`` whose ``value`` lies outside ``bounds`` = (low, high).

    Raises
    ------
    ConfigError
        Naming the option, the bounds and the value.
    """
    low, high = bounds
    if not low <= value <= high:
        raise ConfigError(f"{option} must be between {low:g} and {high:g}; got {value!r}")


#: Bytes that do not grow with the image: interpreter, assets, physics model, GL context.
FIXED_BYTES = 300 * 2**20
#: Bytes per pixel of the view being rendered and passed through the sensor stages.
WORKING_BYTES_PER_PX = 150
#: Bytes per pixel of a view kept until its scene is written (rgb, depth, ideal depth, ids).
HELD_BYTES_PER_PX = 20
#: Bytes per pixel and instance of a kept view (one bool amodal mask per instance).
MASK_BYTES_PER_PX = 1


def scene_memory_bytes(scenario: "Scenario") -> int:
    """Estimated peak memory of generating one scene of ``scenario``, bytes (module docstring)."""
    width, height = scenario.camera.resolution
    instances = scenario.max_instances_per_target * scenario.targets_per_scene[1] + scenario.placement.distractors[1]
    held_scenes = 1 if scenario.prench.mix is None else 2
    per_px = WORKING_BYTES_PER_PX + held_scenes * scenario.images_per_scene * (
        HELD_BYTES_PER_PX + MASK_BYTES_PER_PX * instances)
    return FIXED_BYTES + width * height * per_px


def machine_memory_bytes() -> int:
    """Physical memory of this machine, bytes."""
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def check_scene_memory(scenario: "Scenario", *, workers: int, available_bytes: int | None = None) -> None:
    """Refuse a scenario whose scenes, ``workers`` at a time, need more memory than the machine has.

    Raises
    ------
    ConfigError
        Naming the file, camera.resolution and images_per_scene with the estimate.
    """
    available = machine_memory_bytes() if available_bytes is None else available_bytes
    need = scene_memory_bytes(scenario) * workers
    if need > available:
        width, height = scenario.camera.resolution
        raise ConfigError(
            f"{scenario.source}: camera.resolution = [{width}, {height}] with images_per_scene = "
            f"{scenario.images_per_scene} needs about {need / 2**30:.1f} GB for {workers} worker(s); this machine has "
            f"{available / 2**30:.1f} GB: lower the resolution, images_per_scene or --workers"
        )
