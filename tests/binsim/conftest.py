"""Fixtures for the generator tests: tiny scenarios and assets built once per worker."""

from __future__ import annotations

import os

import numpy as np
import pytest

import assets_procedural as ap
from binsim.generation.dataset import generate_dataset
from binsim.generation.scenario import scenario_from_dict


def tiny_scenario(**overrides):
    """A fast scenario: a few hex nuts in a small tote, 160 x 120 images."""
    data = {
        "name": "tiny",
        "seed": 0,
        "objects": [{"family": "hex_nut"}],
        "instances": [3, 4],
        "placement": {"mode": "bin", "inner_size_m": [0.2, 0.16], "wall_height_m": 0.05},
        "camera": {"resolution": [160, 120], "fx": 160, "fy": 160, "distance_m": [0.4, 0.45], "elevation_deg": [75, 90]},
    }
    data.update(overrides)
    return scenario_from_dict(data, source="tiny.yaml")


@pytest.fixture(name="tiny_scenario", scope="session")
def tiny_scenario_fixture():
    """The :func:`tiny_scenario` factory."""
    return tiny_scenario


@pytest.fixture(scope="session")
def tiny_dataset(generated_dataset):
    """``tiny_dataset(scenes, **overrides) -> Path``: a new dataset of :func:`tiny_scenario` with
    ``overrides`` (:func:`generated_dataset`: the user cache in the session's temporary folder)."""
    return lambda scenes, **overrides: generated_dataset("tiny-ds", tiny_scenario(**overrides), scenes)


@pytest.fixture
def cache_env(tmp_path_factory, monkeypatch):
    """Point the user cache (convex decompositions) at a per-worker temporary folder."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.getbasetemp() / "xdg-cache"))


@pytest.fixture(scope="session")
def nut_asset(collision_cache):
    return ap.recipe("hex_nut").build(None, np.random.default_rng(0), cache_dir=collision_cache)


@pytest.fixture(scope="session")
def can_asset(collision_cache):
    return ap.recipe("soda_can").build(None, np.random.default_rng(0), cache_dir=collision_cache)


@pytest.fixture(scope="session")
def check_dataset():
    """:func:`bop_format_checker.check_dataset` (this folder is not on sys.path under --import-mode=importlib)."""
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location("tests_binsim_bop_format_checker", Path(__file__).with_name("bop_format_checker.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.check_dataset


@pytest.fixture(scope="session")
def generated_dataset(tmp_path_factory):
    """Factory ``generated_dataset(name, scenario, scenes, **generate_options) -> Path``: a fresh dataset
    folder, with the user cache pointed at a per-worker temporary folder."""
    from binsim.generation.pipeline import GenerateOptions

    os.environ.setdefault("XDG_CACHE_HOME", str(tmp_path_factory.getbasetemp() / "xdg-cache"))

    def make(name, scenario, scenes, **options):
        root = tmp_path_factory.mktemp(name)
        generate_dataset(scenario, root, scenes=scenes, options=GenerateOptions(**options))
        return root

    return make
