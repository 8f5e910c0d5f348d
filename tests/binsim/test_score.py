"""``binsim score`` on the layouts bop_toolkit scores: models_eval only, depth only, workers, warnings."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from binsim.bop.reader import BopScene
from binsim.bop.results_csv import Estimate, bop_results_filename, format_results_csv
from binsim.cli import main as binsim_main
from binsim.runner.score_csv import score_results


@pytest.fixture(scope="module")
def dataset(generated_dataset, tiny_scenario):
    return generated_dataset("score-ds", tiny_scenario(instances=[3, 4]), 2)


def _shifted_gt(dataset, shift_m=(0.002, 0.0, 0.0)):
    """Every GT instance of every image, estimated 2 mm off (correct at some thresholds only)."""
    out = []
    for scene_id in (0, 1):
        scene = BopScene(dataset, "test", scene_id)
        for im_id in scene.image_ids():
            truth = scene.ground_truth(im_id)
            for obj_id, pose in zip(truth.obj_ids, truth.poses):
                moved = pose.copy()
                moved[:3, 3] += shift_m
                out.append(Estimate(scene_id, im_id, int(obj_id), 0.9, moved, 0.5))
    return out


@pytest.fixture(scope="module")
def estimates(dataset):
    return _shifted_gt(dataset)


@pytest.fixture(scope="module")
def reference(dataset, estimates):
    return score_results(dataset, "test", estimates)


def test_scores_are_between_zero_and_one_and_use_models_eval(reference):
    assert reference["models_folder"] == "models_eval" and reference["vsd_evaluated"]
    assert 0.0 < reference["AR"] < 1.0 and reference["n_targets"] > 0
    assert reference["warnings"] == []


def test_a_models_eval_only_dataset_scores_the_same(dataset, estimates, reference, tmp_path):
    copy = tmp_path / "tlesslike"
    shutil.copytree(dataset, copy)
    shutil.rmtree(copy / "models")
    assert score_results(copy, "test", estimates)["AR"] == reference["AR"]
    assert score_results(dataset, "test", estimates, models_folder="models")["AR"] == reference["AR"]


def test_a_depth_only_split_scores_the_same(dataset, estimates, reference, tmp_path):
    copy = tmp_path / "depthonly"
    shutil.copytree(dataset, copy)
    for scene in (copy / "test").iterdir():
        for sub in ("rgb", "gray", "mask", "mask_visib"):
            shutil.rmtree(scene / sub, ignore_errors=True)
    assert score_results(copy, "test", estimates)["AR"] == reference["AR"]


def test_two_workers_give_the_same_scores(dataset, estimates, reference):
    scores = score_results(dataset, "test", estimates, workers=2)
    assert {k: scores[k] for k in ("AR", "AR_VSD", "AR_MSSD", "AR_MSPD")} == {
        k: reference[k] for k in ("AR", "AR_VSD", "AR_MSSD", "AR_MSPD")
    }
    assert scores["per_target"] == reference["per_target"]


def test_non_targets_unknown_objects_and_duplicates_are_warned_about(dataset, estimates, tmp_path, capsys):
    extra = [Estimate(9, 0, 1, 0.5, estimates[0].pose, 0.5), Estimate(0, 0, 42, 0.5, estimates[0].pose, 0.5)]
    path = tmp_path / bop_results_filename("m", dataset.name, "test")
    text = format_results_csv([*estimates, *extra])
    lines = text.splitlines()
    path.write_text("\n".join([*lines, lines[1]]) + "\n")  # the first row again
    n = len(lines)
    assert binsim_main(["score", "--dataset", str(dataset), "--results", str(path), "--out", str(tmp_path / "s"),
                        "--no-vsd"]) == 0
    err = capsys.readouterr().err
    assert f"line {n}: obj_id 42 is not in" in err
    assert f"line {n - 1}: scene 9 image 0 obj_id 1 is not a target of the dataset; ignored" in err
    assert f"line {n + 1}: duplicates line 2 (same ids and pose); both are scored" in err
    scores = json.loads((tmp_path / "s" / "scores.json").read_text())
    assert len(scores["warnings"]) == 3


def test_a_csv_named_for_another_dataset_is_warned_of(dataset, estimates, tmp_path, capsys):
    path = tmp_path / "oracle_lmo-test.csv"
    path.write_text(format_results_csv(estimates))
    assert binsim_main(["score", "--dataset", str(dataset), "--results", str(path), "--out", str(tmp_path / "s"),
                        "--no-vsd"]) == 0
    warnings = [line for line in capsys.readouterr().err.splitlines() if line.startswith("binsim: warning:")]
    assert warnings == [f"binsim: warning: {path}: the name says dataset-split 'lmo-test' (bop_toolkit reads the "
                        f"dataset from it), but it is scored against {dataset.name!r} split 'test' "
                        f"({bop_results_filename('m', dataset.name, 'test')[2:-4]!r}); check --dataset and --split"]


@pytest.mark.parametrize("change, message", [
    (lambda t: t[0].__setitem__("inst_count", -1), "entry 0, field 'inst_count': expected an integer >= 0; got -1"),
    (lambda t: t[1].__setitem__("im_id", "0"), "entry 1, field 'im_id': expected an integer >= 0; got '0'"),
    (lambda t: t[0].pop("obj_id"), "entry 0: missing field 'obj_id'"),
    (lambda t: t.__setitem__(0, 7), "entry 0: expected a mapping with scene_id, im_id, obj_id, inst_count; got 7"),
])
def test_a_bad_targets_file_is_named_in_one_line(dataset, estimates, tmp_path, capsys, change, message):
    targets = json.loads((dataset / "test_targets_bop19.json").read_text())
    change(targets)
    path = tmp_path / "targets.json"
    path.write_text(json.dumps(targets))
    results = tmp_path / bop_results_filename("m", dataset.name, "test")
    results.write_text(format_results_csv(estimates))
    assert binsim_main(["score", "--dataset", str(dataset), "--results", str(results), "--targets", str(path),
                        "--out", str(tmp_path / "s"), "--no-vsd"]) == 2
    assert capsys.readouterr().err == f"binsim: error: {path} {message}\n"


def test_a_missing_models_folder_is_refused(dataset, estimates, tmp_path, capsys):
    path = tmp_path / "m_ds-test.csv"
    path.write_text(format_results_csv(estimates))
    code = binsim_main(["score", "--dataset", str(dataset), "--results", str(path), "--out", str(tmp_path / "s"),
                        "--models", "models_fine"])
    assert code == 2 and "no models folder" in capsys.readouterr().err


def test_exact_estimates_of_every_instance_score_one(dataset):
    scores = score_results(dataset, "test", _shifted_gt(dataset, (0.0, 0.0, 0.0)))
    assert scores["AR"] == pytest.approx(1.0)
    assert np.isclose(scores["AR_VSD"], 1.0)
