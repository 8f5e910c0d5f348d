"""``binsim stress`` end to end on the tiny sweep: outputs, plots, reuse, regression mode."""

from __future__ import annotations

import csv
import json

import cv2
import numpy as np
import pytest

import binsim.generation.dataset
from binsim.cli import main as binsim_main
from binsim.eval.scoring import summarize
from binsim.runner.records import read_records
from binsim.study.stats import pair_scores

from .conftest import TINY_SWEEP


def _stress(out, *extra):
    return binsim_main(["stress", str(TINY_SWEEP), "--out", str(out), *extra])


def test_every_output_file_is_written(tiny_run):
    for name in ("results.csv", "results.md", "results.json", "report.html"):
        assert (tiny_run / name).stat().st_size > 0, name
    results = json.loads((tiny_run / "results.json").read_text())
    assert [p["id"] for p in results["points"]] == ["p00", "p01"]
    for point in results["points"]:
        assert set(point["methods"]) == {"prose-coarse", "prose"}
        assert point["gain"]["low"] <= point["gain"]["value"] <= point["gain"]["high"]
        assert point["inst_count"]["max"] == 3 and 0 < point["visib_fract"]["mean"] <= 1
    rows = list(csv.DictReader((tiny_run / "results.csv").open()))
    assert len(rows) == 4 and {"ar", "ar_low", "ar_high", "gain", "visib_median", "camera.elevation_deg"} <= set(rows[0])
    assert "| p01 |" in (tiny_run / "results.md").read_text()
    assert set(results["prench_stats"]) == {"p00", "p01"}
    for point in results["points"]:  # the PRENCH statistics of the scenes each point evaluated
        stats = results["prench_stats"][point["id"]]
        assert stats["images"] >= point["scenes"] and stats["instances"]["max"] == point["inst_count"]["max"]
    assert "PRENCH statistics" in (tiny_run / "report.html").read_text()
    assert "| statistic | p00 " in (tiny_run / "results.md").read_text()
    pngs = sorted((tiny_run / "plots").glob("*.png")) + sorted((tiny_run / "qualitative").glob("*.png"))
    names = {p.name for p in pngs}
    assert {"ar_vs_instances.png", "gain_vs_instances.png", "ar_by_difficulty.png", "ar_vs_visible_fraction.png",
            "ar_vs_camera_elevation_deg.png", "runtime_vs_instances.png", "precision_vs_instances.png",
            "precision_vs_rotation.png", "correspondences.png", "pose_0.png"} <= names
    assert (tiny_run / "report.html").read_text().count("data:image/png;base64,") == len(pngs)


def test_correspondence_precision_per_stage_is_pooled_per_instance_count(tiny_run):
    results = json.loads((tiny_run / "results.json").read_text())
    by_count = results["pooled"]["precision_by_inst_count"]
    assert set(by_count) == {"prose-coarse", "prose"}
    # pipeline order; prose-coarse runs no synchronisation
    stages = lambda method: [f["stage"] for f in by_count[method]["3"]["stages"]]  # noqa: E731
    assert stages("prose") == ["appearance", "geometry", "coarse", "sync", "registration_input", "ransac_inliers"]
    assert stages("prose-coarse") == ["appearance", "geometry", "coarse", "registration_input", "ransac_inliers"]
    for figures in by_count["prose"]["3"]["stages"]:
        assert figures["pairs"] == 4 and 0.0 <= figures["chance"] <= 1.0 and 0.0 <= figures["precision"] <= 1.0
    assert 0.0 < by_count["prose"]["3"]["covisibility"] <= 1.0
    assert "Correspondence precision per stage" in (tiny_run / "results.md").read_text()


def test_correspondence_precision_is_pooled_per_relative_rotation(tiny_run):
    results = json.loads((tiny_run / "results.json").read_text())
    by_rotation = results["pooled"]["summaries"]["prose"]["correspondences_by_rotation"]
    assert by_rotation and set(by_rotation) <= {"0-30", "30-60", "60-90", "90-180"}
    pairs = [next(f["pairs"] for f in summary["stages"] if f["stage"] == "coarse") for summary in by_rotation.values()]
    coarse_pairs = {count: next(f["pairs"] for f in summary["stages"] if f["stage"] == "coarse")
                    for count, summary in results["pooled"]["precision_by_inst_count"]["prose"].items()}
    assert sum(pairs) == sum(coarse_pairs.values())  # every pair with matches lands in one bin
    assert "per relative rotation" in (tiny_run / "results.md").read_text()
    assert "per relative rotation" in (tiny_run / "report.html").read_text()


