"""``binsim segment`` and ``binsim eval --masks`` on a generated dataset: predicted masks in, pairs scored by IoU."""

from __future__ import annotations

import json

import numpy as np
import pytest

from binsim.bop.reader import BopFormatError, BopScene
from binsim.cli import main as binsim_main
from binsim.masks.dataset_run import noise_source, write_masks
from binsim.masks.files import MaskFolder, write_scene
from binsim.masks.noise import MaskNoise
from binsim.masks.predicted import PredictedMasks
from binsim.runner.evaluate import EvalOptions, evaluate_dataset
from binsim.runner.method_problems import choose_anchor
from binsim.runner.run_folder import RunMismatchError
from binsim.runner.summaries import method_summaries


@pytest.fixture(scope="module")
def dataset(generated_dataset, tiny_scenario):
    return generated_dataset("masks-ds", tiny_scenario(instances=[4, 5]), 2)


@pytest.fixture(scope="module")
def perfect_masks(dataset, tmp_path_factory):
    out = tmp_path_factory.mktemp("perfect")
    write_masks(dataset, out, noise_source(MaskNoise()), name="noise", settings=MaskNoise().as_dict())
    return out


@pytest.fixture(scope="module")
def gt_records(dataset, tmp_path_factory):
    return evaluate_dataset(dataset, ["oracle", "identity"], tmp_path_factory.mktemp("gt-run"),
                            options=EvalOptions(vsd=False))


def _evaluate(dataset, masks, out, methods=("oracle", "identity"), scenes=None):
    return evaluate_dataset(dataset, list(methods), out, options=EvalOptions(vsd=False, masks=str(masks)),
                            scenes=scenes)


def _by_key(records):
    return {(r.method, *r.key): r for r in records}


def _errors(record):
    e = record.errors
    return (e.mssd_m, e.mspd_px, e.add_m, e.re_deg, e.te_m)


def test_perfect_predicted_masks_score_as_the_gt_masks(dataset, perfect_masks, gt_records, tmp_path):
    records = _evaluate(dataset, perfect_masks, tmp_path)
    assert len(records) == len(gt_records)
    gt_by_key, same_anchor = _by_key(gt_records), 0
    for record in records:
        twin = gt_by_key.get((record.method, *record.key))
        if twin is None:  # PROSE's anchor (most pixels) is not PRENCH's (most visible) here
            obs = BopScene(dataset, "test", record.scene_id).observation(record.im_id)
            targets = [g for g in range(len(obs.obj_ids)) if obs.obj_ids[g] == record.obj_id]
            assert record.anchor == targets[choose_anchor(obs.masks_visib[targets])]
            continue
        same_anchor += 1
        assert (twin.difficulty, twin.overlap, twin.failed) == (record.difficulty, record.overlap, record.failed)
        assert _errors(twin) == _errors(record)
    assert same_anchor > len(records) / 2
    assert method_summaries(records)["oracle"]["overall"]["ar_without_vsd"] == pytest.approx(1.0)


def _edited_folder(dataset, perfect_masks, out, edit):
    """A mask folder of scene 0: the perfect masks, image 0's through ``edit(pred, obs) -> PredictedMasks``."""
    folder, scene = MaskFolder(perfect_masks), BopScene(dataset, "test", 0)
    obs = scene.observation(0)
    images = {im: folder.image("test", 0, im, obs.depth_m.shape) for im in scene.image_ids()}
    images[0] = edit(images[0], obs)
    (out / "test").mkdir(parents=True)
    (out / "mask_source.json").write_text(json.dumps({"source": "test"}))
    write_scene(out, "test", 0, images)
    return obs


