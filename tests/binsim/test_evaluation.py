"""``binsim eval`` / ``binsim score`` / ``binsim prench`` on a generated dataset."""

from __future__ import annotations

import json

import numpy as np
import pytest

from binsim.bop.reader import BopFormatError
from binsim.bop.results_csv import format_results_csv, read_results_csv
from binsim.cli import main as binsim_main
from binsim.methods.registry import UnknownMethodError, available_methods, get_method
from binsim.io.messages import BinsimWarning
from binsim.runner.records import RECORDS_FILE, bop_estimates, read_records
from binsim.runner.evaluate import evaluate_dataset
from binsim.runner.score_csv import score_results
from binsim.runner.summaries import method_summaries


def _bop_csv(records, method):
    return format_results_csv(bop_estimates(records, method))


@pytest.fixture(scope="module")
def dataset(tiny_dataset):
    return tiny_dataset(2, instances=[4, 5])


@pytest.fixture(scope="module")
def records(dataset, tmp_path_factory):
    return evaluate_dataset(dataset, ["oracle", "identity"], tmp_path_factory.mktemp("run"))


def test_oracle_is_perfect_and_identity_is_not(records):
    summaries = method_summaries(records)
    oracle, identity = summaries["oracle"]["overall"], summaries["identity"]["overall"]
    assert oracle["n_targets"] == identity["n_targets"] > 0
    assert oracle["ar"] == pytest.approx(1.0) and oracle["adds_accuracy"] == 1.0
    assert oracle["re_mean_deg"] < 1e-3 and oracle["te_mean_m"] < 1e-6
    assert identity["ar"] < 0.3
    assert set(summaries["oracle"]["by_difficulty"]) <= {"easy", "medium", "hard"}


def test_every_pair_is_recorded_with_its_prench_labels(records, dataset):
    oracle = [r for r in records if r.method == "oracle"]
    expected = 0
    for scene in ("000000", "000001"):
        prench = json.loads((dataset / "test" / scene / "prench.json").read_text())
        expected += sum(len(e["pairs"]) for entries in prench.values() for e in entries)
    assert len(oracle) == expected
    for r in oracle:
        assert r.difficulty in ("easy", "medium", "hard") and r.inst_count >= 4


def test_results_csv_scores_like_bop(records, dataset, tmp_path):
    path = tmp_path / "oracle.csv"
    path.write_text(_bop_csv(records, "oracle"))
    scores = score_results(dataset, "test", read_results_csv(path))
    # the anchors carry no estimate in a relative-pose run: recall = pairs / all instances
    pairs = sum(1 for r in records if r.method == "oracle")
    assert scores["n_targets"] > pairs
    assert scores["AR"] == pytest.approx(pairs / scores["n_targets"])
    for key in ("AR_MSSD", "AR_MSPD", "AR_VSD"):
        assert scores[key] == pytest.approx(scores["AR"])


def test_object_missing_from_models_info(dataset, tmp_path):
    path = tmp_path / "r.csv"
    path.write_text("scene_id,im_id,obj_id,score,R,t,time\n0,0,7,1.0,1 0 0 0 1 0 0 0 1,0 0 500,0.1\n")
    targets = tmp_path / "targets.json"
    targets.write_text(json.dumps([{"scene_id": 0, "im_id": 0, "obj_id": 7, "inst_count": 1}]))
    with pytest.raises(BopFormatError, match=r"models_info.json: no entry for obj_id 7"):
        score_results(dataset, "test", read_results_csv(path), targets_path=targets)


def test_an_interrupted_evaluation_resumes(dataset, tmp_path):
    evaluate_dataset(dataset, ["identity"], tmp_path, scenes=[0])
    lines = (tmp_path / RECORDS_FILE).read_text().splitlines()
    # simulate a kill in the middle of writing scene 1: a partial batch and a torn line
    (tmp_path / RECORDS_FILE).write_text("\n".join(lines + [lines[0].replace('"scene_id": 0', '"scene_id": 1'), '{"meth']) )
    with pytest.warns(BinsimWarning) as caught:
        records = evaluate_dataset(dataset, ["identity"], tmp_path)
    assert [str(w.message).split(": ", 1)[1] for w in caught] == [
        "a torn last line (an interrupted write), cut",
        "records without their batch's end line (an interrupted run), dropped; they are evaluated again"]
    assert {r.scene_id for r in records} == {0, 1}
    assert len([r for r in read_records(tmp_path / RECORDS_FILE) if r.scene_id == 0]) == len(lines) - 1


