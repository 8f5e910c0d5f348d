"""The fingerprint of a ``binsim eval`` run folder: which records it may resume.

A run folder holds ``records.jsonl`` (:mod:`binsim.runner.records`) and ``fingerprint.json``: what
produced the records. The fingerprint names

- the dataset: its folder name, the sha256 of ``models/models_info.json`` and, for a binsim
  dataset, its scenario fingerprint (so a dataset that grows by more scenes stays the same
  dataset, while a regenerated or different one does not);
- the split, sensor suffix and whether VSD is scored;
- the predicted masks the methods saw, if any (``binsim eval --masks``: the mask folder's
  source, settings and a digest of its instance tables);
- the binsim distribution version and the sha256 of the scoring code (``binsim/eval``, ``binsim/masks``,
  ``binsim/runner``);
- per method: its factory options, the distribution that registers it with its version, and the
  sha256 of the source files of the package that defines the factory (an edited method is a
  different method).

A rerun must agree on everything but the methods; a method already in the folder must agree
on its entry; a new method is added. Anything else is refused (:class:`RunMismatchError`)
unless ``force``, which discards the old records (matching or not) and starts fresh.
"""

from __future__ import annotations

import hashlib
import json
import sys
from functools import lru_cache
from importlib import metadata
from pathlib import Path
from typing import Any, Mapping

from binsim.io.atomic import write_bytes_atomic
from binsim.bop.layout import MANIFEST
from binsim.io.messages import shorten
from binsim.methods.registry import GROUP

FINGERPRINT_FILE = "fingerprint.json"
_SCORING_CODE = ("binsim.eval", "binsim.runner", "binsim.masks")


class RunMismatchError(ValueError):
    """A run folder whose records came from another dataset, option set or code version."""


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


@lru_cache(maxsize=None)
def source_sha256(package: str) -> str:
    """sha256 over the relative paths and bytes of the ``.py`` files of an imported package."""
    __import__(package)
    module = sys.modules[package]
    root = Path(module.__file__).parent
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


def dataset_identity(dataset: Path) -> dict[str, Any]:
    """Folder name, models_info.json digest and (binsim datasets) the scenario fingerprint."""
    dataset = Path(dataset)
    info = dataset / "models" / "models_info.json"
    identity: dict[str, Any] = {"name": dataset.resolve().name,
                                "models_info_sha256": _sha256(info.read_bytes()) if info.is_file() else None}
    manifest = dataset / MANIFEST
    if manifest.is_file():
        try:
            identity["scenario_fingerprint"] = json.loads(manifest.read_text()).get("scenario_fingerprint")
        except ValueError:
            identity["scenario_fingerprint"] = None
    return identity


def method_identity(name: str, options: Mapping[str, Any]) -> dict[str, Any]:
    """Options, registering distribution and version, and source digest of a registered method."""
    entry = next(ep for ep in metadata.entry_points(group=GROUP) if ep.name == name)
    dist = getattr(entry, "dist", None)
    package = entry.value.split(":")[0].split(".")[0]
    return {
        "options": json.loads(json.dumps(dict(options), sort_keys=True, default=str)),
        "distribution": None if dist is None else f"{dist.name} {dist.version}",
        "code_sha256": source_sha256(package),
    }


def eval_fingerprint(dataset: Path, method_options: Mapping[str, Mapping[str, Any]], *, split: str,
                     sensor: str | None, vsd: bool, masks: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The fingerprint of an evaluation of ``method_options`` (name -> options) on ``dataset``;
    ``masks``: the identity of the mask folder the methods see
    (:meth:`binsim.masks.files.MaskFolder.identity`), None for the GT masks."""
    scoring = hashlib.sha256("".join(source_sha256(p) for p in _SCORING_CODE).encode()).hexdigest()
    return {
        "dataset": dataset_identity(dataset),
        "split": split,
        "sensor": sensor,
        "vsd": bool(vsd),
        "masks": None if masks is None else json.loads(json.dumps(dict(masks), sort_keys=True)),
        "binsim": {"version": metadata.version("binsim-prose"), "scoring_code_sha256": scoring},
        "methods": {name: method_identity(name, options) for name, options in sorted(method_options.items())},
    }


def _differences(old: Any, new: Any, path: str) -> list[str]:
    if isinstance(old, dict) and isinstance(new, dict):
        out = []
        for key in sorted(set(old) | set(new)):
            out += _differences(old.get(key), new.get(key), f"{path}.{key}" if path else key)
        return out
    return [] if old == new else [f"{path}: {shorten(old)} here, {shorten(new)} now"]


def open_run_folder(out_dir: Path, fingerprint: Mapping[str, Any], records_file: str, *, force: bool = False) -> None:
    """Check ``out_dir``'s fingerprint against ``fingerprint`` and record the merged one.

    Raises
    ------
    RunMismatchError
        The folder holds records of another run (the message lists the differing fields), or
        records without a fingerprint; not with ``force``, which deletes the records in any case.
    """
    out_dir = Path(out_dir)
    path, records = out_dir / FINGERPRINT_FILE, out_dir / records_file
    merged = json.loads(json.dumps(fingerprint))
    if records.exists():
        if not path.exists():
            problems = [f"{records} has no {FINGERPRINT_FILE} (written by an older binsim)"]
            old = None
        else:
            try:
                old = json.loads(path.read_text())
                common = {k: v for k, v in old.items() if k != "methods"}
                problems = _differences(common, {k: v for k, v in merged.items() if k != "methods"}, "")
                shared = sorted(set(old.get("methods", {})) & set(merged["methods"]))
                problems += _differences({m: old["methods"][m] for m in shared},
                                         {m: merged["methods"][m] for m in shared}, "methods")
            except (ValueError, AttributeError, TypeError):
                problems, old = [f"{path} is not a fingerprint file"], None
        if problems and not force:
            raise RunMismatchError(
                f"{out_dir} holds records of another run ({'; '.join(problems[:3])}"
                f"{'; ...' if len(problems) > 3 else ''}); pass --force to discard them, or use another --out"
            )
        if problems or force:
            records.unlink()
        else:
            merged["methods"] = {**old["methods"], **merged["methods"]}
    write_bytes_atomic(path, (json.dumps(merged, indent=1, sort_keys=True) + "\n").encode())

