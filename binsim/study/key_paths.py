"""Dotted scenario key paths of sweep files: check them, write them into a scenario mapping.

A key path is a dotted scenario key (``instances``, ``camera.elevation_deg``,
``sensor.overrides.sigma_d_px``) or one of the sweep-level keys ``base``, ``scenes`` and
``masks`` (:mod:`binsim.study.mask_specs`). Errors
name the sweep file, where the key stands and the allowed keys.
"""

from __future__ import annotations

import copy
import json
from dataclasses import fields
from pathlib import Path
from typing import Any, Mapping

from binsim.generation.scenario import CameraConfig, ConfigError, LightingConfig, PhysicsConfig, PlacementConfig, Scenario
from binsim.io.messages import shorten


class SweepError(ConfigError):
    """A sweep value that is missing, unknown or out of range; the message names file and key."""


#: Sweep-level axis keys (everything else is a scenario key path).
SWEEP_KEYS = ("base", "scenes", "masks")
#: Scenario keys that hold a mapping, and the keys allowed inside it.
_NESTED = {
    "placement": tuple(f.name for f in fields(PlacementConfig)),
    "camera": tuple(f.name for f in fields(CameraConfig)),
    "lighting": tuple(f.name for f in fields(LightingConfig)),
    "physics": tuple(f.name for f in fields(PhysicsConfig)),
    "sensor": ("name", "overrides"),
}
_SCENARIO_KEYS = tuple(f.name for f in fields(Scenario) if f.name != "source")


def value_label(value: Any) -> str:
    """Short text of an axis value: file stems for paths, names for inline scenarios, compact lists."""
    if isinstance(value, str) and value.endswith((".yaml", ".yml")):
        return Path(value).stem
    if isinstance(value, Mapping):
        return str(value.get("name", json.dumps(value, sort_keys=True)))
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(value_label(v) for v in value) + "]"
    return str(value)


def check_key_path(key: Any, source: str, where: str) -> tuple[str, ...]:
    """Split and check a dotted key path; raises :class:`SweepError` naming the allowed keys."""
    if not isinstance(key, str) or not key:
        raise SweepError(f"{source}: {where} must be a dotted key path string; got {shorten(key)}")
    if key in SWEEP_KEYS:
        return (key,)
    parts = tuple(key.split("."))
    head = parts[0]
    if head not in _SCENARIO_KEYS:
        raise SweepError(
            f"{source}: {where} = {shorten(key)}: {shorten(head)} is not a scenario key; allowed: {sorted(_SCENARIO_KEYS)} "
            f"or the sweep keys {list(SWEEP_KEYS)}"
        )
    if len(parts) > 1:
        if head not in _NESTED:
            raise SweepError(f"{source}: {where} = {shorten(key)}: {shorten(head)} holds no nested keys; "
                             f"only {sorted(_NESTED)} do")
        if parts[1] not in _NESTED[head]:
            raise SweepError(f"{source}: {where} = {shorten(key)}: {shorten(parts[1])} is not a key of {head}; "
                             f"allowed: {sorted(_NESTED[head])}")
        if len(parts) > 2 and parts[:2] != ("sensor", "overrides"):
            raise SweepError(f"{source}: {where} = {shorten(key)} is too deep; only sensor.overrides.PARAM has three parts")
        if len(parts) > 3:
            raise SweepError(f"{source}: {where} = {shorten(key)} is too deep; use sensor.overrides.PARAM")
    return parts


def set_key_path(data: dict, parts: tuple[str, ...], value: Any) -> None:
    """Write ``value`` at ``parts`` into a scenario mapping, creating nested mappings as needed.

    ``sensor: NAME`` becomes ``{name: NAME}`` when a nested sensor key is set.
    """
    node = data
    for part in parts[:-1]:
        child = node.get(part)
        if part == "sensor" and isinstance(child, str):
            child = {"name": child}
        elif not isinstance(child, dict):
            child = {}
        node[part] = child
        node = child
    node[parts[-1]] = copy.deepcopy(value)
