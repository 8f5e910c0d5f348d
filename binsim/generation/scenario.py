"""Scenario configuration: frozen dataclasses loaded from YAML and validated at load time.

A scenario says which objects exist in the dataset, how many instances of which go into a
scene, where they are placed (a bin or a table), how the camera looks at them, how the light
varies, and the seed. Every error names the file, the key path and the allowed values.

Example (``scenarios/quick.yaml``)::

    name: quick
    seed: 0
    objects:
      - family: hex_nut
    instances: [4, 6]
    placement: {mode: bin, inner_size_m: [0.3, 0.22], wall_height_m: 0.08}
    camera: {resolution: [320, 240], fx: 300, fy: 300, distance_m: [0.5, 0.6]}
    sensor: ideal                  # or {name: xyz_alm, overrides: {sigma_d_px: 0.4}}

Instance counts: ``instances: [min, max]`` (uniform) or a distribution
``instances: {values: [3, 10, 30], weights: [0.2, 0.5, 0.3]}``; an object entry may carry its
own ``instances`` (either form), which replaces the scenario's for that object. PRENCH metadata:
``prench: {overlap: symmetric}`` (or ``plain``; ``binsim.eval.prench``) and optionally a
difficulty mix to aim at, ``prench: {mix: {easy: 0.40, medium: 0.44, hard: 0.16},
candidates: 4}`` (``binsim.generation.prench_mix``: each written scene is chosen among
``candidates`` built ones).

Sensor and camera: ``sensor`` names a preset (``binsim sensors list``), optionally with
parameter overrides. The camera's resolution defaults to the preset's native one, and K to
the preset's K scaled to the chosen resolution (same field of view:
``binsim.generation.sensors.model.Intrinsics.scaled_to``); an explicit ``camera.fx``, ``fy``, ``cx`` or
``cy`` replaces that one value. The defaults are resolved at load time and recorded.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any, Mapping

import assets_procedural as ap
from assets_procedural.params import resolve_params
from binsim.eval.params import PRENCH_DIFFICULTIES
from binsim.generation.limits import MAX_IMAGES_PER_SCENE, MAX_INSTANCES, RESOLUTION_PX
from binsim.generation.lighting import LIGHTING_KEYS, LightingConfig, read_lighting
from binsim.generation.scenario_sections import (
    MIX_SUM_TOLERANCE, CameraConfig, InstanceCounts, ObjectConfig, PhysicsConfig,
    PlacementConfig, PrenchConfig,
)
from binsim.io.config_reader import ConfigError, KeyReader, field_default, one_of, read_settings, setting, span
from binsim.io.messages import shorten
from binsim.generation.sensors import SensorChoice, SensorParameterError, UnknownSensorError, get_sensor
from binsim.io.yaml_io import read_yaml

__all__ = ["CameraConfig", "ConfigError", "InstanceCounts", "KeyReader", "LightingConfig", "ObjectConfig", "PhysicsConfig",
           "PlacementConfig", "PrenchConfig", "Scenario", "load_scenario", "scenario_from_dict"]


@dataclass(frozen=True)
class Scenario:
    """A complete scene recipe. See the module docstring for the YAML form.

    Attributes
    ----------
    name : str
    seed : int
        Root seed; scene ``i`` uses streams derived from (seed, i) alone.
    objects : tuple of ObjectConfig
        The dataset's objects; obj_id = position + 1.
    targets_per_scene : (int, int)
        Range of how many different objects appear as multi-instance targets in one scene.
    object_draw : {"random", "balanced"}
        How a scene's target objects are chosen: ``random``, uniformly and independently per
        scene; ``balanced`` (one target per scene), every block of as many scenes as there are
        objects takes each object once, in a seeded order (:func:`balanced_target`), as real
        datasets record the same number of scenes per object. Over a few dozen scenes,
        ``random`` draws some objects several times and others never, and the objects differ
        in difficulty.
    instances : (int, int)
        Range of the instance count of each target object in a scene (with
        ``instance_distribution``: its smallest and largest value); an object's own
        ``ObjectConfig.instances`` replaces it (:meth:`counts_of`).
    instance_distribution : tuple of (int, float) or None
        (count, probability) pairs the instance count is drawn from; None: uniform over
        ``instances``.
    label_richness : float or None
        Overrides the label richness of every textured object (0 = plain, 1 = busy).
    images_per_scene : int
        Views rendered of each settled pile.
    placement, camera, lighting, physics, prench
    sensor : SensorChoice
        Sensor preset name and parameter overrides (``binsim.generation.sensors``).
    source : str
        Where the scenario came from (file path), for messages; not part of its identity.
    """

    name: str
    seed: int = setting(0, low=0, high=2**63 - 1, integer=True, required_in_code=True)
    objects: tuple[ObjectConfig, ...]
    targets_per_scene: tuple[int, int] = (1, 1)
    object_draw: str = one_of("random", ("random", "balanced"))
    instances: tuple[int, int] = span((5, 10), low=1, high=MAX_INSTANCES, integer=True)
    instance_distribution: tuple[tuple[int, float], ...] | None = None
    label_richness: float | None = setting(None, low=0.0, high=1.0)
    images_per_scene: int = setting(1, low=1, high=MAX_IMAGES_PER_SCENE, integer=True)
    placement: PlacementConfig = PlacementConfig()
    camera: CameraConfig = CameraConfig()
    lighting: LightingConfig = LightingConfig()
    physics: PhysicsConfig = PhysicsConfig()
    prench: PrenchConfig = PrenchConfig()
    sensor: SensorChoice = SensorChoice()
    source: str = field(default="<dict>", compare=False)

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form (what ``binsim_manifest.json`` records); round-trips through ``from_dict``."""
        data = asdict(self)
        data.pop("source")
        data["objects"] = [{"family": o.family, "params": dict(o.params),
                            **({} if o.instances is None else {"instances": o.instances.to_data()})}
                           for o in self.objects]
        for key in _RELEASE_KEYS:  # at their defaults, left out: older scenarios keep their fingerprints
            if data["placement"][key] == field_default(PlacementConfig, key):
                del data["placement"][key]
        if self.object_draw == field_default(Scenario, "object_draw"):
            del data["object_draw"]
        data["prench"] = self.prench.to_dict()
        if data.pop("instance_distribution") is not None:
            data["instances"] = InstanceCounts(self.instances, self.instance_distribution).to_data()
        return json.loads(json.dumps(data))

    def counts_of(self, obj_id: int) -> InstanceCounts:
        """The instance counts of target object ``obj_id`` (1-based): its own, else the scenario's."""
        own = self.objects[obj_id - 1].instances
        return own if own is not None else InstanceCounts(self.instances, self.instance_distribution)

    @property
    def max_instances_per_target(self) -> int:
        """The largest count any target object can be drawn with."""
        return max(self.counts_of(i + 1).span[1] for i in range(len(self.objects)))

    def fingerprint(self) -> str:
        """Hash of everything that determines the generated files (not the source path)."""
        return hashlib.sha256(json.dumps(self.to_dict(), sort_keys=True).encode()).hexdigest()[:16]

    def with_overrides(self, **changes: Any) -> "Scenario":
        """A copy with top-level fields replaced (validated again)."""
        data = self.to_dict()
        data.update(changes)
        return scenario_from_dict(data, source=self.source)


