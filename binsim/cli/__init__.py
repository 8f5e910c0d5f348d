"""The ``binsim`` command line: a thin layer that parses argv and calls the library."""

from __future__ import annotations

import argparse
import sys
import warnings
from importlib import metadata
from typing import Sequence

from assets_procedural import ParamError, UnknownFamilyError
from binsim.cli import assets as assets_cmd
from binsim.cli import evaluate as evaluate_cmd
from binsim.cli import generate as generate_cmd
from binsim.cli import sensors as sensors_cmd
from binsim.cli import stats as stats_cmd
from binsim.cli import scenarios as scenarios_cmd
from binsim.cli import score as score_cmd
from binsim.cli import segment as segment_cmd
from binsim.cli import stress as stress_cmd
from binsim.scaleout.scheduler_address import ClusterError
from binsim.generation.scenario import ConfigError
from binsim.generation.dataset import DatasetMismatchError
from binsim.bop.reader import BopFormatError
from binsim.methods.registry import UnknownMethodError
from binsim.generation.physics.model import PileError
from binsim.runner.run_folder import RunMismatchError
from binsim.io.messages import BinsimWarning
from binsim.generation.sensors import UnknownSensorError
from binsim.masks.onnx_segmenter import OnnxModelError

#: Errors caused by user input: printed as one line, exit status 2, no traceback.
USER_ERRORS = (
    BopFormatError, UnknownMethodError, ParamError, UnknownFamilyError, UnknownSensorError, ConfigError, DatasetMismatchError, PileError,
    RunMismatchError, ClusterError, OnnxModelError,
    PermissionError, FileNotFoundError, NotADirectoryError, IsADirectoryError,
)

_COMMANDS = (assets_cmd, scenarios_cmd, generate_cmd, evaluate_cmd, score_cmd, segment_cmd, stats_cmd, sensors_cmd,
             stress_cmd)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="binsim",
        description="Multi-instance bin scenes: procedural objects, MuJoCo physics, rendering, BOP datasets, evaluation.",
    )
    parser.add_argument("--version", action="version", version=f"binsim {metadata.version('binsim-prose')}")
    sub = parser.add_subparsers(dest="command", required=True)
    for module in _COMMANDS:
        module.register(sub)
    return parser


def _print_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Binsim's warnings as one ``binsim: warning:`` line each; others as Python prints them."""
    if issubclass(category, BinsimWarning):
        print(f"binsim: warning: {message}", file=sys.stderr)
    else:
        sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    with warnings.catch_warnings():
        warnings.simplefilter("default", BinsimWarning)  # each distinct message once
        warnings.showwarning = _print_warning
        try:
            return int(args.run(args) or 0)
        except USER_ERRORS as err:
            print(f"binsim: error: {err}", file=sys.stderr)
            return 2


if __name__ == "__main__":
    sys.exit(main())