def test_registry_lists_methods_and_names_unknown_ones():
    assert {"oracle", "identity"} <= set(available_methods())
    with pytest.raises(UnknownMethodError, match=r"unknown method 'magic'; registered methods: .*oracle"):
        get_method("magic")


def test_cli_eval_score_and_prench(dataset, records, tmp_path, capsys):
    run = tmp_path / "run"
    assert binsim_main(["eval", str(dataset), "--method", "oracle", "--out", str(run), "--no-vsd"]) == 0
    out = capsys.readouterr().out
    oracle_row = next(line for line in out.splitlines() if line.startswith("| oracle |"))
    pairs = sum(1 for r in records if r.method == "oracle")
    # pairs, AR and AR_VSD (VSD not evaluated), AR_MSSD, AR_MSPD, AR w/o VSD, ADD(S): a perfect method
    assert oracle_row.split(" | ")[1:8] == [str(pairs), "-", "-", "100.0", "100.0", "100.0", "100.0"]
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["oracle"]["overall"]["n_targets"] == pairs and metrics["oracle"]["overall"]["ar_vsd"] is None
    # bop_toolkit's name: METHOD_DATASET-SPLIT.csv, the dataset name without BOP's separators
    csv_path = run / f"oracle_{dataset.name.replace('-', '')}-test.csv"
    assert binsim_main(["score", "--dataset", str(dataset), "--results", str(csv_path),
                        "--out", str(tmp_path / "s"), "--no-vsd"]) == 0
    scores = json.loads((tmp_path / "s" / "scores.json").read_text())
    # every pair's estimate is exact; the anchors carry none: recall = pairs / all valid instances
    assert scores["AR_VSD"] is None and scores["vsd_evaluated"] is False
    assert scores["AR_MSSD"] == pytest.approx(pairs / scores["n_targets"]) == scores["AR_MSPD"] == scores["AR"]
    # summary.md shows both numbers side by side, with their definitions
    summary = (run / "summary.md").read_text()
    row = next(line for line in summary.splitlines() if line.startswith(f"| oracle | {csv_path.name} |"))
    assert row.rstrip(" |").split(" | ")[2:6] == [str(pairs), "100.0", str(scores["n_targets"]), f"{100 * scores['AR']:.1f}"]
    assert "the anchors have no row and count as misses" in summary
    assert binsim_main(["eval", str(dataset), "--method", "nope", "--out", str(run)]) == 2
    assert "unknown method 'nope'" in capsys.readouterr().err


def test_cli_prench_recomputes_the_metadata_from_the_measured_depth(dataset, tmp_path, capsys):
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(dataset, copy)
    written = {}
    for scene in ("000000", "000001"):
        path = copy / "test" / scene / "prench.json"
        written[scene] = json.loads(path.read_text())
        path.unlink()
    assert binsim_main(["prench", str(copy)]) == 0
    counts = capsys.readouterr().out
    total = 0
    for scene, generated in written.items():
        recomputed = json.loads((copy / "test" / scene / "prench.json").read_text())
        assert recomputed.keys() == generated.keys()
        for im_id, entries in generated.items():
            for old, new in zip(entries, recomputed[im_id], strict=True):
                # the generator annotates with the ideal depth, binsim prench with the measured one
                assert (new["obj_id"], new["gt_ids"], new["anchor"]) == (old["obj_id"], old["gt_ids"], old["anchor"])
                assert [p["gt_id"] for p in new["pairs"]] == [p["gt_id"] for p in old["pairs"]]
                for a, b in zip(old["pairs"], new["pairs"]):
                    assert b["overlap"] == pytest.approx(a["overlap"], abs=0.05)
                total += len(new["pairs"])
    pairs_line, overlap_line = counts.splitlines()
    assert pairs_line.startswith("pairs: easy ")
    assert sum(int(n) for n in pairs_line.replace(",", " ").split()[2::2]) == total
    assert overlap_line == "overlap: symmetric"