_TOP_KEYS = tuple(f.name for f in fields(Scenario) if f.name not in ("source", "instance_distribution"))
#: Placement fields added with the heap and standing releases (recorded only when not default).
_RELEASE_KEYS = ("release", "drop_zone_fraction", "table_pose", "yaw_spread_deg", "upright_fraction")


def scenario_from_dict(data: Mapping[str, Any], *, source: str = "<dict>") -> Scenario:
    """Validate a plain mapping (parsed YAML) into a :class:`Scenario`."""
    top = KeyReader(data, source, "", _TOP_KEYS)
    distribution = _instance_distribution(top, "instances")
    if distribution is not None:  # the range setting reads the distribution's span
        counts = [v for v, _ in distribution]
        top = KeyReader({**data, "instances": [min(counts), max(counts)]}, source, "", _TOP_KEYS)
    name = top.raw("name")
    if not isinstance(name, str) or not name:
        raise top.error("name", f"must be a non-empty string; got {shorten(name)}")
    objects = _objects(top)
    targets = top.range("targets_per_scene", list(field_default(Scenario, "targets_per_scene")), low=1,
                        high=len(objects), integer=True)
    sensor = _sensor(top)
    settings = read_settings(top, Scenario)
    if settings["object_draw"] == "balanced" and targets != (1, 1):
        raise top.error("object_draw", f"= balanced needs targets_per_scene: 1; got {list(targets)}")
    return Scenario(
        name=name,
        objects=objects,
        targets_per_scene=targets,
        instance_distribution=distribution,
        **settings,
        placement=_placement(top, objects),
        camera=_camera(top, sensor),
        lighting=read_lighting(top.child("lighting", LIGHTING_KEYS)),
        physics=_physics(top),
        prench=_prench(top),
        sensor=sensor,
        source=source,
    )


