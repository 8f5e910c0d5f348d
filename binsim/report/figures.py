"""Figure output shared by every drawing module: headless pyplot, PNG bytes, atomic PNG files, captioned figures."""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from binsim.io.atomic import write_bytes_atomic


@dataclass(frozen=True)
class Figure:
    """A drawn figure: ``key`` names it for the report's layout, ``caption`` says what to read
    from it, ``path`` is the PNG file."""

    key: str
    caption: str
    path: Path


def pyplot():
    """``matplotlib.pyplot`` on the headless Agg backend (imported on first use)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def figure_png(fig, *, tight: bool = True) -> bytes:
    """PNG bytes of a matplotlib figure at its own dpi (``tight``: tight layout first); closes it."""
    buffer = io.BytesIO()
    if tight:
        fig.tight_layout()
    fig.savefig(buffer, format="png")
    pyplot().close(fig)
    return buffer.getvalue()


def save_figure(fig, path: Path, *, tight: bool = True) -> Path:
    """Write a matplotlib figure to ``path`` as PNG, atomically (:func:`figure_png`); closes it."""
    write_bytes_atomic(Path(path), figure_png(fig, tight=tight))
    return Path(path)


def write_png(path: Path, rgb: np.ndarray) -> Path:
    """Write an (H, W, 3) uint8 rgb array to ``path`` as PNG, atomically."""
    import cv2

    ok, data = cv2.imencode(".png", np.ascontiguousarray(np.asarray(rgb)[..., ::-1]))
    if not ok:
        raise RuntimeError(f"OpenCV could not encode {path}")
    write_bytes_atomic(Path(path), data.tobytes())
    return Path(path)
