"""The shipped scene recipes and sweeps: this package's YAML files, usable by name.

In a checkout the same files are ``scenarios/*.yaml`` (a link to this folder). The command
line resolves a scenario or sweep argument with :func:`resolve`: an existing file is used as
given, otherwise a bare name (``quick`` or ``quick.yaml``) names a shipped file.
"""

from __future__ import annotations

from pathlib import Path

from binsim.io.yaml_io import parse_yaml

FOLDER = Path(__file__).resolve().parent
#: Top-level keys that make a YAML file a sweep rather than a scenario.
_SWEEP_KEYS = ("axes", "methods")


def shipped() -> dict[str, Path]:
    """Name (file stem) -> path of every shipped YAML file, sorted by name."""
    return {path.stem: path for path in sorted(FOLDER.glob("*.yaml"))}


def resolve(argument: str | Path) -> Path:
    """The file a scenario or sweep argument names: itself when it exists, else the shipped file
    of that name (``.yaml`` optional).

    Raises
    ------
    FileNotFoundError
        When neither exists; the message lists the shipped names.
    """
    path = Path(argument)
    if path.exists():
        return path
    name = path.name.removesuffix(".yaml")
    if path.parent == Path(".") and name in shipped():
        return shipped()[name]
    raise FileNotFoundError(f"{str(argument)!r} is neither a file nor a shipped scenario or sweep; shipped: "
                            f"{', '.join(shipped())} (binsim scenarios list)")


def describe(path: Path, *, width: int = 90) -> tuple[str, str]:
    """(kind, summary) of a shipped file: ``sweep`` or ``scenario``, and its leading comment on
    one line, cut to ``width`` characters at a word (empty without a comment)."""
    text = path.read_text(encoding="utf-8")
    data = parse_yaml(text) or {}
    kind = "sweep" if isinstance(data, dict) and any(k in data for k in _SWEEP_KEYS) else "scenario"
    lines = text.splitlines()
    comment = " ".join(line.lstrip("#").strip() for line in lines[:next((i for i, line in enumerate(lines)
                                                                        if not line.startswith("#")), len(lines))])
    return kind, comment if len(comment) <= width else comment[:width - 3].rsplit(" ", 1)[0] + "..."
