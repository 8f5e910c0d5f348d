"""A corpus of bad inputs to the ``binsim`` commands: each exits 2 with one line that names the
file or option and the field, with long values cut; never a traceback, a hang or a blow-up."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from binsim.cli import main as binsim_main

REPO = Path(__file__).resolve().parents[2]

SCENARIO = """\
name: tiny
seed: 0
objects: [{family: hex_nut}]
instances: [3, 4]
placement: {mode: bin, inner_size_m: [0.2, 0.16], wall_height_m: 0.05}
camera: {resolution: [160, 120], fx: 160, fy: 160, distance_m: [0.4, 0.45], elevation_deg: [75, 90]}
physics: {timestep_s: 0.002}
"""

#: 9 x 9 x ... nested aliases: 340 bytes that expand to 9**9 strings ("billion laughs").
ALIAS_BOMB = 'a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n' + "".join(
    f"{chr(98 + i)}: &{chr(98 + i)} [{','.join(['*' + chr(97 + i)] * 9)}]\n" for i in range(8)
)

TINY_SWEEP = (REPO / "scenarios" / "sweep_tiny.yaml").read_text()

#: Longest message accepted: values are quoted shortened, so a line stays readable.
MAX_MESSAGE_CHARS = 400


def _replace(old: str, new: str) -> str:
    assert old in SCENARIO
    return SCENARIO.replace(old, new)


# (case id, scenario text or bytes, extra argv, text the message must contain)
SCENARIO_CASES = [
    ("fx-nan", _replace("fx: 160,", "fx: .nan,"), [], "camera.fx"),
    ("fx-inf", _replace("fx: 160,", "fx: .inf,"), [], "camera.fx"),
    ("cx-nan", _replace("fy: 160,", "fy: 160, cx: .nan,"), [], "camera.cx"),
    ("timestep-nan", _replace("timestep_s: 0.002", "timestep_s: .nan"), [], "physics.timestep_s"),
    ("settle-window-nan", _replace("timestep_s: 0.002", "settle_window_s: .nan"), [], "physics.settle_window_s"),
    ("distance-nan", _replace("distance_m: [0.4, 0.45]", "distance_m: [.nan, 0.45]"), [], "camera.distance_m"),
    ("instances-float", _replace("instances: [3, 4]", "instances: [3, 4.5]"), [], "instances"),
    ("duplicate-key", _replace("seed: 0\n", "seed: 0\nseed: 1\n"), [], "duplicate key 'seed'"),
    ("duplicate-nested-key", _replace("fx: 160,", "fx: 160, fx: 170,"), [], "duplicate key 'fx'"),
    ("binary-garbage", bytes(range(256)) * 4, [], "not UTF-8"),
    ("alias-bomb", ALIAS_BOMB, [], "aliases expand the document"),
    ("alias-bomb-in-a-field", _replace("name: tiny\n", ALIAS_BOMB + "name: *i\n"), [], "aliases expand the document"),
    ("recursive-alias", _replace("name: tiny\n", "name: &n [*n]\n"), [], "refers to its own anchor"),
    ("huge-value", _replace("name: tiny\n", f"name: {list(range(20000))}\n"), [], "name"),
    ("unknown-long-key", _replace("seed: 0\n", f"seed: 0\n{'k' * 1000}: 1\n"), [], "unknown key"),
    ("long-yaml-syntax-error", _replace("seed: 0\n", f"seed: 0\n{'k' * 5000}: 1\n"), [], "not valid YAML"),
    ("not-a-mapping", "- 1\n- 2\n", [], "must be a mapping"),
    ("empty-file", "", [], "must be a mapping"),
    ("resolution-too-large", _replace("[160, 120]", "[16384, 120]"), [], "camera.resolution"),
    ("memory-per-scene",
     _replace("seed: 0\n", "seed: 0\nimages_per_scene: 1000\n").replace("[160, 120]", "[8192, 8192]"),
     [], "camera.resolution = [8192, 8192] with images_per_scene = 1000 needs about"),
    ("camera-sees-no-instance", _replace("fx: 160, fy: 160, distance_m: [0.4, 0.45]", "fx: 10, fy: 10, distance_m: [9.5, 10]"),
     ["--scenes", "1"], "the camera of scene 0 sees no instance (camera.distance_m = [9.5, 10.0]"),
    ("scenes-0", SCENARIO, ["--scenes", "0"], "--scenes must be between 1 and 100000; got 0"),
    ("scenes-huge", SCENARIO, ["--scenes", "10000000"], "--scenes must be between 1 and 100000; got 10000000"),
    ("workers-0", SCENARIO, ["--workers", "0"], "--workers must be between 1 and"),
    ("images-per-scene-0", SCENARIO, ["--images-per-scene", "0"], "images_per_scene"),
    ("prench-overlap", _replace("seed: 0\n", "seed: 0\nprench: {overlap: mirror}\n"), [],
     "scenario.yaml: prench.overlap = 'mirror' is not one of the allowed values ['symmetric', 'plain']"),
    ("prench-mix-sum", _replace("seed: 0\n", "seed: 0\nprench: {mix: {easy: 0.5, medium: 0.5, hard: 0.5}}\n"), [],
     "scenario.yaml: prench.mix fractions must sum to 1"),
    ("prench-mix-missing", _replace("seed: 0\n", "seed: 0\nprench: {mix: {easy: 0.5, medium: 0.5}}\n"), [],
     "scenario.yaml: prench.mix must give every difficulty ['easy', 'medium', 'hard']; missing ['hard']"),
    ("prench-mix-unknown-bin", _replace("seed: 0\n", "seed: 0\nprench: {mix: {easy: 1, trivial: 0}}\n"), [],
     "scenario.yaml: prench.mix: unknown key(s) ['trivial']"),
    ("prench-mix-negative", _replace("seed: 0\n", "seed: 0\nprench: {mix: {easy: 1.2, medium: -0.2, hard: 0}}\n"),
     [], "scenario.yaml: prench.mix.easy = 1.2 is outside the allowed range [0.0, 1.0]"),
    ("prench-candidates-without-mix", _replace("seed: 0\n", "seed: 0\nprench: {candidates: 3}\n"), [],
     "scenario.yaml: prench.candidates needs prench.mix"),
    ("prench-candidates-1", _replace("seed: 0\n", "seed: 0\nprench: {mix: {easy: 1, medium: 0, hard: 0}, "
                                                   "candidates: 1}\n"), [],
     "scenario.yaml: prench.candidates = 1 is outside the allowed range [2, 64]"),
    ("instances-weights-length", _replace("instances: [3, 4]", "instances: {values: [3, 4], weights: [1]}"), [],
     "scenario.yaml: instances.weights must be 2 finite numbers >= 0"),
    ("instances-weights-zero", _replace("instances: [3, 4]", "instances: {values: [3, 4], weights: [0, 0]}"), [],
     "scenario.yaml: instances.weights must be 2 finite numbers >= 0 (one per value) with a positive sum"),
    ("instances-values-repeated", _replace("instances: [3, 4]", "instances: {values: [3, 3], weights: [1, 1]}"), [],
     "scenario.yaml: instances.values must be a non-empty list of distinct integers in [1, 200]"),
    ("instances-unknown-key", _replace("instances: [3, 4]", "instances: {values: [3], weights: [1], bins: 2}"), [],
     "scenario.yaml: instances: unknown key(s) ['bins']"),
]


def _assert_one_clean_line(status: int, err: str, expected: str, tmp) -> None:
    """Exit 2, one line, ``expected`` in it, and short once the test's folder is left out."""
    assert status == 2, err
    assert "Traceback" not in err and err.count("\n") == 1, err
    assert expected in err, err
    short = err.replace(str(tmp), "")
    assert len(short) <= MAX_MESSAGE_CHARS, f"{len(short)} characters: {short[:200]}..."


