"""The wheel as a new user gets it: built from this tree, pip-installed into a clean virtual
environment (no scripts/setup.sh, no checkout on the path), then the smallest form of the main
job run from it by name.

Slow (a few minutes: pip resolves and installs every dependency, from its cache when warm)::

    .venv/bin/python -m pytest -q -m slow tests/test_packaging.py
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
#: Not part of a source tree: environments, caches, build and run outputs.
_NOT_SOURCE = (".venv", ".git", "out", "runs", "build", "dist", "*.egg-info", "__pycache__", ".pytest_cache")

pytestmark = pytest.mark.slow


def _run(command: list, *, cwd: Path, env: dict, timeout: float = 1200) -> subprocess.CompletedProcess:
    return subprocess.run([str(c) for c in command], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


def _ok(done: subprocess.CompletedProcess) -> str:
    assert done.returncode == 0, f"{done.args} -> {done.returncode}\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    return done.stdout


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(bin folder of a clean venv with the wheel installed, working folder, environment)."""
    root = tmp_path_factory.mktemp("wheel")
    source = root / "source"
    shutil.copytree(REPO, source, symlinks=True, ignore=shutil.ignore_patterns(*_NOT_SOURCE))
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME")}
    _ok(_run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "-w", root / "dist", source], cwd=root, env=env))
    (wheel,) = (root / "dist").glob("binsim_prose-*.whl")
    _ok(_run([sys.executable, "-m", "venv", root / "venv"], cwd=root, env=env))
    bin_dir = root / "venv" / "bin"
    _ok(_run([bin_dir / "python", "-m", "pip", "install", "--quiet", wheel], cwd=root, env=env))
    work = root / "work"
    work.mkdir()
    # binsim's and prose's caches (convex decompositions, the cut ViT) in the test's folder; pip's stays put
    return bin_dir, work, {**env, "XDG_CACHE_HOME": str(root / "xdg-cache")}


def test_both_commands_report_the_installed_version(installed):
    bin_dir, work, env = installed
    version = metadata.version("binsim-prose")
    assert _ok(_run([bin_dir / "binsim", "--version"], cwd=work, env=env)) == f"binsim {version}\n"
    assert _ok(_run([bin_dir / "prose", "--version"], cwd=work, env=env)) == f"prose {version}\n"


def test_the_shipped_scenarios_are_listed_from_the_installed_package(installed):
    bin_dir, work, env = installed
    listing = _ok(_run([bin_dir / "binsim", "scenarios", "list"], cwd=work, env=env))
    assert re.search(r"^quick +scenario ", listing, re.M) and re.search(r"^sweep_tiny +sweep ", listing, re.M)
    assert str(bin_dir.parent) in listing  # the files of the installed package, not of the checkout


def test_the_main_job_runs_from_the_wheel_after_the_one_line_vit_instruction(installed):
    bin_dir, work, env = installed
    stress = [bin_dir / "binsim", "stress", "sweep_tiny", "--out", work / "tiny"]
    missing = _run(stress, cwd=work, env=env)
    assert missing.returncode == 2
    (line,) = missing.stderr.strip().splitlines()[-1:]
    assert line.startswith("binsim: error: no appearance model") and "traceback" not in missing.stderr.lower()
    instruction = re.search(r"`(pip install [^`]+)`", line).group(1)  # the instruction, followed as written
    _ok(_run([bin_dir / "python", "-m", *instruction.split()], cwd=work, env=env))

    _ok(_run(stress, cwd=work, env=env))
    results = json.loads((work / "tiny" / "results.json").read_text())
    assert [p["id"] for p in results["points"]] == ["p00", "p01"]
    assert (work / "tiny" / "report.html").read_text().count("<img") >= 8

    scene = next((work / "tiny" / "datasets").glob("*/test/000000"))
    _ok(_run([bin_dir / "prose", "estimate", "--scene", scene, "--image", "0", "--samples", "64", "--out", work / "est.json"],
             cwd=work, env=env))
    estimate = json.loads((work / "est.json").read_text())
    assert len(estimate["poses"]) + len(estimate["failed"]) == 2  # three nuts: the anchor and two others
