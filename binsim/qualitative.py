"""Qualitative sweep figures: pose contours over the image, correspondences before/after sync.

- Pose contours (the paper's qualitative figure): the target instance's silhouette at the GT
  pose in green and at the estimated pose (relative estimate composed with the anchor's GT) in
  red, both ray cast with :class:`binsim.eval.raycast.RaycastDepthRenderer`; the anchor in blue.
- Correspondences on a triplet: the anchor and two other instances; each line joins an anchor
  sample to its match (coarse nearest neighbour Pi^0 on the left, synchronised Pi on the right),
  green when the match is right under the GT poses (within ``CORRECT_FRACTION`` of the
  diameter, minimum over the object's symmetries), red otherwise. The matches come from the
  method's diagnostics (``samples``, ``sample_pixels``, ``coarse``, ``refined``), obtained by
  running the method once through the registry on that image; the result is cached next to
  the evaluation records.
"""

from __future__ import annotations

import io
from pathlib import Path
from typing import Sequence

import numpy as np

from binsim.atomic import write_bytes_atomic
from binsim.bop.models import DatasetModels
from binsim.bop.reader import BopScene
from binsim.evaluation import image_problems
from binsim.generate import SPLIT
from binsim.methods.base import MethodInput, as_output
from binsim.methods.registry import get_method
from binsim.stats import pair_scores

#: A match is right when the anchor sample moved by the GT relative pose lands this close
#: (fraction of the object diameter) to the matched sample.
CORRECT_FRACTION = 0.1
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

    Returns
    -------
    dict with ``image`` (H, W[, 3]) uint8, ``instances`` (3,) int (anchor first; indices into
    the problem's masks), ``pixels_<i>`` (W_i, 2) float64 sample pixels, ``correct_<stage>_<j>``
    (m,) bool and ``pairs_<stage>_<j>`` (m, 2) int64 sample indices (anchor, instance j) for
    stage in {coarse, refined}.

    Raises
    ------
    ValueError
        When the image has fewer than three instances of the object or the method gives no
        synchronised matches.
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
    diag = output.diagnostics
    if diag is None or not getattr(diag, "refined", None):
        raise ValueError(f"method {method!r} returned no synchronised correspondences (diagnostics.refined)")
    others = sorted((j for j in diag.refined if j != anchor), key=lambda j: -len(diag.samples[j]))[:2]
    model = models[obj_id]
    poses = obs.poses[gt_ids]
    out = {"image": obs.image, "instances": np.array([anchor, *others])}
    for i in out["instances"]:
        out[f"pixels_{i}"] = np.asarray(diag.sample_pixels[int(i)], dtype=np.float64)
    for j in others:
        # GT relative pose under each symmetry S: X_j = P_j S P_a^-1 X_a
        rel = poses[j] @ model.symmetries @ np.linalg.inv(poses[anchor])
        for stage in ("coarse", "refined"):
            match = getattr(diag, stage)[j]
            src = np.asarray(diag.samples[anchor])[match.source]
            dst = np.asarray(diag.samples[j])[match.target]
            moved = np.einsum("sab,nb->sna", rel[:, :3, :3], src) + rel[:, None, :3, 3]
            error = np.linalg.norm(moved - dst[None], axis=2).min(axis=0)
            out[f"correct_{stage}_{j}"] = error < CORRECT_FRACTION * model.diameter_m
            out[f"pairs_{stage}_{j}"] = np.stack([match.source, match.target], axis=1).astype(np.int64)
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
    for ax, stage, title in zip(axes, ("coarse", "refined"), ("before sync (coarse Pi^0)", "after sync (Pi)")):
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
