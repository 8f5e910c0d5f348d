"""Sweep configuration: a base scenario, axes of scenario overrides, methods, scenes, seed.

A sweep file (``scenarios/sweep_*.yaml``) expands into sweep points; each point is the base
scenario with one value of every axis written into it (grid: the Cartesian product of the
axes; zip: the i-th value of every axis together), validated as a scenario. Example::

    name: instances
    base: icbin_like.yaml          # a scenario file (relative to this file) or an inline mapping
    seed: 0                        # replaces the base scenario's seed (default: keep it)
    scenes: 4                      # scenes per point
    masks: gt                      # what the methods see: gt, segmenter or noise parameters (an axis too)
    overrides:                     # fixed changes to the base, same key paths as the axes
      camera.resolution: [320, 240]
    axes:
      - key: instances             # a scenario key path: instances, label_richness, sensor,
        values: [2, 3, 5, 8]       #   placement.distractors, camera.elevation_deg, ...
    mode: grid                     # or zip
    methods:                       # registered method names, optionally with factory options
      - prose-coarse
      - {name: prose, options: {sync_rank: 100}}
    gain: {before: prose-coarse, after: prose}   # optional: AR(after) - AR(before) per pair
    vsd: true                      # score VSD (ray casting; off is faster)
    bootstrap: {samples: 1000, confidence: 0.95}
    qualitative: {pairs: 3, method: prose}

Key paths are dotted scenario keys (``camera.elevation_deg``, ``sensor.overrides.sigma_d_px``)
or one of three sweep-level keys: ``base`` (each value a scenario file or mapping; the
``overrides`` and other axes apply on top), ``scenes`` (scenes per point) and ``masks`` (the
masks the methods see, :mod:`binsim.study.mask_specs`). Overrides are
written into the base scenario's YAML mapping *before* validation, so defaults that depend on
other keys (the camera resolution and K follow the sensor preset unless the base sets them)
resolve per point. Every method is built once at load (``binsim.methods.registry``), so a
misspelt or bad option fails before any work. Every error names the sweep file, the key path
and the allowed values.
"""

from __future__ import annotations

import copy
import itertools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from binsim.generation.limits import MAX_SCENES, MAX_SWEEP_POINTS
from binsim.generation.scenario import ConfigError, KeyReader, Scenario, scenario_from_dict
from binsim.io.messages import shorten
from binsim.study.key_paths import SWEEP_KEYS, SweepError, check_key_path, set_key_path, value_label
from binsim.study.mask_specs import MaskSpec, mask_spec
from binsim.study.method_specs import GainSpec, MethodSpec, gain_spec, method_specs
from binsim.io.yaml_io import read_yaml

_TOP = ("name", "description", "base", "seed", "scenes", "masks", "overrides", "axes", "mode", "methods", "gain",
        "vsd", "bootstrap", "qualitative")
MODES = ("grid", "zip")


@dataclass(frozen=True)
class Axis:
    """One swept key.

    Attributes
    ----------
    key : str
        Dotted scenario key path, or ``base`` / ``scenes``.
    values : tuple
        The values, as written in the sweep file (plain YAML data).
    """

    key: str
    values: tuple


@dataclass(frozen=True)
class SweepPoint:
    """One point of a sweep.

    Attributes
    ----------
    index : int
        Position in the expansion order.
    settings : tuple of (key, value)
        The axis values of this point, in axis order.
    scenario : Scenario
        The validated scenario (its fingerprint keys the point's dataset folder).
    scenes : int
        Scenes evaluated at this point.
    masks : MaskSpec
        The masks its methods see.
    """

    index: int
    settings: tuple[tuple[str, Any], ...]
    scenario: Scenario
    scenes: int
    masks: MaskSpec = MaskSpec()

    @property
    def label(self) -> str:
        """``instances=3, sensor=ideal`` (``base`` values by file stem or scenario name)."""
        return ", ".join(f"{key}={value_label(value)}" for key, value in self.settings) or self.scenario.name

    @property
    def point_id(self) -> str:
        """``p03``: stable within one sweep file."""
        return f"p{self.index:02d}"


