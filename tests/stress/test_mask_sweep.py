"""A sweep over the masks the methods see: GT, noisy, segmenter; AR against mask quality."""

from __future__ import annotations

import json

import pytest

from binsim.study.outputs import write_outputs
from binsim.study.run import run_points
from binsim.study.spec import sweep_from_dict

SWEEP = {
    "name": "masks-tiny",
    "base": {"name": "tiny-nuts", "objects": [{"family": "hex_nut"}], "instances": 4,
             "placement": {"mode": "bin", "inner_size_m": [0.2, 0.16], "wall_height_m": 0.05},
             "camera": {"resolution": [160, 120], "fx": 160, "fy": 160, "distance_m": [0.4, 0.45],
                        "elevation_deg": [75, 90]}},
    "seed": 0, "scenes": 1, "vsd": False,
    "axes": [{"key": "masks", "values": ["gt", {"name": "eroded", "erosion_px": 2}, "segmenter"]}],
    "methods": ["oracle", {"name": "prose-coarse", "options": {"n_samples": 64, "crop_size": 112,
                                                               "ransac_iterations": 2000}}],
    "bootstrap": {"samples": 20}, "qualitative": {"pairs": 0, "method": "prose-coarse"},
}


@pytest.fixture(scope="module")
def mask_run(tmp_path_factory):
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.getbasetemp() / "xdg-cache"))
        out = tmp_path_factory.mktemp("mask-sweep")
        sweep = sweep_from_dict(SWEEP, source="masks-tiny.yaml")
        runs = run_points(sweep, out)
        write_outputs(sweep, runs, out)
        yield sweep, out


def test_points_carry_the_quality_of_their_masks_and_the_report_shows_ar_against_it(mask_run):
    sweep, out = mask_run
    results = json.loads((out / "results.json").read_text())
    gt, eroded, segmenter = results["points"]
    assert gt["mask_quality"] is None and gt["masks"] == "gt"
    assert 0.0 < eroded["mask_quality"]["mean_iou"] < 1.0 and segmenter["masks"] == "segmenter"
    assert gt["methods"]["oracle"]["overall"]["ar_without_vsd"] == pytest.approx(1.0)
    assert (out / "plots" / "ar_vs_mask_iou.png").stat().st_size > 0
    assert "AR against the quality of the masks" in (out / "results.md").read_text()
    assert "AR against mask quality" in (out / "report.html").read_text()
    assert "mask_iou" in (out / "results.csv").read_text().splitlines()[0]


def test_a_rerun_reuses_the_mask_folders(mask_run):
    sweep, out = mask_run
    tables = sorted((out / "masks").glob("*/*/test/*/mask_pred.json"))
    assert len(tables) == 2
    stamps = [p.stat().st_mtime_ns for p in tables]
    run_points(sweep, out)
    assert [p.stat().st_mtime_ns for p in tables] == stamps
