"""Generated datasets pass a checker written from BOP's format documentation (tests/binsim/bop_format_checker.py)."""

from __future__ import annotations

import json
import re
import shutil

import pytest

from binsim.bop.reader import BopScene
from binsim.bop.results_csv import Estimate
from binsim.runner.score_csv import score_results


@pytest.fixture(scope="module")
def classic(generated_dataset, tiny_scenario):
    return generated_dataset("classic", tiny_scenario(images_per_scene=2), 2)


@pytest.fixture(scope="module")
def xyz(generated_dataset, tiny_scenario):
    return generated_dataset("xyz", tiny_scenario(sensor={"name": "xyz_alm"}), 1, bop_sensor="xyz")


def test_the_classic_layout_conforms(classic, check_dataset):
    assert check_dataset(classic) == []
    camera = json.loads((classic / "camera.json").read_text())
    scene_camera = json.loads((classic / "test" / "000000" / "scene_camera.json").read_text())["0"]
    assert [camera[k] for k in ("fx", "cx", "fy", "cy")] == [scene_camera["cam_K"][i] for i in (0, 2, 4, 5)]
    assert (camera["width"], camera["height"]) == (160, 120)


def test_the_xyz_ibd_layout_conforms_and_reads_back(xyz, check_dataset):
    assert check_dataset(xyz, camtype="xyz") == []
    scene = xyz / "test" / "000000"
    assert {p.name for p in scene.iterdir()} >= {"gray_xyz", "depth_xyz", "mask_xyz", "mask_visib_xyz",
                                                "scene_gt_xyz.json", "scene_camera_xyz.json", "scene_gt_info_xyz.json"}
    assert not (scene / "scene_gt.json").exists() and (xyz / "camera_xyz.json").is_file()
    obs = BopScene(xyz, "test", 0, sensor="xyz").observation(0)
    assert obs.image.ndim == 2 and len(obs.obj_ids) == len(obs.masks_visib) > 0
    exact = [Estimate(0, 0, int(o), 1.0, pose, 0.1) for o, pose in zip(obs.obj_ids, obs.poses)]
    assert score_results(xyz, "test", exact, sensor="xyz")["AR"] == pytest.approx(1.0)


@pytest.mark.parametrize(
    "damage, problem",
    [
        (lambda root: (root / "camera.json").unlink(), "missing .*camera.json"),
        (lambda root: shutil.rmtree(root / "models_eval"), "missing .*models_eval"),
        (lambda root: (root / "test" / "000000" / "mask_visib" / "000000_000000.png").unlink(), "missing or unreadable"),
        (lambda root: _edit(root / "test_targets_bop19.json", lambda t: [{**t[0], "inst_count": 9}, *t[1:]]),
         "inst_count 9 but"),
        (lambda root: _edit(root / "test" / "000000" / "scene_gt_info.json",
                            lambda d: {**d, "0": [{**d["0"][0], "visib_fract": 0.5, "px_count_visib": 1}, *d["0"][1:]]}),
         r"visib_fract 0.5 != px_count_visib / px_count_all"),
    ],
)
def test_the_checker_finds_damage(classic, tmp_path, damage, problem, check_dataset):
    copy = tmp_path / "copy"
    shutil.copytree(classic, copy)
    damage(copy)
    problems = check_dataset(copy)
    assert any(re.search(problem, p) for p in problems), problems


def _edit(path, change):
    path.write_text(json.dumps(change(json.loads(path.read_text()))))


def test_models_eval_carries_the_textures_its_plys_name(tmp_path):
    from binsim.bop.dataset_files import write_models_eval

    models = tmp_path / "models"
    models.mkdir()
    header = "ply\nformat ascii 1.0\ncomment TextureFile obj_000001.png\nelement vertex 0\nend_header\n"
    (models / "obj_000001.ply").write_text(header)
    (models / "obj_000001.png").write_bytes(b"png bytes")
    (models / "models_info.json").write_text("{}")
    write_models_eval(models, tmp_path / "models_eval")
    assert (tmp_path / "models_eval" / "obj_000001.png").read_bytes() == b"png bytes"
    assert sorted(p.name for p in (tmp_path / "models_eval").iterdir()) == [
        "models_info.json", "obj_000001.ply", "obj_000001.png"]
