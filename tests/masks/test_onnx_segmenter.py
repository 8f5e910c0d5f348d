"""A user's ONNX segmentation model by path: the contract, resizing, score filtering, bad files."""

from __future__ import annotations

import numpy as np
import onnx
import pytest
from onnx import TensorProto, helper

from binsim.masks.onnx_segmenter import OnnxModelError, OnnxSegmenter


def _model(path, *, size=("H", "W"), scores=(0.9, 0.2), output_names=("masks", "scores")):
    """An ONNX model whose instance k is 'channel k of the image > 0.5', with constant scores."""
    n = len(scores)
    nodes = [
        helper.make_node("Constant", [], ["index"], value=helper.make_tensor("i", TensorProto.INT64, [n], list(range(n)))),
        helper.make_node("Gather", ["image", "index"], ["picked"], axis=1),
        helper.make_node("Constant", [], ["axis0"], value=helper.make_tensor("a", TensorProto.INT64, [1], [0])),
        helper.make_node("Squeeze", ["picked", "axis0"], ["channels"]),
        helper.make_node("Constant", [], ["half"], value=helper.make_tensor("h", TensorProto.FLOAT, [], [0.5])),
        helper.make_node("Greater", ["channels", "half"], ["inside"]),
        helper.make_node("Cast", ["inside"], [output_names[0]], to=TensorProto.FLOAT),
        helper.make_node("Constant", [], [output_names[1]],
                         value=helper.make_tensor("s", TensorProto.FLOAT, [n], list(scores))),
    ]
    graph = helper.make_graph(
        nodes, "planted", [helper.make_tensor_value_info("image", TensorProto.FLOAT, [1, 3, *size])],
        [helper.make_tensor_value_info(output_names[0], TensorProto.FLOAT, [n, *size]),
         helper.make_tensor_value_info(output_names[1], TensorProto.FLOAT, [n])])
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)])
    onnx.save(model, str(path))
    return path


def _image():
    image = np.zeros((16, 20, 3), dtype=np.uint8)
    image[2:8, 3:9, 0] = 255  # instance 0 in red
    image[10:14, 12:18, 1] = 255  # instance 1 in green
    return image


def test_the_model_masks_come_back_at_image_size_filtered_by_score(tmp_path):
    model = OnnxSegmenter(_model(tmp_path / "m.onnx"))
    pred = model.segment(_image())
    assert len(pred) == 1 and pred.obj_ids == (None,) and pred.scores.tolist() == pytest.approx([0.9])
    assert np.array_equal(pred.masks[0], _image()[..., 0] > 0)
    both = OnnxSegmenter(tmp_path / "m.onnx", min_score=0.1).segment(_image())
    assert len(both) == 2 and np.array_equal(both.masks[1], _image()[..., 1] > 0)
    assert model.settings["model"] == "m.onnx" and len(model.settings["model_sha256"]) == 64


def test_a_fixed_input_size_is_resized_to_and_back(tmp_path):
    pred = OnnxSegmenter(_model(tmp_path / "m.onnx", size=(8, 10), scores=(0.9,))).segment(_image())
    assert pred.masks.shape == (1, 16, 20)
    assert pred.masks[0, 3:7, 4:8].all() and not pred.masks[0, 10:, :].any()


def test_gray_images_feed_three_equal_channels(tmp_path):
    gray = np.zeros((16, 20), dtype=np.uint8)
    gray[4:9, 4:9] = 200
    pred = OnnxSegmenter(_model(tmp_path / "m.onnx"), min_score=0.1).segment(gray)
    assert len(pred) == 2 and np.array_equal(pred.masks[0], gray > 0) and np.array_equal(pred.masks[1], gray > 0)


def test_bad_models_are_named(tmp_path):
    with pytest.raises(OnnxModelError, match=r"m.onnx: outputs \['out', 'scores'\] lack \['masks'\]"):
        OnnxSegmenter(_model(tmp_path / "m.onnx", output_names=("out", "scores")))
    junk = tmp_path / "junk.onnx"
    junk.write_bytes(b"not a model")
    with pytest.raises(OnnxModelError, match="junk.onnx: not a loadable ONNX model"):
        OnnxSegmenter(junk)
    with pytest.raises(FileNotFoundError, match="segmentation model not found"):
        OnnxSegmenter(tmp_path / "none.onnx")