@dataclass(frozen=True)
class Sweep:
    """A validated sweep file. See the module docstring.

    Attributes
    ----------
    name : str
    description : str
    points : tuple of SweepPoint
    axes : tuple of Axis
    mode : {"grid", "zip"}
    methods : tuple of MethodSpec
    gain : GainSpec or None
        The two methods whose AR difference is the sweep's gain (before / after), or None.
    seed : int
        Seed of the bootstrap (and of every point's scenario when the file sets it).
    vsd : bool
    bootstrap_samples : int
    confidence : float
        Two-sided confidence level of the bootstrap intervals, in (0, 1).
    qualitative_pairs : int
        Pairs drawn with GT / estimate contours (0 = none).
    qualitative_method : str
        Method shown in the qualitative figures.
    source : str
    """

    name: str
    description: str
    points: tuple[SweepPoint, ...]
    axes: tuple[Axis, ...]
    mode: str
    methods: tuple[MethodSpec, ...]
    gain: GainSpec | None
    seed: int
    vsd: bool
    bootstrap_samples: int
    confidence: float
    qualitative_pairs: int
    qualitative_method: str
    source: str

    def method(self, name: str) -> MethodSpec:
        """The spec of method ``name``."""
        for spec in self.methods:
            if spec.name == name:
                return spec
        raise KeyError(f"{self.source}: method {shorten(name)} is not in the sweep's methods {[m.name for m in self.methods]}")


def load_sweep(path: Path) -> Sweep:
    """Read and validate a sweep YAML file (module docstring); errors name the file and key."""
    path = Path(path)
    data = read_yaml(path, what="sweep file", error=SweepError)
    return sweep_from_dict(data, source=str(path), folder=path.parent)


def _scenario_mapping(value: Any, source: str, where: str, folder: Path) -> tuple[dict, str]:
    """A base scenario as a mutable mapping and the name of where it came from."""
    if isinstance(value, Mapping):
        return copy.deepcopy(dict(value)), f"{source} ({where})"
    if not isinstance(value, str):
        raise SweepError(f"{source}: {where} must be a scenario file path or a scenario mapping; got {shorten(value)}")
    file = (folder / value) if not Path(value).is_absolute() else Path(value)
    loaded = read_yaml(file, what="scenario file", error=SweepError, where=f"{source}: {where} = {shorten(value)}")
    if not isinstance(loaded, Mapping):
        raise SweepError(f"{source}: {where} = {shorten(value)}: {file} must hold a scenario mapping")
    return dict(loaded), str(file)


def _axes(top: KeyReader) -> tuple[Axis, ...]:
    raw = top.raw("axes", []) or []
    if not isinstance(raw, list):
        raise top.error("axes", f"must be a list of {{key, values}} mappings; got {shorten(raw)}")
    axes = []
    for i, item in enumerate(raw):
        r = KeyReader(item, top.source, f"axes[{i}]", ("key", "values"))
        check_key_path(r.raw("key"), top.source, r.key("key"))
        values = r.raw("values")
        if not isinstance(values, list) or not values:
            raise r.error("values", f"must be a non-empty list; got {shorten(values)}")
        axes.append(Axis(r.raw("key"), tuple(values)))
    keys = [a.key for a in axes]
    duplicates = sorted({k for k in keys if keys.count(k) > 1})
    if duplicates:
        raise top.error("axes", f"repeat the key(s) {duplicates}; each key may be swept once")
    return tuple(axes)


def _combinations(axes: tuple[Axis, ...], mode: str, top: KeyReader) -> list[tuple[tuple[str, Any], ...]]:
    if not axes:
        return [()]
    lengths = {a.key: len(a.values) for a in axes}
    if mode == "zip" and len(set(lengths.values())) != 1:
        raise top.error("axes", f"must have equal numbers of values in zip mode; got {lengths}")
    count = len(axes[0].values) if mode == "zip" else math.prod(lengths.values())
    if count > MAX_SWEEP_POINTS:
        sizes = " x ".join(f"{n} {key}" for key, n in lengths.items())
        raise top.error("axes", f"expand to {count} points ({mode}: {shorten(sizes)}); a sweep has at most "
                                f"{MAX_SWEEP_POINTS}")
    if mode == "zip":
        return [tuple((a.key, a.values[i]) for a in axes) for i in range(len(axes[0].values))]
    return [tuple(zip([a.key for a in axes], combo)) for combo in itertools.product(*[a.values for a in axes])]


def sweep_from_dict(data: Mapping[str, Any], *, source: str = "<dict>", folder: Path = Path(".")) -> Sweep:
    """Validate a parsed sweep mapping; scenario files are resolved relative to ``folder``.

    Raises
    ------
    SweepError
        Naming ``source``, the key path and the allowed values (scenario errors of a point also
        name the point and its axis values).
    """
    try:
        return _sweep_from_dict(data, source, Path(folder))
    except SweepError:
        raise
    except ConfigError as err:  # raised by the shared key reader
        raise SweepError(str(err)) from None


