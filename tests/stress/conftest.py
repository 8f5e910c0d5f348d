"""A tiny sweep run once per test session (per xdist worker): scenarios/sweep_tiny.yaml, two points, one scene each."""

from __future__ import annotations

from pathlib import Path

import pytest

from binsim.cli import main as binsim_main

TINY_SWEEP = Path(__file__).resolve().parents[2] / "scenarios" / "sweep_tiny.yaml"


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory):
    """The run folder of ``binsim stress sweep_tiny.yaml`` (user cache in a temporary folder).

    Shared by the stress test modules: a test may re-run the sweep into it (same records, same
    outputs) but must copy it before changing anything."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.getbasetemp() / "xdg-cache"))
        out = tmp_path_factory.mktemp("stress-run")
        assert binsim_main(["stress", str(TINY_SWEEP), "--out", str(out)]) == 0
        yield out
