"""The example plug-in package (examples/binsim-method-example), installed with pip and evaluated
by ``binsim eval`` in a fresh process; a method name registered twice is refused, naming both."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from binsim.runner.records import RECORDS_FILE, read_records

REPO = Path(__file__).resolve().parents[2]
EXAMPLE = REPO / "examples" / "binsim-method-example"
BINSIM = Path(sys.executable).with_name("binsim")


def _pip_install(source: Path, target: Path) -> None:
    """``pip install --no-deps --target target source`` (builds the wheel in an isolated environment)."""
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(target), str(source)],
                   check=True, capture_output=True, timeout=300)


def _binsim(*args: str, site: list[Path]) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(map(str, site))}
    return subprocess.run([str(BINSIM), *args], env=env, capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def example_site(tmp_path_factory):
    """A folder with the example package installed by pip (put it on PYTHONPATH to use it)."""
    site = tmp_path_factory.mktemp("example-site")
    _pip_install(EXAMPLE, site)
    return site


@pytest.fixture(scope="module")
def nut_dataset(generated_dataset, tiny_scenario):
    return generated_dataset("plugin-data", tiny_scenario(), 1)


def test_the_example_package_is_installed_and_evaluated_with_its_declared_stages(example_site, nut_dataset, tmp_path):
    run = tmp_path / "run"
    done = _binsim("eval", str(nut_dataset), "--method", "centred-nn", "--out", str(run), "--no-vsd", site=[example_site])
    assert done.returncode == 0, done.stderr
    records = read_records(run / RECORDS_FILE)
    assert records and {r.method for r in records} == {"centred-nn"}
    assert all(list(r.correspondences) == ["nearest", "mutual"] for r in records if not r.failed)
    mutual = [r.correspondences["mutual"] for r in records if not r.failed]
    assert mutual and all(0.0 <= f.precision <= 1.0 and f.matches > 0 for f in mutual)
    metrics = json.loads((run / "metrics.json").read_text())
    assert "centred-nn" in metrics and "centred-nn" in (run / "summary.md").read_text()


def test_a_misspelt_option_of_the_example_is_refused_by_name(example_site, tmp_path):
    sweep = (REPO / "scenarios" / "sweep_tiny.yaml").read_text().split("methods:")[0] + (
        "methods:\n  - name: centred-nn\n    options: {n_sample: 50}\n")
    (tmp_path / "sweep.yaml").write_text(sweep)
    done = _binsim("stress", str(tmp_path / "sweep.yaml"), "--out", str(tmp_path / "run"), site=[example_site])
    assert done.returncode == 2 and "methods[0].options.n_sample" in done.stderr, done.stderr


def test_a_method_name_registered_twice_is_refused_naming_both(example_site, nut_dataset, tmp_path):
    clash = tmp_path / "clash-src"
    (clash / "clash_method").mkdir(parents=True)
    (clash / "clash_method" / "__init__.py").write_text("def make():\n    raise AssertionError('never built')\n")
    (clash / "pyproject.toml").write_text(
        '[build-system]\nrequires = ["setuptools>=68"]\nbuild-backend = "setuptools.build_meta"\n'
        '[project]\nname = "clash-method"\nversion = "9.9"\n'
        '[project.entry-points."binsim.methods"]\ncentred-nn = "clash_method:make"\n')
    clash_site = tmp_path / "clash-site"
    _pip_install(clash, clash_site)
    done = _binsim("eval", str(nut_dataset), "--method", "centred-nn", "--out", str(tmp_path / "run"), "--no-vsd",
                   site=[example_site, clash_site])
    assert done.returncode == 2, done.stderr
    assert "method 'centred-nn' is registered more than once" in done.stderr
    assert "'binsim_method_example.method:make_method' of distribution binsim-method-example 0.1.0" in done.stderr
    assert "'clash_method:make' of distribution clash-method 9.9" in done.stderr
