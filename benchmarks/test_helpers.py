"""The test suite's data helpers (tests/prose/*.py: synthetic frames, planted problems) for benchmarks."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

TESTS_PROSE = Path(__file__).resolve().parents[1] / "tests" / "prose"


def load(name: str) -> ModuleType:
    """Import ``tests/prose/<name>.py`` by path (the test folders are not a package)."""
    spec = importlib.util.spec_from_file_location(name, TESTS_PROSE / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module