def _instance_distribution(reader: KeyReader, name: str) -> tuple[tuple[int, float], ...] | None:
    """``NAME: {values: [...], weights: [...]}`` as (count, probability) pairs; None for a range."""
    if not isinstance(reader.raw(name), Mapping):
        return None
    r = reader.child(name, ("values", "weights"))
    values, weights = r.raw("values"), r.raw("weights")
    if (not isinstance(values, list) or not values or len(set(map(str, values))) != len(values)
            or not all(isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= MAX_INSTANCES for v in values)):
        raise r.error("values", f"must be a non-empty list of distinct integers in [1, {MAX_INSTANCES}]; "
                                f"got {shorten(values)}")
    if (not isinstance(weights, list) or len(weights) != len(values)
            or not all(isinstance(w, (int, float)) and not isinstance(w, bool) and 0 <= w < float("inf")
                       for w in weights) or not sum(weights) > 0):
        raise r.error("weights", f"must be {len(values)} finite numbers >= 0 (one per value) with a positive sum; "
                                 f"got {shorten(weights)}")
    total = float(sum(weights))
    return tuple((int(v), float(w) / total) for v, w in zip(values, weights))


def _prench(top: KeyReader) -> PrenchConfig:
    r = top.child("prench", tuple(f.name for f in fields(PrenchConfig)))
    raw_mix = r.raw("mix")
    if raw_mix is None:
        if r.has("candidates"):
            raise r.error("candidates", "needs prench.mix (candidate scenes are built to choose among for a mix)")
        return PrenchConfig(**read_settings(r, PrenchConfig))
    m = r.child("mix", PRENCH_DIFFICULTIES)
    missing = [d for d in PRENCH_DIFFICULTIES if not m.has(d)]
    if missing:
        raise r.error("mix", f"must give every difficulty {list(PRENCH_DIFFICULTIES)}; missing {missing}")
    mix = tuple(m.number(d, None, low=0.0, high=1.0) for d in PRENCH_DIFFICULTIES)
    if abs(sum(mix) - 1.0) > MIX_SUM_TOLERANCE:
        raise r.error("mix", f"fractions must sum to 1 (within {MIX_SUM_TOLERANCE}); got {shorten(dict(raw_mix))} "
                             f"(sum {sum(mix):.6g})")
    return PrenchConfig(**read_settings(r, PrenchConfig), mix=tuple(round(f / sum(mix), 6) for f in mix))


def _objects(top: KeyReader) -> tuple[ObjectConfig, ...]:
    raw = top.raw("objects")
    if not isinstance(raw, list) or not raw:
        raise top.error("objects", f"must be a non-empty list of {{family, params}} mappings; got {shorten(raw)}")
    out = []
    for i, item in enumerate(raw):
        reader = KeyReader(item, top.source, f"objects[{i}]", ("family", "params", "instances"))
        family = reader.raw("family")
        if family not in ap.FAMILIES:
            raise reader.error("family", f"= {shorten(family)} is not a known family; allowed: {list(ap.FAMILIES)}")
        params = reader.raw("params", {}) or {}
        try:
            resolve_params(family, ap.recipe(family).params, params, None)
        except ap.ParamError as err:
            raise reader.error("params", f"is invalid: {err}") from None
        out.append(ObjectConfig(family=family, params=dict(sorted(params.items())), instances=_object_counts(reader)))
    return tuple(out)


def _object_counts(reader: KeyReader) -> InstanceCounts | None:
    """An object entry's own ``instances`` (a count, ``[min, max]`` or a distribution); None without one."""
    if not reader.has("instances"):
        return None
    distribution = _instance_distribution(reader, "instances")
    if distribution is not None:
        counts = [v for v, _ in distribution]
        return InstanceCounts((min(counts), max(counts)), distribution)
    return InstanceCounts(reader.range("instances", None, low=1, high=MAX_INSTANCES, integer=True))