def test_a_gt_instance_without_a_predicted_mask_is_a_miss(dataset, perfect_masks, tmp_path):
    dropped = {}

    def drop_one(pred, obs):
        sizes = pred.masks.sum(axis=(1, 2))
        k = dropped["k"] = int(np.argsort(sizes)[len(sizes) // 2])  # not the anchor (the largest)
        dropped["gt"] = int(np.flatnonzero((obs.masks_visib == pred.masks[k]).all(axis=(1, 2)))[0])
        keep = [i for i in range(len(pred)) if i != k]
        return PredictedMasks(pred.masks[keep], tuple(pred.obj_ids[i] for i in keep), pred.scores[keep])

    _edited_folder(dataset, perfect_masks, tmp_path / "masks", drop_one)
    records = [r for r in _evaluate(dataset, tmp_path / "masks", tmp_path / "run", ["oracle"], scenes=[0])
               if r.im_id == 0]
    missed = [r for r in records if r.gt_id == dropped["gt"]]
    assert len(missed) == 1 and missed[0].pose_abs is None and "no predicted mask" in missed[0].failed
    assert np.isinf(missed[0].errors.mssd_m)
    assert all(r.failed is None and r.errors.mssd_m < 1e-6 for r in records if r.gt_id != dropped["gt"])


def test_an_anchor_paired_with_no_gt_instance_fails_every_pair(dataset, perfect_masks, tmp_path):
    def add_a_big_false_positive(pred, obs):
        background = ~obs.masks_visib.any(axis=0)
        return PredictedMasks(np.concatenate([pred.masks, background[None]]), pred.obj_ids + (None,),
                              np.append(pred.scores, 1.0))

    _edited_folder(dataset, perfect_masks, tmp_path / "masks", add_a_big_false_positive)
    records = _evaluate(dataset, tmp_path / "masks", tmp_path / "run", ["oracle"], scenes=[0])
    image0 = [r for r in records if r.im_id == 0]
    assert image0 and all("pairs with no GT instance" in r.failed and np.isinf(r.errors.mssd_m) for r in image0)
    assert all(r.failed is None for r in records if r.im_id != 0)


def test_another_mask_folder_is_another_run(dataset, perfect_masks, tmp_path):
    _evaluate(dataset, perfect_masks, tmp_path / "run", ["identity"])
    other = tmp_path / "other"
    write_masks(dataset, other, noise_source(MaskNoise(erosion_px=1.0)), name="noise",
                settings=MaskNoise(erosion_px=1.0).as_dict())
    with pytest.raises(RunMismatchError, match="masks"):
        _evaluate(dataset, other, tmp_path / "run", ["identity"])


def test_cli_segment_then_eval_with_the_predicted_masks(dataset, tmp_path, capsys):
    masks = tmp_path / "seg"
    assert binsim_main(["segment", str(dataset), "--out", str(masks)]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last.startswith("AP50 ") and " mean IoU " in last
    quality = json.loads((masks / "mask_quality.json").read_text())
    assert 0.0 <= quality["ap50"] <= 1.0 and quality["gt_instances"] > 0
    assert not (masks / "test" / "000000" / "mask_visib").exists()
    assert binsim_main(["eval", str(dataset), "--method", "oracle", "--out", str(tmp_path / "run"), "--no-vsd",
                        "--masks", str(masks)]) == 0
    out = capsys.readouterr().out
    assert "oracle" in out and f"predicted masks: segmenter in {masks}" in out


def test_cli_noise_options_and_bad_mask_folders(dataset, tmp_path, capsys):
    noise = tmp_path / "noise.yaml"
    noise.write_text("jitter_px: 1.5\nmerge_prob: 0.2\n")
    out = tmp_path / "noisy"
    assert binsim_main(["segment", str(dataset), "--out", str(out), "--noise", str(noise), "--noise", "seed_px=1"]) == 2
    assert "unknown key(s) ['seed_px']" in capsys.readouterr().err
    assert binsim_main(["segment", str(dataset), "--out", str(out), "--noise", str(noise), "--seed", "3"]) == 0
    info = json.loads((out / "mask_source.json").read_text())
    assert info["source"] == "noise" and info["settings"]["jitter_px"] == 1.5 and info["settings"]["seed"] == 3
    table = out / "test" / "000000" / "mask_pred.json"
    entries = json.loads(table.read_text())
    entries["0"][0]["score"] = 2
    table.write_text(json.dumps(entries))
    assert binsim_main(["eval", str(dataset), "--method", "identity", "--out", str(tmp_path / "run"), "--no-vsd",
                        "--masks", str(out)]) == 2
    assert f"{table} image 0 entry 0: field 'score' must be a number in [0, 1]; got 2" in capsys.readouterr().err
    assert binsim_main(["eval", str(dataset), "--method", "identity", "--out", str(tmp_path / "run2"),
                        "--masks", str(tmp_path / "nowhere")]) == 2
    assert "mask_source.json" in capsys.readouterr().err


def test_mask_folder_round_trip(tmp_path):
    masks = np.zeros((2, 12, 16), dtype=bool)
    masks[0, 2:5, 3:9] = True
    masks[1, 6:11, 1:4] = True
    pred = PredictedMasks(masks, (3, None), np.array([1.0, 0.25]))
    write_scene(tmp_path, "test", 7, {0: pred, 1: PredictedMasks.empty((12, 16))})
    (tmp_path / "mask_source.json").write_text(json.dumps({"source": "test"}))
    back = MaskFolder(tmp_path).image("test", 7, 0, (12, 16))
    assert np.array_equal(back.masks, masks) and back.obj_ids == (3, None) and back.scores.tolist() == [1.0, 0.25]
    assert len(MaskFolder(tmp_path).image("test", 7, 1, (12, 16))) == 0
    with pytest.raises(BopFormatError, match=r"000000_000000.png: mask size \(12, 16\) differs from image size \(6, 8\)"):
        MaskFolder(tmp_path).image("test", 7, 0, (6, 8))


def test_cli_segment_with_a_user_onnx_model(dataset, tmp_path, capsys):
    """A model that calls every pixel brighter than 0.2 in red one instance (score 0.8)."""
    from onnx import TensorProto, helper, save

    nodes = [helper.make_node("Slice", ["image", "start", "end", "axis"], ["red"]),
             helper.make_node("Greater", ["red", "level"], ["bright"]),
             helper.make_node("Cast", ["bright"], ["masks"], to=TensorProto.FLOAT),
             helper.make_node("Identity", ["score"], ["scores"])]
    constants = [helper.make_tensor(n, TensorProto.INT64, [1], [v]) for n, v in (("start", 0), ("end", 1), ("axis", 1))]
    constants += [helper.make_tensor("level", TensorProto.FLOAT, [], [0.2]),
                  helper.make_tensor("score", TensorProto.FLOAT, [1], [0.8])]
    graph = helper.make_graph(nodes, "red", [helper.make_tensor_value_info("image", TensorProto.FLOAT, [1, 3, "H", "W"])],
                              [helper.make_tensor_value_info("masks", TensorProto.FLOAT, [1, 1, "H", "W"]),
                               helper.make_tensor_value_info("scores", TensorProto.FLOAT, [1])], initializer=constants)
    save(helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)]), str(tmp_path / "red.onnx"))
    out = tmp_path / "onnx-masks"
    assert binsim_main(["segment", str(dataset), "--out", str(out), "--onnx", str(tmp_path / "red.onnx")]) == 0
    assert capsys.readouterr().out.strip().splitlines()[-1].startswith("AP50 ")
    info = json.loads((out / "mask_source.json").read_text())
    assert info["source"] == "onnx" and info["settings"]["model"] == "red.onnx"
    image = BopScene(dataset, "test", 0).observation(0).image
    pred = MaskFolder(out).image("test", 0, 0, image.shape[:2])
    assert len(pred) == 1 and np.array_equal(pred.masks[0], image[..., 0] / 255.0 > 0.2)
    assert binsim_main(["segment", str(dataset), "--out", str(out), "--onnx", str(tmp_path / "red.onnx"),
                        "--noise", "jitter_px=1"]) == 2
    assert "--noise and --onnx choose different mask sources" in capsys.readouterr().err