def test_pooled_figures_count_the_pairs_of_every_point(tiny_run):
    # the points' datasets reuse scene and image ids: a pair is known by its point too
    results = json.loads((tiny_run / "results.json").read_text())
    pairs = sum(point["methods"]["prose"]["ar"]["n"] for point in results["points"])
    pooled = results["pooled"]
    assert pooled["by_inst_count"]["prose"]["3"]["n"] == pairs == pooled["gain_rank_correlation"]["n"]
    mean = sum(p["methods"]["prose"]["ar"]["value"] * p["methods"]["prose"]["ar"]["n"] for p in results["points"]) / pairs
    assert pooled["by_inst_count"]["prose"]["3"]["value"] == pytest.approx(mean)


def test_report_leads_with_the_answer_and_folds_the_details(tiny_run):
    page = (tiny_run / "report.html").read_text()
    order = ["<table id='headline-table'>", "Gain vs instance count over", "<figure id='main-plot'>",
             "Difficulty and visible fraction", "Runtime and correspondence precision",
             "<details><summary>Precision per stage", "<td class='text'>registration_input</td>", "Qualitative"]
    assert [page.index(marker) for marker in order] == sorted(page.index(marker) for marker in order)
    headline = page[page.index("<table id='headline-table'>"):page.index("</table>")]
    assert headline.count("<tr>") == 3 and "prose AR [CI]" in headline and "gain prose - prose-coarse [CI]" in headline
    captions = page.split("<figcaption>")[1:]
    assert len(captions) == page.count("<img") and all("Read: " in c.split("</figcaption>")[0] for c in captions)


def test_plots_are_non_empty_images(tiny_run):
    for png in sorted((tiny_run / "plots").glob("*.png")) + sorted((tiny_run / "qualitative").glob("*.png")):
        image = cv2.imread(str(png))
        assert image is not None and min(image.shape[:2]) >= 100, png.name
        assert image.astype(np.float64).var() > 50.0, f"{png.name} looks blank"


def test_pair_scores_average_to_the_bop_ar(tiny_run):
    for path in sorted(tiny_run.glob("eval/*/*/records.jsonl")):
        targets = [r.target() for r in read_records(path)]
        assert np.mean(pair_scores(targets)) == pytest.approx(summarize(targets).ar, abs=1e-12)
        assert np.mean(pair_scores(targets, vsd=False)) == pytest.approx(summarize(targets).ar_without_vsd, abs=1e-12)


def test_rerun_reuses_data_and_gives_identical_results(tiny_run, monkeypatch):
    # scene folders (the manifest and targets file are rewritten from them on every call)
    scene_files = sorted(p for p in (tiny_run / "datasets").glob("*/test/**/*") if p.is_file())
    assert len(scene_files) >= 2 * 6
    before = {p: p.stat().st_mtime_ns for p in scene_files}
    results = (tiny_run / "results.json").read_bytes()

    def no_generation(*args, **kwargs):
        raise AssertionError("a scene was generated again")

    monkeypatch.setattr(binsim.generation.dataset, "generate_and_write_scene", no_generation)
    assert _stress(tiny_run) == 0
    assert {p: p.stat().st_mtime_ns for p in before} == before
    assert (tiny_run / "results.json").read_bytes() == results  # same records, same seeded bootstrap


def test_regression_mode_passes_on_its_own_results_and_fails_on_a_better_baseline(tiny_run, tmp_path, capsys):
    own = tmp_path / "own.json"
    own.write_bytes((tiny_run / "results.json").read_bytes())
    assert _stress(tiny_run, "--compare", str(own), "--tolerance", "0") == 0
    doctored = json.loads(own.read_text())
    point = doctored["points"][1]
    ar = point["methods"]["prose"]["ar"]
    ar["value"] = ar["high"] + 0.05 + 1e-6
    (tmp_path / "doctored.json").write_text(json.dumps(doctored))
    capsys.readouterr()
    assert _stress(tiny_run, "--compare", str(tmp_path / "doctored.json"), "--tolerance", "0.05") == 1
    err = capsys.readouterr().err
    assert "REGRESSION" in err and point["label"] in err and "prose:" not in err.split(point["label"])[0]
    assert doctored["points"][0]["label"] + " / prose" not in err