@pytest.mark.parametrize("text, argv, expected", [c[1:] for c in SCENARIO_CASES], ids=[c[0] for c in SCENARIO_CASES])
def test_a_bad_scenario_fails_with_one_line(tmp_path, capsys, text, argv, expected):
    path = tmp_path / "scenario.yaml"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    status = binsim_main(["generate", str(path), "--out", str(tmp_path / "ds"), *argv])
    err = capsys.readouterr().err
    _assert_one_clean_line(status, err, expected, tmp_path)
    assert str(path) in err or expected.startswith("--")


@pytest.mark.parametrize("text, expected", [
    (bytes(range(256)) * 4, "not UTF-8"),
    (ALIAS_BOMB, "aliases expand the document"),
    ("points: {}\npoints: {}\n", "duplicate key 'points'"),
    (TINY_SWEEP.replace("[160, 120], fx: 160", "[8192, 8192], fx: 8192")
     .replace("instances: 3", "instances: 3\n  images_per_scene: 1000"),
     "camera.resolution = [8192, 8192] with images_per_scene = 1000 needs about"),
    (TINY_SWEEP.replace("    values: [[80, 90], [60, 70]]",
                        f"    values: {[[80, 90]] * 1000}\n  - key: camera.azimuth_deg\n    values: {[[0, 10]] * 1000}"),
     "sweep.yaml: axes expand to 1000000 points (grid: '1000 camera.elevation_deg x 1000 camera.azimuth_deg'); "
     "a sweep has at most 1000"),
    (TINY_SWEEP.replace("sync_rank: 16}", "sync_rank: 16, appearance_rotations: 1000000}"),
     "methods[1].options are refused by 'prose': ProseConfig.appearance_rotations must be an integer in [1, 36]"),
    (TINY_SWEEP.replace("scenes: 1\n", "scenes: 1000000\n"), "scenes = 1000000 is outside the allowed range [1, 100000]"),
    (TINY_SWEEP.replace("axes:\n", "axes:\n  - key: scenes\n    values: [1, 1000000]\n"),
     "axes: scenes values must be integers in [1, 100000]; got 1000000"),
], ids=["binary-garbage", "alias-bomb", "duplicate-key", "memory-per-scene", "million-points", "rotations-million",
        "scenes-million", "axis-scenes-million"])
