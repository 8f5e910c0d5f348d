"""Golden digests of a generated tiny scene: the files of a 1-scene :func:`tiny_scenario` dataset,
by SHA-256, as recorded in ``golden/tiny_scene_sha256.json`` (the manifest, which holds timings,
excepted). The same digests come from a second run and from 1 or 2 worker processes.

Generation is exact: physics (MuJoCo), rendering, masks and every written number are the
same bytes for the same scenario, seed and library versions (docs/reproducibility.md). A
mismatch names the files that changed; after an intended change, record again with
``python tests/binsim/test_golden_digest.py --record``.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import json
import sys
from pathlib import Path

import pytest

from binsim.generation.dataset import generate_dataset
from binsim.generation.scenario import scenario_from_dict

GOLDEN = Path(__file__).with_name("golden") / "tiny_scene_sha256.json"
#: Packages whose versions are recorded beside the digests (what to compare when they differ).
RECORDED_VERSIONS = ("mujoco", "numpy", "opencv-python-headless", "trimesh")


def _tiny_scenario():
    # tests/binsim/conftest.py's tiny_scenario, written out so that --record runs without pytest
    return scenario_from_dict({
        "name": "tiny", "seed": 0, "objects": [{"family": "hex_nut"}], "instances": [3, 4],
        "placement": {"mode": "bin", "inner_size_m": [0.2, 0.16], "wall_height_m": 0.05},
        "camera": {"resolution": [160, 120], "fx": 160, "fy": 160, "distance_m": [0.4, 0.45], "elevation_deg": [75, 90]},
    }, source="tiny.yaml")


def digests(root: Path) -> dict[str, str]:
    """SHA-256 of every file under ``root`` but the manifest, by relative path."""
    return {
        str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(root.rglob("*"))
        if p.is_file() and p.name != "binsim_manifest.json"
    }


def _versions() -> dict[str, str]:
    found = {}
    for name in RECORDED_VERSIONS:
        try:
            found[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            pass
    return found


def _scene_zero(files: dict[str, str]) -> dict[str, str]:
    """The files of scene 0 and of the models (the targets file lists every scene: left out)."""
    return {k: v for k, v in files.items()
            if k != "test_targets_bop19.json" and (not k.startswith("test/") or k.startswith("test/000000/"))}


@pytest.fixture
def cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.getbasetemp() / "xdg-cache"))


def test_tiny_scene_files_match_their_golden_digests(tmp_path, cache):
    golden = json.loads(GOLDEN.read_text())
    generate_dataset(_tiny_scenario(), tmp_path, scenes=1)
    got = digests(tmp_path)
    changed = sorted(k for k in set(got) | set(golden["files"]) if got.get(k) != golden["files"].get(k))
    assert not changed, (f"files differ from the golden digests: {changed}; recorded with {golden['versions']}, "
                         f"running {_versions()}")


def test_tiny_scene_files_do_not_depend_on_workers_or_scene_count(tmp_path, cache):
    """Two scenes in this process and on 2 worker processes: the same bytes; scene 0 is the golden scene."""
    runs = []
    for workers in (1, 2):
        generate_dataset(_tiny_scenario(), tmp_path / f"w{workers}", scenes=2, workers=workers)
        runs.append(digests(tmp_path / f"w{workers}"))
    assert runs[0] == runs[1]
    assert "test/000001/scene_gt.json" in runs[0]
    assert _scene_zero(runs[0]) == _scene_zero(json.loads(GOLDEN.read_text())["files"])


if __name__ == "__main__" and sys.argv[1:] == ["--record"]:
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        generate_dataset(_tiny_scenario(), Path(folder), scenes=1)
        GOLDEN.write_text(json.dumps({"versions": _versions(), "files": digests(Path(folder))}, indent=1) + "\n")
    print(f"wrote {GOLDEN}")
