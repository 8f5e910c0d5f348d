"""Input validation shared by the prose modules.

Every message names the parameter, what was expected and what was received, e.g.
``"depth must be a 2-D array (H, W); got shape (4, 4, 1)"``.
"""

from __future__ import annotations

import numpy as np


def as_intrinsics(K) -> np.ndarray:
    """Return the camera matrix as a (3, 3) float64 array with positive focal lengths."""
    try:
        arr = np.asarray(K, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"K must be a 3x3 numeric camera matrix; got {type(K).__name__}") from None
    if arr.shape != (3, 3):
        raise ValueError(f"K must be a 3x3 camera matrix; got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("K must be finite; got NaN/inf entries")
    if arr[0, 0] <= 0 or arr[1, 1] <= 0:
        raise ValueError(f"K must have positive focal lengths K[0,0], K[1,1]; got {arr[0, 0]}, {arr[1, 1]}")
    return arr


def check_positive(name: str, value, *, allow_zero: bool = False) -> None:
    """Raise ``ValueError`` unless ``value`` is a finite number > 0 (>= 0 if ``allow_zero``)."""
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    ok = ok and np.isfinite(value) and (value >= 0 if allow_zero else value > 0)
    if not ok:
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} must be a finite number {bound}; got {value!r}")


def check_int(name: str, value, *, minimum: int, maximum: int | None = None) -> None:
    """Raise ``ValueError`` unless ``value`` is an integer >= ``minimum`` (and <= ``maximum``)."""
    if (not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < minimum
            or (maximum is not None and value > maximum)):
        expected = f">= {minimum}" if maximum is None else f"in [{minimum}, {maximum}]"
        raise ValueError(f"{name} must be an integer {expected}; got {value!r}")


def check_choice(name: str, value, choices) -> None:
    """Raise ``ValueError`` unless ``value`` is one of ``choices``."""
    if value not in choices:
        raise ValueError(f"{name} must be one of {sorted(choices)}; got {value!r}")
