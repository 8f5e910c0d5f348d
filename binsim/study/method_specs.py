"""The methods of a sweep file and its gain pair, checked by building each method once.

``methods`` lists registered names, each optionally with factory options; ``gain`` names the
two of them whose per-pair AR difference is the sweep's gain::

    methods:
      - prose-coarse
      - {name: prose, options: {sync_rank: 100}}
    gain: {before: prose-coarse, after: prose}

An option the factory does not declare fails naming ``methods[i].options.KEY`` and the allowed
options; a value the factory refuses fails naming ``methods[i].options`` and the factory's
message. Both before any data is generated.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from typing import Any, Mapping

from binsim.io.config_reader import KeyReader
from binsim.io.messages import shorten
from binsim.methods.registry import available_methods, get_method, option_names
from binsim.study.key_paths import SweepError


@dataclass(frozen=True)
class MethodSpec:
    """One method of the sweep.

    Attributes
    ----------
    name : str
        Registered method name (``binsim.methods.registry``).
    options : mapping option -> value
        Factory keyword options (``get_method(name, **options)``).
    """

    name: str
    options: Mapping[str, Any]

    @property
    def tag(self) -> str:
        """Folder-safe identity of name and options: ``prose-1a2b3c4d``."""
        digest = hashlib.sha256(json.dumps(dict(self.options), sort_keys=True).encode()).hexdigest()[:8]
        return f"{self.name}-{digest}"


@dataclass(frozen=True)
class GainSpec:
    """The gain AR(``after``) - AR(``before``), paired over the pairs both methods were scored on."""

    before: str
    after: str


def _check_builds(name: str, options: Mapping[str, Any], source: str, where: str) -> None:
    allowed = option_names(name)
    if allowed is not None:
        for key in options:
            if key not in allowed:
                raise SweepError(f"{source}: {where}.options.{key} is not an option of {shorten(name)}; "
                                 f"allowed: {sorted(allowed)}")
    try:
        get_method(name, **options)
    except (TypeError, ValueError) as err:
        raise SweepError(f"{source}: {where}.options are refused by {shorten(name)}: {err}") from None


def method_specs(top: KeyReader) -> tuple[MethodSpec, ...]:
    """The ``methods`` list of a sweep mapping, every method built once with its options."""
    raw = top.raw("methods", ["prose", "prose-coarse"])
    if not isinstance(raw, list) or not raw:
        raise top.error("methods", f"must be a non-empty list of method names or {{name, options}}; got {shorten(raw)}")
    known = available_methods()
    specs = []
    for i, item in enumerate(raw):
        where = f"methods[{i}]"
        if isinstance(item, str):
            name, options, where_name = item, {}, where
        else:
            r = KeyReader(item, top.source, where, ("name", "options"))
            name, options, where_name = r.raw("name"), r.raw("options", {}) or {}, r.key("name")
            if not isinstance(options, Mapping):
                raise r.error("options", f"must be a mapping option -> value; got {shorten(options)}")
        if name not in known:
            raise SweepError(f"{top.source}: {where_name} = {shorten(name)} is not a registered method; allowed: {known}")
        _check_builds(name, options, top.source, where)
        specs.append(MethodSpec(name, dict(sorted(options.items()))))
    names = [s.name for s in specs]
    if len(set(names)) != len(names):
        raise top.error("methods", f"list a method more than once ({names}); each method may appear once")
    return tuple(specs)


def gain_spec(top: KeyReader, methods: tuple[MethodSpec, ...]) -> GainSpec | None:
    """The ``gain`` mapping of a sweep (None when absent); both names must be sweep methods."""
    if not top.has("gain"):
        return None
    r = top.child("gain", ("before", "after"))
    names = [m.name for m in methods]
    chosen = {}
    for key in ("before", "after"):
        value = r.raw(key)
        if value not in names:
            raise r.error(key, f"= {shorten(value)} is not one of the sweep's methods {names}")
        chosen[key] = value
    if chosen["before"] == chosen["after"]:
        raise r.error("after", f"must differ from gain.before; both are {shorten(chosen['after'])}")
    return GainSpec(**chosen)