def test_a_bad_sweep_file_fails_with_one_line(tmp_path, capsys, text, expected):
    path = tmp_path / "sweep.yaml"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    status = binsim_main(["stress", str(path), "--out", str(tmp_path / "run")])
    _assert_one_clean_line(status, capsys.readouterr().err, expected, tmp_path)


def test_a_sweep_may_give_onnx_providers_as_a_yaml_list(tmp_path):
    from binsim.study.spec import load_sweep

    path = tmp_path / "sweep.yaml"
    path.write_text(TINY_SWEEP.replace("sync_rank: 16}", "sync_rank: 16, providers: [CPUExecutionProvider]}"))
    assert load_sweep(path).methods[1].options["providers"] == ["CPUExecutionProvider"]


@pytest.mark.parametrize("argv, expected", [
    (["assets", "preview", "--resolution", "100000", "100", "--out", "{tmp}/p.png"],
     "--resolution W must be between 16 and 8192; got 100000"),
    (["sensors", "check", "--frames", "100000000", "--out", "{tmp}/check"], "--frames must be between 1 and 1000"),
    (["sensors", "check", "--scale", "50", "--out", "{tmp}/check"], "--scale must be between 0.05 and 1; got 50.0"),
    (["sensors", "compare", "{tmp}", "--scale", "1000", "--out", "{tmp}/c.png"], "--scale must be between 0.05 and 1"),
    (["score", "--dataset", "{tmp}", "--results", "{tmp}/r.csv", "--out", "{tmp}/s", "--workers", "100000"],
     "--workers must be between 1 and"),
    (["eval", "{tmp}", "--method", "oracle", "--out", "{tmp}/run", "--workers", "100000"], "--workers must be between 1 and"),
    (["eval", "{tmp}", "--method", "oracle", "--out", "{tmp}/run", "--scheduler", "local:100000"],
     "--scheduler local:K must be between 1 and"),
    (["stress", str(REPO / "scenarios" / "sweep_tiny.yaml"), "--out", "{tmp}/run", "--scheduler", "tcp://host"],
     "--scheduler tcp://host: expected tcp://HOST:PORT"),
], ids=["preview-resolution", "check-frames", "check-scale", "compare-scale", "score-workers", "eval-workers",
        "eval-local-k", "stress-address"])