def test_records_of_other_code_are_refused_and_force_evaluates_them_again(tiny_run, tmp_path, capsys):
    import shutil

    run = tmp_path / "run"
    shutil.copytree(tiny_run, run)
    stale = sorted((run / "eval").glob("*/prose-*/fingerprint.json"))[0]
    fingerprint = json.loads(stale.read_text())
    fingerprint["methods"]["prose"]["code_sha256"] = "an older prose"
    stale.write_text(json.dumps(fingerprint))
    capsys.readouterr()
    assert _stress(run) == 2
    err = capsys.readouterr().err
    assert f"{stale.parent} holds records of another run (methods.prose.code_sha256: 'an older prose' here" in err
    assert _stress(run, "--force") == 0
    assert json.loads(stale.read_text())["methods"]["prose"]["code_sha256"] != "an older prose"
    assert (run / "results.csv").read_text() == (tiny_run / "results.csv").read_text()


def test_error_bars_of_a_zero_width_interval_that_misses_its_mean_by_rounding_are_drawn(tmp_path):
    from binsim.report import plots

    # one image: value and bounds summed in different orders (seen in a synth-prench run)
    interval = {"value": 0.08958333333333335, "low": 0.08958333333333333, "high": 0.08958333333333333,
                "n": 8, "confidence": 0.95}
    value, err = plots._yerr([interval])
    assert err.shape == (2, 1) and (err >= 0).all() and value[0] == pytest.approx(8.958333333333)
    results = {"ar_kind": "AR", "pooled": {"by_inst_count": {"prose": {"5": interval}}}}
    assert plots.ar_vs_instances(results, tmp_path / "ar.png").stat().st_size > 0


def test_force_clears_an_evaluation_folder_that_points_share_once(tmp_path, monkeypatch):
    """Points of one scenario (a ``scenes`` axis) share their evaluation folders: ``force`` discards
    their records for the first point only, so the second does not discard the first's."""
    import yaml

    import binsim.study.run as study_run
    from binsim.study.spec import sweep_from_dict

    data = yaml.safe_load(TINY_SWEEP.read_text())
    data.update(axes=[{"key": "scenes", "values": [1, 2]}], methods=[{"name": "oracle"}, {"name": "identity"}],
                gain={"before": "identity", "after": "oracle"})
    sweep = sweep_from_dict(data, source="sweep.yaml", folder=TINY_SWEEP.parent)
    calls = []
    monkeypatch.setattr(study_run, "generate_dataset", lambda *args, **kwargs: None)
    monkeypatch.setattr(study_run, "evaluate_dataset",
                        lambda dataset, methods, folders, **kwargs: calls.append((folders, kwargs["force"])) or [])
    study_run.run_points(sweep, tmp_path, force=True)
    (first, _), (second, _) = calls  # one evaluation per point, of both methods, each into its folder
    assert first == second and len(set(first.values())) == 2  # the two points, the same two folders
    assert [force for _, force in calls] == [True, False]


def test_runtime_and_precision_plots_draw_few_series(tiny_run, monkeypatch, tmp_path):
    from binsim.report import plots

    drawn = []
    monkeypatch.setattr(plots, "save_figure", lambda fig, path: drawn.append(fig) or path)
    results = json.loads((tiny_run / "results.json").read_text())
    plots.runtime_vs_instances(results, tmp_path / "runtime.png")
    (ax,) = drawn.pop().axes
    totals = {}
    for by_count in results["pooled"]["timings_by_inst_count"].values():
        for stage, seconds in by_count["3"].items():
            totals[stage] = totals.get(stage, 0.0) + seconds
    slowest = sorted(totals, key=totals.get, reverse=True)[:3]
    assert [t.get_text() for t in ax.get_legend().get_texts()] == [*slowest, "other"] and len(totals) == 8
    plots.precision_vs_instances(results, tmp_path / "precision.png")
    panels = drawn.pop().axes
    assert sorted(ax.get_title().split(" (")[0] for ax in panels) == ["prose", "prose-coarse"]
    assert all([t.get_text() for t in ax.get_legend().get_texts()] == ["3"] for ax in panels)  # one series per count