def test_cli_prench_plain_overlap_is_recorded_in_every_entry(dataset, tmp_path, capsys):
    import shutil

    copy = tmp_path / "copy"
    shutil.copytree(dataset, copy)
    for overlap in ("plain", "symmetric"):
        assert binsim_main(["prench", str(copy), "--overlap", overlap]) == 0
        assert capsys.readouterr().out.splitlines()[-1] == f"overlap: {overlap}"
        table = json.loads((copy / "test" / "000000" / "prench.json").read_text())
        entries = [e for image in table.values() for e in image]
        assert entries and {e["overlap_kind"] for e in entries} == {overlap}
    with pytest.raises(SystemExit) as exit_info:
        binsim_main(["prench", str(copy), "--overlap", "mirror"])
    assert exit_info.value.code == 2 and "--overlap: invalid choice: 'mirror'" in capsys.readouterr().err


def test_image_problems_recompute_ignores_the_file_and_uses_the_image(dataset):
    from binsim.bop.models import DatasetModels
    from binsim.bop.reader import BopScene
    from binsim.runner.problems import image_problems

    scene = BopScene(dataset, "test", 0)
    models = DatasetModels(dataset)
    obs, from_file = image_problems(scene, 0, models=models)
    same_obs, computed = image_problems(scene, 0, models=models, recompute=True)
    assert same_obs.im_id == obs.im_id == 0 and len(computed) == len(from_file) >= 1
    entry = computed[0]
    assert entry["gt_ids"] == [g for g, o in enumerate(obs.obj_ids) if o == entry["obj_id"]]
    assert entry["anchor"] in entry["gt_ids"] and {p["gt_id"] for p in entry["pairs"]} == set(entry["gt_ids"]) - {entry["anchor"]}
    assert all(p["difficulty"] in ("easy", "medium", "hard") and 0.0 <= p["overlap"] <= 1.0 for p in entry["pairs"])


def test_a_scene_without_masks_names_the_missing_file(dataset, tmp_path):
    import shutil

    broken = tmp_path / "broken"
    shutil.copytree(dataset, broken)
    victim = broken / "test" / "000000" / "mask_visib" / "000000_000001.png"
    victim.unlink()
    with pytest.raises(BopFormatError, match=f"cannot read image {victim}"):
        evaluate_dataset(broken, ["identity"], tmp_path / "run", scenes=[0])


def test_a_method_that_refuses_an_image_fails_its_pairs_not_the_run():
    from binsim.methods.base import MethodInput
    from binsim.methods.groups import run_group

    class Refuses:
        name = "refuses"

        def estimate(self, problem):
            raise ValueError("at least 2 instances with enough depth points are needed")

    problem = MethodInput(image=np.zeros((4, 4, 3), np.uint8), depth_m=np.zeros((4, 4), np.float32),
                          K=np.eye(3), masks=np.zeros((3, 4, 4), bool), anchor=1)
    [(output, _)] = run_group({"refuses": Refuses()}, problem).values()
    assert output.poses == {} and set(output.failed) == {0, 2}
    assert "enough depth points" in output.failed[0]


def test_score_follows_bops_dataset_table_for_vsd(records, dataset, tmp_path):
    import shutil

    path = tmp_path / "oracle.csv"
    path.write_text(_bop_csv(records, "oracle"))
    xyzibd = tmp_path / "xyzibd"  # a dataset BOP scores without VSD, recognised by its folder name
    shutil.copytree(dataset, xyzibd)
    without = score_results(xyzibd, "test", read_results_csv(path))
    assert without["vsd_evaluated"] is False and without["AR_VSD"] is None
    assert without["AR"] == pytest.approx((without["AR_MSSD"] + without["AR_MSPD"]) / 2)
    default = score_results(dataset, "test", read_results_csv(path))
    assert default["vsd_evaluated"] is True and default["AR_VSD"] is not None


def test_visible_fraction_without_scene_gt_info_falls_back_to_the_masks(dataset, tmp_path):
    import shutil

    from binsim.bop.reader import BopScene

    with_info = BopScene(dataset, "test", 0).observation(0)
    copy = tmp_path / "no-info"
    shutil.copytree(dataset, copy)
    (copy / "test" / "000000" / "scene_gt_info.json").unlink()
    without = BopScene(copy, "test", 0).observation(0)
    ratio = without.masks_visib.sum(axis=(1, 2)) / without.masks.sum(axis=(1, 2))
    assert without.visib_fract == pytest.approx(ratio)
    # scene_gt_info's fractions come from the same renders: close to the mask ratio
    assert with_info.visib_fract == pytest.approx(ratio, abs=0.05)