def test_an_out_of_range_option_fails_with_one_line_before_any_work(tmp_path, capsys, argv, expected):
    status = binsim_main([a.format(tmp=tmp_path) for a in argv])
    _assert_one_clean_line(status, capsys.readouterr().err, expected, tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == []


@pytest.fixture(scope="module")
def dataset(generated_dataset, tiny_scenario):
    return generated_dataset("bad-inputs-ds", tiny_scenario(instances=[3, 3]), 1)


def _edit_json(relative: str, change):
    def apply(root):
        path = root / relative
        data = json.loads(path.read_text())
        change(data)
        path.write_text(json.dumps(data))
        return path
    return apply


def _write(relative: str, data: bytes):
    def apply(root):
        (root / relative).write_bytes(data)
        return root / relative
    return apply


def _truncate(relative: str, keep_bytes: int):
    def apply(root):
        path = root / relative
        path.write_bytes(path.read_bytes()[:keep_bytes])
        return path
    return apply


def _set_gt(key, value):
    return _edit_json("test/000000/scene_gt.json", lambda d: d["0"][0].__setitem__(key, value))


def _set_camera(key, value):
    return _edit_json("test/000000/scene_camera.json", lambda d: d["0"].__setitem__(key, value))


# (case id, change of a copy of the dataset, text the message must contain)
DATASET_CASES = [
    ("gt-translation-strings", _set_gt("cam_t_m2c", ["a", 0, 500]), "'cam_t_m2c'"),
    ("gt-rotation-short", _set_gt("cam_R_m2c", [1, 0, 0]), "'cam_R_m2c'"),
    ("gt-rotation-nan", _set_gt("cam_R_m2c", [float("nan")] * 9), "'cam_R_m2c'"),
    ("gt-rotation-not-a-rotation", _set_gt("cam_R_m2c", [2, 0, 0, 0, 1, 0, 0, 0, 1]),
     "scene_gt.json image 0 gt 0: field 'cam_R_m2c' is not a rotation (R R^T = I and det 1 within 0.001; det 2)"),
    ("gt-rotation-mirror", _set_gt("cam_R_m2c", [-1, 0, 0, 0, 1, 0, 0, 0, 1]), "field 'cam_R_m2c' is not a rotation"),
    ("gt-obj-id-string", _set_gt("obj_id", "one"), "'obj_id'"),
    ("gt-obj-id-float", _set_gt("obj_id", 1.5), "'obj_id'"),
    ("gt-entry-not-a-mapping", _edit_json("test/000000/scene_gt.json", lambda d: d["0"].__setitem__(0, 7)),
     "gt 0: must be a mapping"),
    ("gt-image-not-a-list", _edit_json("test/000000/scene_gt.json", lambda d: d.__setitem__("0", 5)),
     "must be a list of instances"),
    ("gt-key-not-an-id", _edit_json("test/000000/scene_gt.json", lambda d: d.__setitem__("zero", [])),
     "'zero' is not an image id"),
    ("gt-top-level-list", _write("test/000000/scene_gt.json", b"[1, 2]"), "scene_gt.json: must map image ids"),
    ("gt-binary-garbage", _write("test/000000/scene_gt.json", bytes(range(256))), "scene_gt.json: not valid JSON"),
    ("camera-k-strings", _set_camera("cam_K", ["f"] * 9), "'cam_K'"),
    ("camera-k-huge-list", _set_camera("cam_K", list(range(100000))), "'cam_K'"),
    ("camera-depth-scale-string", _set_camera("depth_scale", "0.1"), "'depth_scale'"),
    ("camera-depth-scale-nan", _set_camera("depth_scale", float("nan")), "'depth_scale'"),
    ("camera-w2c-strings", _set_camera("cam_R_w2c", ["x"] * 9), "'cam_R_w2c'"),
    ("gt-info-visib-string", _edit_json("test/000000/scene_gt_info.json",
                                        lambda d: d["0"][0].__setitem__("visib_fract", "most")), "'visib_fract'"),
    ("gt-info-too-short", _edit_json("test/000000/scene_gt_info.json", lambda d: d["0"].pop()),
     "scene_gt_info.json image 0: must be a list of 3 entries"),
    ("models-info-diameter-string", _edit_json("models/models_info.json",
                                               lambda d: d["1"].__setitem__("diameter", "big")), "'diameter'"),
    ("models-info-diameter-negative", _edit_json("models/models_info.json",
                                                 lambda d: d["1"].__setitem__("diameter", -3)), "'diameter'"),
    ("models-info-symmetry-strings", _edit_json("models/models_info.json",
                                                lambda d: d["1"].__setitem__("symmetries_discrete", [["a"] * 16])),
     "symmetries_discrete[0]"),
    ("models-info-not-mappings", _write("models/models_info.json", b'{"1": 3}'), "models_info.json: must map obj_id"),
    ("prench-anchor-not-a-gt", _edit_json("test/000000/prench.json", lambda d: d["0"][0].__setitem__("anchor", 7)),
     "prench.json image 0 entry 0 anchor"),
    ("prench-gt-ids-out-of-range",
     _edit_json("test/000000/prench.json", lambda d: d["0"][0].__setitem__("gt_ids", [0, 99])),
     "entry 0 gt_ids must be distinct gt indices in [0, 3)"),
    ("prench-difficulty", _edit_json("test/000000/prench.json",
                                     lambda d: d["0"][0]["pairs"][0].__setitem__("difficulty", "impossible")),
     "pairs[0] difficulty"),
    ("prench-overlap-kind", _edit_json("test/000000/prench.json",
                                       lambda d: d["0"][0].__setitem__("overlap_kind", "mirror")),
     "prench.json image 0 entry 0 overlap_kind must be one of ['symmetric', 'plain']; got 'mirror'"),
    ("prench-overlap-string", _edit_json("test/000000/prench.json",
                                         lambda d: d["0"][0]["pairs"][0].__setitem__("overlap", "half")),
     "pairs[0] overlap"),
    ("ply-garbage", _write("models/obj_000001.ply", bytes(range(256)) * 8), "obj_000001.ply: not a"),
    ("ply-not-ply", _write("models/obj_000001.ply", b"solid cube\nendsolid\n"), "obj_000001.ply: not a"),
    ("ply-truncated", _truncate("models/obj_000001.ply", 400), "obj_000001.ply: not a"),
]


@pytest.mark.parametrize("change, expected", [c[1:] for c in DATASET_CASES], ids=[c[0] for c in DATASET_CASES])
def test_a_bad_dataset_file_fails_eval_with_one_line(dataset, tmp_path, capsys, change, expected):
    copy = tmp_path / "ds"
    shutil.copytree(dataset, copy)
    changed = change(copy)
    status = binsim_main(["eval", str(copy), "--method", "oracle", "--out", str(tmp_path / "run"), "--no-vsd"])
    err = capsys.readouterr().err
    _assert_one_clean_line(status, err, expected, tmp_path)
    assert str(changed) in err


@pytest.mark.parametrize("command", [
    ["preview", "{dataset}"], ["assets", "preview"], ["sensors", "compare", "{dataset}/test/000000"],
], ids=["preview", "assets-preview", "sensors-compare"])
def test_a_folder_as_out_file_is_refused_before_any_work(dataset, tmp_path, capsys, command):
    argv = [a.format(dataset=dataset) for a in command] + ["--out", str(tmp_path)]
    status = binsim_main(argv)
    _assert_one_clean_line(status, capsys.readouterr().err, f"output file {tmp_path} is a folder", tmp_path)


def test_a_sweep_naming_an_unloadable_onnx_model_fails_before_any_work(tmp_path, capsys):
    model = tmp_path / "vit.onnx"
    model.write_bytes(bytes(range(256)) * 4)
    sweep = (REPO / "scenarios" / "sweep_tiny.yaml").read_text().replace(
        "options: {<<: *small, sync_rank: 16}", f"options: {{<<: *small, vit_model: '{model}'}}")
    path = tmp_path / "sweep.yaml"
    path.write_text(sweep)
    status = binsim_main(["stress", str(path), "--out", str(tmp_path / "run")])
    _assert_one_clean_line(status, capsys.readouterr().err, f"appearance model {model}: not a loadable ONNX model",
                           tmp_path)
    assert not (tmp_path / "run" / "datasets").exists()
