"""Creation of onnxruntime sessions (CPU, GPU provider used when present), without telemetry.

onnxruntime's official builds (1DS telemetry, 1.32 measured) write a device id and an event
database under ``$XDG_CACHE_HOME/Microsoft/DeveloperTools/.onnxruntime/`` and resolve and
contact Microsoft's telemetry hosts from a background thread, even after
``onnxruntime.disable_telemetry_events()``. Its documented switch, the environment variable
``ORT_DISABLE_TELEMETRY=1``, stops all of it, but only when set before onnxruntime is first
imported: prose imports onnxruntime only through :func:`onnxruntime_module`, which sets it
(unless the user has set it). A program that imports onnxruntime itself before prose must set
the variable itself.

Reproducibility. Sessions are made with settings that do not depend on the machine: an
intra-op thread count the caller chooses (default :data:`INTRA_OP_THREADS`, not onnxruntime's
default of one thread per core), ``use_deterministic_compute``, and graph optimisations up to "extended", which leave
out the NCHWc layout transform whose block size onnxruntime picks from the CPU's vector width
(8 floats with AVX2, 16 with AVX-512). Measured on the default ViT (docs/reproducibility.md):
features are bit-identical for 1, 2, 3, 8 and 16 intra-op threads; kernels onnxruntime
selects by instruction set (AVX2, AVX-512, ...) can still change the last bits of a float32
(up to 1.2e-6 on the features when the kernels change).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Sequence

#: onnxruntime's switch that disables 1DS telemetry (read once, when onnxruntime is imported).
TELEMETRY_SWITCH = "ORT_DISABLE_TELEMETRY"

#: Intra-op threads of a session whose caller does not choose: a constant, so that no library
#: default depends on the machine's core count. The commands choose per run (usable cores over
#: the processes sharing them: ``prose estimate``, ``binsim eval``); the features are the same
#: bits at any count (docs/reproducibility.md), so the choice enters no result.
INTRA_OP_THREADS = 1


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


def make_session(path: Path, *, providers: Sequence[str] | None, what: str, threads: int = INTRA_OP_THREADS):
    """Open an ONNX model, failing with a message that names the file and its role.

    Parameters
    ----------
    path : pathlib.Path
        ONNX file.
    providers : sequence of str or None
        Execution providers; None -> :func:`default_providers`.
    what : str
        Role of the model, used in error messages ("appearance model", ...).
    threads : int, optional
        Intra-op threads (>= 1); default :data:`INTRA_OP_THREADS`, whatever the core count.

    Returns
    -------
    onnxruntime.InferenceSession

    Raises
    ------
    FileNotFoundError
        No file at ``path``.
    ValueError
        A file onnxruntime cannot load (not ONNX, truncated, unsupported operators), or
        ``threads`` < 1.
    """
    ort = onnxruntime_module()

    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise ValueError(f"threads must be an integer >= 1; got {threads!r}")

    if not path.is_file():
        raise FileNotFoundError(f"{what} not found: {path}")
    options = ort.SessionOptions()
    options.log_severity_level = 3
    options.intra_op_num_threads = threads
    options.inter_op_num_threads = 1
    options.use_deterministic_compute = True
    options.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_EXTENDED
    state = ort.capi.onnxruntime_pybind11_state
    try:
        return ort.InferenceSession(
            str(path), sess_options=options, providers=list(providers or default_providers())
        )
    except (state.InvalidProtobuf, state.InvalidGraph, state.NotImplemented, state.Fail) as err:
        raise not_loadable(what, path, err) from None


def not_loadable(what: str, path: Path, err: Exception) -> ValueError:
    """The error for a file that is not a loadable ONNX model: its role, its path and the first
    line (at most 200 characters) of why."""
    return ValueError(f"{what} {path}: not a loadable ONNX model; expected an ONNX file ({first_line(err)})")


def first_line(err: Exception) -> str:
    """The first line of an error's message (at most 200 characters), or its type's name."""
    return str(err).splitlines()[0][:200] if str(err) else type(err).__name__
