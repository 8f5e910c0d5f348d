"""Sweep files: expansion into points, and errors that name the file and the key."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

from binsim.study.regression import compare
from binsim.study.key_paths import SweepError
from binsim.study.spec import load_sweep, sweep_from_dict

BASE = {"name": "b", "objects": [{"family": "hex_nut"}], "instances": 3,
        "placement": {"mode": "bin", "inner_size_m": [0.2, 0.16]}, "camera": {"resolution": [160, 120]}}


def _sweep(**changes):
    data = {"name": "s", "base": copy.deepcopy(BASE), "axes": [{"key": "instances", "values": [2, 3]}],
            "methods": ["identity"]}
    data.update(changes)
    return data


def test_grid_and_zip_expand_into_validated_scenarios():
    grid = sweep_from_dict(_sweep(axes=[{"key": "instances", "values": [2, 3]},
                                        {"key": "camera.elevation_deg", "values": [90, [40, 50]]}]), source="g.yaml")
    assert [p.label for p in grid.points] == ["instances=2, camera.elevation_deg=90", "instances=2, camera.elevation_deg=[40,50]",
                                              "instances=3, camera.elevation_deg=90", "instances=3, camera.elevation_deg=[40,50]"]
    assert grid.points[1].scenario.camera.elevation_deg == (40.0, 50.0) and grid.points[2].scenario.instances == (3, 3)
    zipped = sweep_from_dict(_sweep(mode="zip", seed=7, axes=[{"key": "instances", "values": [2, 4]},
                                                              {"key": "scenes", "values": [1, 5]}]), source="z.yaml")
    assert [(p.scenario.instances, p.scenes, p.scenario.seed) for p in zipped.points] == [((2, 2), 1, 7), ((4, 4), 5, 7)]
    assert len({p.scenario.fingerprint() for p in zipped.points}) == 2


def test_sensor_axis_resolves_the_preset_per_point():
    sweep = sweep_from_dict(_sweep(axes=[{"key": "sensor", "values": ["ideal", "xyz_alm"]},
                                         {"key": "sensor.overrides.sigma_d_px", "values": [0.4]}]), source="s.yaml")
    ideal, xyz = sweep.points
    assert ideal.scenario.sensor.name == "ideal" and xyz.scenario.sensor.overrides == {"sigma_d_px": 0.4}
    assert ideal.scenario.camera.fx != xyz.scenario.camera.fx  # K scaled from each preset at 160 x 120


@pytest.mark.parametrize("changes, message", [
    ({"axes": [{"key": "camera.elevation", "values": [90]}]}, r"s\.yaml: axes\[0\]\.key = 'camera\.elevation': 'elevation' is not a key of camera; allowed: \[.*'elevation_deg'"),
    ({"axes": [{"key": "fill", "values": [1]}]}, r"axes\[0\]\.key = 'fill': 'fill' is not a scenario key; allowed: .*'instances'"),
    ({"axes": [{"key": "instances", "values": []}]}, r"axes\[0\]\.values must be a non-empty list"),
    ({"axes": [{"key": "instances", "values": [500]}]}, r"s\.yaml point 0 \(instances=500\).*instances = 500 must satisfy"),
    ({"methods": ["prose", "nope"]}, r"methods\[1\] = 'nope' is not a registered method; allowed: \[.*'prose'"),
    ({"methods": [{"name": "prose", "opts": {}}]}, r"methods\[0\]: unknown key\(s\) \['opts'\]; allowed keys: \['name', 'options'\]"),
    ({"mode": "product"}, r"mode = 'product' is not one of the allowed values \['grid', 'zip'\]"),
    ({"mode": "zip", "axes": [{"key": "instances", "values": [2, 3]}, {"key": "seed", "values": [1]}]}, r"equal numbers of values in zip mode"),
    ({"scenes": 0}, r"scenes = 0 is outside the allowed range"),
    ({"colour": 1}, r"unknown key\(s\) \['colour'\]"),
    ({"base": "missing.yaml"}, r"base = 'missing\.yaml': cannot read"),
    ({"overrides": {"scenes": 2}}, r"overrides\.scenes: set 'scenes' at the top level"),
    ({"methods": [{"name": "prose", "options": {"sync_iteratons": 8}}]},
     r"s\.yaml: methods\[0\]\.options\.sync_iteratons is not an option of 'prose'; allowed: \[.*'sync_iterations'"),
    ({"methods": [{"name": "prose", "options": {"sync_iterations": 0}}]},
     r"methods\[0\]\.options are refused by 'prose': .*sync_iterations"),
    ({"methods": ["identity", "oracle"], "gain": {"before": "identity", "after": "prose"}},
     r"gain\.after = 'prose' is not one of the sweep's methods \['identity', 'oracle'\]"),
    ({"methods": ["identity"], "gain": {"before": "identity", "after": "identity"}}, r"gain\.after must differ"),
    ({"gain": {"before": "identity", "after": "oracle", "by": 1}}, r"gain: unknown key\(s\) \['by'\]"),
    ({"base": {**BASE, "objects": [{"family": "hex_nut", "instances": [2, 3]}]}},
     r"s\.yaml: sets instances, but .* gives objects\[0\] \(hex_nut\) their own instances, which replace"),
])
def test_errors_name_the_file_and_the_key(changes, message):
    with pytest.raises(SweepError, match=message):
        sweep_from_dict(_sweep(**changes), source="s.yaml")


def test_the_gain_pair_comes_from_the_sweep_file():
    sweep = sweep_from_dict(_sweep(methods=["identity", "oracle"], gain={"before": "identity", "after": "oracle"}))
    assert (sweep.gain.before, sweep.gain.after) == ("identity", "oracle")
    assert sweep_from_dict(_sweep()).gain is None


def test_base_files_resolve_next_to_the_sweep_file(tmp_path):
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(BASE))
    (tmp_path / "sweep.yaml").write_text(yaml.safe_dump(_sweep(base="base.yaml")))
    sweep = load_sweep(tmp_path / "sweep.yaml")
    assert str(tmp_path / "base.yaml") in sweep.points[0].scenario.source


def _results(points):
    return {"points": [{"label": label, "methods": {"prose": {"ar": {"value": v, "low": v - 0.1, "high": high}}}}
                       for label, v, high in points]}


def test_compare_flags_a_baseline_above_the_upper_bound_plus_tolerance():
    new = _results([("a", 0.40, 0.45), ("b", 0.40, 0.45)])
    baseline = _results([("a", 0.47, 0.5), ("b", 0.44, 0.5), ("gone", 0.9, 1.0)])
    regressions, unmatched = compare(new, baseline, tolerance=0.01)
    assert [(r.point, r.method) for r in regressions] == [("a", "prose")]
    assert unmatched == ["gone / prose"]
    assert compare(new, baseline, tolerance=0.05)[0] == []


def test_masks_axis_takes_gt_the_segmenter_or_noise_parameters():
    sweep = sweep_from_dict(_sweep(axes=[{"key": "masks", "values": ["gt", {"name": "low", "jitter_px": 1},
                                                                     "segmenter"]}]), source="m.yaml")
    gt, low, seg = sweep.points
    assert [p.label for p in sweep.points] == ["masks=gt", "masks=low", "masks=segmenter"]
    assert (gt.masks.kind, seg.masks.kind, low.masks.kind, low.masks.noise.jitter_px) == ("gt", "segmenter", "noise", 1.0)
    assert low.masks.tag.startswith("noise-") and gt.scenario.fingerprint() == low.scenario.fingerprint()
    assert sweep_from_dict(_sweep(masks="segmenter"), source="m.yaml").points[0].masks.kind == "segmenter"
    with pytest.raises(SweepError, match=r"m.yaml: axes: masks: unknown key\(s\) \['jiter_px'\]"):
        sweep_from_dict(_sweep(axes=[{"key": "masks", "values": [{"jiter_px": 1}]}]), source="m.yaml")
    with pytest.raises(SweepError, match=r"m.yaml: masks must be one of \['gt', 'segmenter'\] or a mapping"):
        sweep_from_dict(_sweep(masks="sam"), source="m.yaml")


def test_the_masks_sweep_file_loads():
    sweep = load_sweep(Path(__file__).resolve().parents[2] / "scenarios" / "sweep_masks.yaml")
    assert [p.masks.kind for p in sweep.points] == ["gt", "noise", "noise", "segmenter"] * 2
    assert [p.scenario.name for p in sweep.points] == ["quick"] * 4 + ["icmi_like"] * 4
