"""Reading the project's YAML files (scenarios, sweeps) with errors that name the file."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml


def read_yaml(path: Path, *, what: str, error: type[Exception], where: str = "") -> Any:
    """Parse a YAML file.

    Parameters
    ----------
    path : Path
    what : str
        What the file holds, for messages ("scenario file", "sweep file").
    error : exception class
        Raised (with the message only) when the file cannot be read or is not valid YAML.
    where : str, optional
        Prefix of the messages, e.g. the sweep file and key that named ``path``.
    """
    path = Path(path)
    prefix = f"{where}: " if where else ""
    try:
        text = path.read_text()
    except OSError as err:
        raise error(f"{prefix}cannot read {what} {path}: {err.strerror or err}") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise error(f"{prefix}{path}: not valid YAML: {err}") from None
