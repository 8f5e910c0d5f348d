"""Creation of onnxruntime sessions (CPU, GPU provider used when present), without telemetry.

onnxruntime's official builds (1DS telemetry, 1.32 measured) write a device id and an event
database under ``$XDG_CACHE_HOME/Microsoft/DeveloperTools/.onnxruntime/`` and resolve and
contact Microsoft's telemetry hosts from a background thread, even after
``onnxruntime.disable_telemetry_events()``. Its documented switch, the environment variable
``ORT_DISABLE_TELEMETRY=1``, stops all of it, but only when set before onnxruntime is first
imported: prose imports onnxruntime only through :func:`onnxruntime_module`, which sets it
(unless the user has set it). A program that imports onnxruntime itself before prose must set
the variable itself.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Sequence

#: onnxruntime's switch that disables 1DS telemetry (read once, when onnxruntime is imported).
TELEMETRY_SWITCH = "ORT_DISABLE_TELEMETRY"


def onnxruntime_module():
    """The ``onnxruntime`` module, imported with telemetry disabled (module docstring)."""
    os.environ.setdefault(TELEMETRY_SWITCH, "1")
    import onnxruntime

    return onnxruntime


def default_providers() -> list[str]:
    """CUDA then CPU when the CUDA provider is available, else CPU only."""
    ort = onnxruntime_module()

    available = ort.get_available_providers()
    preferred = ["CUDAExecutionProvider", "CPUExecutionProvider"]
    return [p for p in preferred if p in available] or ["CPUExecutionProvider"]


def make_session(path: Path, *, providers: Sequence[str] | None, what: str):
    """Open an ONNX model, failing with a message that names the file and its role.

    Parameters
    ----------
    path : pathlib.Path
        ONNX file.
    providers : sequence of str or None
        Execution providers; None -> :func:`default_providers`.
    what : str
        Role of the model, used in error messages ("appearance model", ...).

    Returns
    -------
    onnxruntime.InferenceSession

    Raises
    ------
    FileNotFoundError
        No file at ``path``.
    ValueError
        A file onnxruntime cannot load (not ONNX, truncated, unsupported operators).
    """
    ort = onnxruntime_module()

    if not path.is_file():
        raise FileNotFoundError(f"{what} not found: {path}")
    options = ort.SessionOptions()
    options.log_severity_level = 3
    state = ort.capi.onnxruntime_pybind11_state
    try:
        return ort.InferenceSession(
            str(path), sess_options=options, providers=list(providers or default_providers())
        )
    except (state.InvalidProtobuf, state.InvalidGraph, state.NotImplemented, state.Fail) as err:
        reason = str(err).splitlines()[0][:200] if str(err) else type(err).__name__
        raise ValueError(f"{what} {path}: not a loadable ONNX model; expected an ONNX file ({reason})") from None
