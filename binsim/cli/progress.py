"""Progress bars of the commands (the only place that draws them)."""

from __future__ import annotations

import sys


def progress_bar(total: int, description: str, *, unit: str = "scene"):
    """A tqdm bar on a terminal (silent when stderr is not a TTY: CI, pipes); use it as a context."""
    from tqdm import tqdm

    return tqdm(total=total, desc=description, disable=not sys.stderr.isatty(), unit=unit)
