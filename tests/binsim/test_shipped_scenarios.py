"""Shipped scenarios and sweeps by name (``binsim scenarios list``, ``binsim generate quick``) and ``--version``."""

from __future__ import annotations

from importlib import metadata
from pathlib import Path

import pytest

from binsim import scenarios
from binsim.cli import main as binsim_main
from prose.cli import main as prose_main

REPO = Path(__file__).resolve().parents[2]


def test_the_checkout_folder_is_the_shipped_one():
    assert (REPO / "scenarios").resolve() == scenarios.FOLDER
    assert set(scenarios.shipped()) == {p.stem for p in (REPO / "scenarios").glob("*.yaml")} >= {"quick", "sweep_tiny"}


@pytest.mark.parametrize("argument", ["quick", "quick.yaml"])
def test_a_bare_name_resolves_to_the_shipped_file(argument, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert scenarios.resolve(argument) == scenarios.FOLDER / "quick.yaml"


def test_an_existing_file_wins_over_a_shipped_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "quick.yaml").write_text("name: mine\n")
    assert scenarios.resolve("quick.yaml") == Path("quick.yaml")


@pytest.mark.parametrize("argument", ["nosuch", "elsewhere/quick.yaml"])
def test_an_unknown_name_is_refused_listing_the_shipped_ones(argument, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert binsim_main(["generate", argument, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert f"{argument!r} is neither a file nor a shipped scenario or sweep; shipped: icbin_like, " in err
    assert "sweep_tiny" in err and not (tmp_path / "out").exists()


def test_scenarios_list_names_every_shipped_file_with_its_kind(capsys):
    assert binsim_main(["scenarios", "list"]) == 0
    lines = {line.split()[0]: line.split()[1] for line in capsys.readouterr().out.splitlines() if not line.startswith("(")}
    assert set(lines) == set(scenarios.shipped())
    assert lines["quick"] == "scenario" and lines["sweep_tiny"] == "sweep" and lines["synth_prench"] == "sweep"


@pytest.mark.parametrize("main, name", [(binsim_main, "binsim"), (prose_main, "prose")])
def test_version(main, name, capsys):
    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0
    assert capsys.readouterr().out == f"{name} {metadata.version('binsim-prose')}\n"


def test_the_package_version_is_the_distributions():
    import binsim

    assert binsim.__version__ == metadata.version("binsim-prose")  # pyproject.toml's, not a second copy