def _placement(top: KeyReader, objects: tuple[ObjectConfig, ...]) -> PlacementConfig:
    r = top.child("placement", tuple(f.name for f in fields(PlacementConfig)))
    size = r.raw("inner_size_m", list(field_default(PlacementConfig, "inner_size_m")))
    if not (isinstance(size, (list, tuple)) and len(size) == 2 and all(isinstance(s, (int, float)) and 0.05 <= s <= 3.0 for s in size)):
        raise r.error("inner_size_m", f"must be [length, width] in metres within [0.05, 3.0]; got {shorten(size)}")
    families = tuple(r.raw("distractor_families", []) or [])
    for fam in families:
        if fam not in ap.FAMILIES:
            raise r.error("distractor_families", f"contains {shorten(fam)}, not a known family; allowed: {list(ap.FAMILIES)}")
    settings = read_settings(r, PlacementConfig)
    for key, default, mode in (("release", "spread", "bin"), ("table_pose", "drop", "table")):
        if settings[key] != default and settings["mode"] != mode:
            raise r.error(key, f"= {settings[key]} needs mode: {mode}; got mode: {settings['mode']}")
    if settings["distractors"][1] > 0 and not families:
        families = tuple(f for f in ap.FAMILIES if f not in {o.family for o in objects})
    return PlacementConfig(
        **settings,
        inner_size_m=(float(size[0]), float(size[1])),
        distractor_families=families,
    )


def _camera(top: KeyReader, sensor: SensorChoice) -> CameraConfig:
    r = top.child("camera", tuple(f.name for f in fields(CameraConfig)))
    native = get_sensor(sensor).intrinsics
    res = r.raw("resolution", [native.width, native.height])
    low, high = RESOLUTION_PX
    if not (isinstance(res, (list, tuple)) and len(res) == 2
            and all(isinstance(v, int) and not isinstance(v, bool) and low <= v <= high for v in res)):
        raise r.error("resolution", f"must be [width, height] integers in [{low}, {high}]; got {shorten(res)}")
    preset = native.scaled_to(int(res[0]), int(res[1]))
    return CameraConfig(
        resolution=(int(res[0]), int(res[1])),
        **read_settings(r, CameraConfig, defaults={"fx": preset.fx, "fy": preset.fy}),
        cx=r.number("cx", preset.cx, low=0.0, high=float(res[0])),
        cy=r.number("cy", preset.cy, low=0.0, high=float(res[1])),
    )


def _physics(top: KeyReader) -> PhysicsConfig:
    r = top.child("physics", tuple(f.name for f in fields(PhysicsConfig)))
    return PhysicsConfig(**read_settings(r, PhysicsConfig))


def _sensor(top: KeyReader) -> SensorChoice:
    """``sensor: NAME`` or ``sensor: {name: NAME, overrides: {PARAM: VALUE}}``; NAME a preset or a sensor .yaml file."""
    value = top.raw("sensor", SensorChoice().name)
    if isinstance(value, str):
        choice = SensorChoice(value)
    elif not isinstance(value, Mapping):
        raise top.error("sensor", f"must be a preset name or a {{name, overrides}} mapping; got {shorten(value)}")
    else:
        r = top.child("sensor", ("name", "overrides"))
        name, overrides = r.raw("name"), r.raw("overrides", {}) or {}
        if not isinstance(name, str):
            raise r.error("name", f"must be a sensor preset name; got {shorten(name)}")
        if not isinstance(overrides, Mapping):
            raise r.error("overrides", f"must be a mapping parameter -> value; got {shorten(overrides)}")
        choice = SensorChoice(name, dict(sorted((str(k), v) for k, v in overrides.items())))
    try:
        get_sensor(choice)
    except UnknownSensorError as err:
        raise top.error("sensor", f"is invalid: {err}") from None
    except SensorParameterError as err:
        raise top.error("sensor.overrides", f"is invalid: {err}") from None
    except ConfigError as err:
        raise top.error("sensor", f"names an invalid sensor file: {err}") from None
    return choice


def load_scenario(path: Path) -> Scenario:
    """Read and validate a scenario YAML file; errors name the file and the key."""
    data = read_yaml(path, what="scenario file", error=ConfigError)
    return scenario_from_dict(data, source=str(path))
