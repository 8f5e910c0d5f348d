"""Qualitative sweep figures: pose contours over the image, correspondences before/after sync.

- Pose contours (the paper's qualitative figure): the target instance's silhouette at the GT
  pose in green and at the estimated pose (relative estimate composed with the anchor's GT) in
  red, both ray cast with :class:`binsim.eval.raycast.RaycastDepthRenderer`; the anchor in blue.
- Correspondences on a triplet: the anchor and two other instances; each line joins an anchor
  sample to its match (the method's first stage on the left, e.g. prose's coarse Pi^0; its last
  on the right, e.g. synchronised Pi), green when the match is right under the GT poses
  (:mod:`binsim.eval.correspondences`), red otherwise. The matches are the method's declared
  ``samples`` and ``matches`` (:mod:`binsim.methods.base`), obtained by running the method once
  through the registry on that image; the result is cached next to the evaluation records.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Sequence

import numpy as np

from binsim.atomic import write_bytes_atomic
from binsim.bop.models import DatasetModels
from binsim.bop.reader import BopScene
from binsim.eval.correspondences import right_targets
from binsim.eval.geometry import project_points
from binsim.eval.params import CORRESPONDENCE_TOL_DIAMETER_FRACTION
from binsim.evaluation import image_problems
from binsim.generate import SPLIT
from binsim.methods.base import MethodInput, as_output
from binsim.methods.registry import get_method
from binsim.stats import pair_scores

#: Display width of the contour figures (small images are upscaled, nearest neighbour).
DISPLAY_WIDTH_PX = 480
GREEN, RED, BLUE = (0, 200, 0), (230, 0, 0), (40, 120, 255)  # rgb


def _rgb(image: np.ndarray) -> np.ndarray:
    return np.repeat(image[..., None], 3, axis=2) if image.ndim == 2 else image.copy()


def contour_overlay(image: np.ndarray, masks: Sequence[tuple[np.ndarray, tuple[int, int, int]]], *,
                    scale: int = 1, thickness: int = 2) -> np.ndarray:
    """Draw the outlines of masks over an image.

    Parameters
    ----------
    image : (H, W, 3) or (H, W) uint8
    masks : sequence of ((H, W) bool, (r, g, b))
    scale : int
        Integer upscaling of the output (nearest neighbour), so that thin outlines stay visible.

    Returns
    -------
    (H * scale, W * scale, 3) uint8 rgb
    """
    import cv2

    out = _rgb(image)
    if scale > 1:
        out = cv2.resize(out, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
    for mask, colour in masks:
        big = mask.astype(np.uint8)
        if scale > 1:
            big = cv2.resize(big, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
        contours, _ = cv2.findContours(big, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        cv2.drawContours(out, contours, -1, colour, thickness)
    return out


def _write_png(path: Path, rgb: np.ndarray) -> Path:
    import cv2

    ok, data = cv2.imencode(".png", np.ascontiguousarray(rgb[..., ::-1]))
    if not ok:
        raise RuntimeError(f"OpenCV could not encode {path}")
    write_bytes_atomic(Path(path), data.tobytes())
    return Path(path)


def pose_contour_figure(dataset: Path, record: dict, out_png: Path) -> Path:
    """GT (green) and estimated (red) silhouette outlines of one pair's target, anchor in blue.

    Parameters
    ----------
    dataset : Path
        The BOP dataset the record was evaluated on.
    record : dict
        An evaluation record (``binsim.evaluation``); a record without an estimate shows GT only.
    """
    import cv2

    obs = BopScene(Path(dataset), SPLIT, record.scene_id).observation(record.im_id)
    renderer = DatasetModels(Path(dataset))[record.obj_id].renderer
    h, w = obs.depth_m.shape
    silhouette = lambda pose: renderer.depth(pose, obs.K, w, h) > 0  # noqa: E731
    masks = [(silhouette(obs.poses[record.anchor]), BLUE), (silhouette(obs.poses[record.gt_id]), GREEN)]
    if record.pose_abs is not None:
        masks.append((silhouette(record.pose_abs), RED))
    scale = max(1, DISPLAY_WIDTH_PX // w)
    out = contour_overlay(obs.image, masks, scale=scale)
    e = record.errors
    text = (f"{record.method}  RE {e.re_deg:.1f} deg  TE {1000 * e.te_m:.1f} mm"
            if record.pose_abs is not None else f"{record.method}: no estimate")
    cv2.putText(out, text, (6, out.shape[0] - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1, cv2.LINE_AA)
    return _write_png(out_png, out)


def select_pairs(records: Sequence[dict], n: int) -> list[dict]:
    """``n`` records spread over the AR score range (best, ..., worst), deterministic."""
    if n <= 0 or not records:
        return []
    scores = pair_scores([r.target() for r in records])
    order = np.argsort(-scores, kind="stable")
    picks = np.unique(np.linspace(0, len(order) - 1, min(n, len(order))).round().astype(int))
    return [records[int(order[i])] for i in picks]


def correspondence_data(dataset: Path, scene_id: int, im_id: int, obj_id: int, method: str, options: dict) -> dict:
    """Run ``method`` on one image and object; return the triplet's matches as plain arrays.

    The matches are the method's declared ``samples`` and ``matches``
    (:class:`binsim.methods.base.MethodOutput`): the first and the last stage of each instance.

    Returns
    -------
    dict with ``image`` (H, W[, 3]) uint8, ``instances`` (3,) int (anchor first; indices into
    the problem's masks), ``stages`` (2,) str (first and last stage), ``pixels_<i>`` (W_i, 2)
    float64 sample pixels, ``correct_<k>_<j>`` (m,) bool and ``pairs_<k>_<j>`` (m, 2) int64
    sample indices (anchor, instance j) for k = 0 (first stage) and 1 (last stage).

    Raises
    ------
    ValueError
        When the image has fewer than three instances of the object or the method declares no
        matches for two instances.
    """
    scene = BopScene(Path(dataset), SPLIT, scene_id)
    models = DatasetModels(Path(dataset))
    obs, entries = image_problems(scene, im_id, models=models)
    entry = next(e for e in entries if e["obj_id"] == obj_id)
    gt_ids = list(entry["gt_ids"])
    if len(gt_ids) < 3:
        raise ValueError(f"{dataset} scene {scene_id} image {im_id}: a triplet needs >= 3 instances of object {obj_id}; got {len(gt_ids)}")
    anchor = gt_ids.index(entry["anchor"])
    problem = MethodInput(image=obs.image, depth_m=obs.depth_m, K=obs.K, masks=obs.masks_visib[gt_ids], anchor=anchor)
    output = as_output(get_method(method, **options).estimate(problem), method=method, n_instances=len(gt_ids), anchor=anchor)
    others = sorted((j for j, stages in output.matches.items() if stages), key=lambda j: -len(output.samples[j]))[:2]
    if len(others) < 2:
        raise ValueError(f"method {method!r} declared matches for {len(others)} instance(s) of the triplet; 2 are needed")
    model = models[obj_id]
    poses = obs.poses[gt_ids]
    stage_names = list(output.matches[others[0]])
    out = {"image": obs.image, "instances": np.array([anchor, *others]),
           "stages": np.array([stage_names[0], stage_names[-1]])}
    for i in out["instances"]:
        out[f"pixels_{i}"] = project_points(output.samples[int(i)], obs.K)
    for j in others:
        right = right_targets(output.samples[anchor], output.samples[j], poses[anchor], poses[j],
                              model.eval_model.symmetries, tol_m=CORRESPONDENCE_TOL_DIAMETER_FRACTION * model.diameter_m)
        stages = list(output.matches[j].values())
        for k, pairs in enumerate((stages[0], stages[-1])):
            out[f"correct_{k}_{j}"] = right[pairs[:, 0], pairs[:, 1]]
            out[f"pairs_{k}_{j}"] = np.asarray(pairs, dtype=np.int64)
    return out


def correspondence_figure(data: dict, out_png: Path, *, rng: np.random.Generator, max_lines: int = 25) -> Path:
    """Two panels (coarse | synchronised) of triplet matches; ``max_lines`` drawn per instance, chosen by ``rng``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    anchor, *others = [int(i) for i in data["instances"]]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6))
    gray = data["image"].ndim == 2
    pixels = np.concatenate([data[f"pixels_{i}"] for i in data["instances"]])
    low, high = pixels.min(axis=0), pixels.max(axis=0)
    margin = 0.15 * (high - low).max() + 5.0
    for ax, stage in zip(axes, (0, 1)):
        title = f"{'first' if stage == 0 else 'last'} stage: {data['stages'][stage]}"
        ax.imshow(data["image"], cmap="gray" if gray else None)
        rates = []
        for j in others:
            pairs, correct = data[f"pairs_{stage}_{j}"], data[f"correct_{stage}_{j}"]
            rates.append(f"{j}: {100 * correct.mean():.0f}%")
            shown = rng.choice(len(pairs), size=min(max_lines, len(pairs)), replace=False) if len(pairs) else []
            for k in shown:
                a, b = data[f"pixels_{anchor}"][pairs[k, 0]], data[f"pixels_{j}"][pairs[k, 1]]
                ax.plot([a[0], b[0]], [a[1], b[1]], color="lime" if correct[k] else "red", linewidth=0.7, alpha=0.8)
        ax.set_title(f"{title}; right matches {', '.join(rates)} (anchor {anchor})", fontsize=9)
        ax.set_xlim(low[0] - margin, high[0] + margin)
        ax.set_ylim(high[1] + margin, low[1] - margin)
        ax.set_axis_off()
    buffer = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buffer, format="png", dpi=100)
    plt.close(fig)
    write_bytes_atomic(Path(out_png), buffer.getvalue())
    return Path(out_png)