def _check_instances_apply(scenario: Scenario, *, swept: bool, source: str) -> None:
    """Refuse a sweep that sets ``instances`` on a base whose objects carry their own counts (it would not apply)."""
    own = [f"objects[{i}] ({o.family})" for i, o in enumerate(scenario.objects) if o.instances is not None]
    if swept and own:
        raise SweepError(f"{source}: sets instances, but {scenario.source} gives {', '.join(own)} their own "
                         f"instances, which replace the scenario's; remove those to sweep the count")


def _sweep_from_dict(data: Mapping[str, Any], source: str, folder: Path) -> Sweep:
    top = KeyReader(data, source, "", _TOP)
    name = top.raw("name")
    if not isinstance(name, str) or not name:
        raise top.error("name", f"must be a non-empty string; got {shorten(name)}")
    if not top.has("base"):
        raise top.error("base", "is required (a scenario file path or mapping)")
    overrides = top.raw("overrides", {}) or {}
    if not isinstance(overrides, Mapping):
        raise top.error("overrides", f"must be a mapping key path -> value; got {shorten(overrides)}")
    override_paths = {}
    for key, value in overrides.items():
        parts = check_key_path(key, source, f"overrides.{key}")
        if parts[0] in SWEEP_KEYS:
            raise SweepError(f"{source}: overrides.{key}: set {shorten(key)} at the top level of the sweep, not in overrides")
        override_paths[parts] = value
    mode = top.choice("mode", "grid", MODES)
    axes = _axes(top)
    scenes = top.integer("scenes", 1, low=1, high=MAX_SCENES)
    seed = top.raw("seed")
    if seed is not None:
        seed = top.integer("seed", None, low=0, high=2**63 - 1)
    boot = top.child("bootstrap", ("samples", "confidence"))
    qual = top.child("qualitative", ("pairs", "method"))
    methods = method_specs(top)
    gain = gain_spec(top, methods)
    qualitative_method = qual.raw("method", methods[0].name if len(methods) == 1 else
                                  next((m.name for m in methods if m.name == "prose"), methods[0].name))
    if qualitative_method not in [m.name for m in methods]:
        raise qual.error("method", f"= {shorten(qualitative_method)} is not one of the sweep's methods {[m.name for m in methods]}")
    vsd = top.raw("vsd", True)
    if not isinstance(vsd, bool):
        raise top.error("vsd", f"must be true or false; got {shorten(vsd)}")
    points = []
    for index, settings in enumerate(_combinations(axes, mode, top)):
        where = ", ".join(f"{k}={value_label(v)}" for k, v in settings) or "base"
        values = dict(settings)
        base_value = values.get("base", top.raw("base"))
        scenario_data, scenario_source = _scenario_mapping(
            base_value, source, "axes: base" if "base" in values else "base", folder)
        for parts, value in override_paths.items():
            set_key_path(scenario_data, parts, value)
        for key, value in settings:
            if key not in SWEEP_KEYS:
                set_key_path(scenario_data, tuple(key.split(".")), value)
        if seed is not None:
            scenario_data["seed"] = seed
        point_scenes = values.get("scenes", scenes)
        if isinstance(point_scenes, bool) or not isinstance(point_scenes, int) or not 1 <= point_scenes <= MAX_SCENES:
            raise SweepError(f"{source}: axes: scenes values must be integers in [1, {MAX_SCENES}]; "
                             f"got {shorten(point_scenes)}")
        scenario = scenario_from_dict(scenario_data, source=f"{source} point {index} ({where}) on {scenario_source}")
        _check_instances_apply(scenario, swept=("instances",) in override_paths or "instances" in values, source=source)
        masks = mask_spec(values.get("masks", top.raw("masks", "gt")),
                          f"{source}: {'axes: masks' if 'masks' in values else 'masks'}")
        points.append(SweepPoint(index, settings, scenario, point_scenes, masks))
    return Sweep(
        name=name,
        description=str(top.raw("description", "") or ""),
        points=tuple(points),
        axes=axes,
        mode=mode,
        methods=methods,
        gain=gain,
        seed=points[0].scenario.seed if seed is None else seed,
        vsd=vsd,
        bootstrap_samples=boot.integer("samples", 1000, low=10, high=1_000_000),
        confidence=boot.number("confidence", 0.95, low=0.5, high=0.999),
        qualitative_pairs=qual.integer("pairs", 3, low=0, high=100),
        qualitative_method=qualitative_method,
        source=source,
    )
