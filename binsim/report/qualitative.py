"""Qualitative figures (drawing only): pose contours over the image, triplet correspondences.

- Pose contours (the paper's qualitative figure): the target instance's silhouette at the GT
  pose in green and at the estimated pose in red, the anchor in blue.
- Correspondences on a triplet: the anchor and two other instances; each line joins an anchor
  sample to its match, one panel per stage of the method in pipeline order (prose: coarse
  Pi^0 before synchronisation, Pi after, ...), green when the match is right under the GT
  poses, red otherwise.

The data (silhouettes, matches and their correctness) come from
:mod:`binsim.study.qualitative_data`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from binsim.report.figures import pyplot, save_figure, write_png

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


def pose_contour_figure(image: np.ndarray, anchor: np.ndarray, gt: np.ndarray, estimate: np.ndarray | None,
                        caption: str, out_png: Path) -> Path:
    """GT (green) and estimated (red) silhouette outlines of one pair's target, anchor in blue.

    Parameters
    ----------
    image : (H, W, 3) or (H, W) uint8
    anchor, gt : (H, W) bool
        Silhouettes of the anchor and of the target at its GT pose.
    estimate : (H, W) bool or None
        Silhouette of the target at the estimated pose (None: no estimate).
    caption : str
        Text written at the bottom of the figure.
    """
    import cv2

    masks = [(anchor, BLUE), (gt, GREEN)] + ([] if estimate is None else [(estimate, RED)])
    out = contour_overlay(image, masks, scale=max(1, DISPLAY_WIDTH_PX // image.shape[1]))
    cv2.putText(out, caption, (6, out.shape[0] - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1, cv2.LINE_AA)
    return write_png(out_png, out)


def correspondence_figure(data: dict, out_png: Path, *, rng: np.random.Generator, max_lines: int = 25) -> Path:
    """One panel per stage (pipeline order, 3 per row) of triplet matches; ``max_lines`` drawn per
    instance and stage, chosen by ``rng``; the title gives each instance's right-match rate."""
    anchor, *others = [int(i) for i in data["instances"]]
    stages = [str(s) for s in data["stages"]]
    columns = min(3, len(stages))
    rows = -(-len(stages) // columns)
    fig, axes = pyplot().subplots(rows, columns, figsize=(5.5 * columns, 4.6 * rows), squeeze=False)
    gray = data["image"].ndim == 2
    pixels = np.concatenate([data[f"pixels_{i}"] for i in data["instances"]])
    low, high = pixels.min(axis=0), pixels.max(axis=0)
    margin = 0.15 * (high - low).max() + 5.0
    for ax in axes.flat[len(stages):]:
        ax.set_axis_off()
    for k, (ax, stage) in enumerate(zip(axes.flat, stages)):
        ax.imshow(data["image"], cmap="gray" if gray else None)
        rates = []
        for j in others:
            pairs, correct = data[f"pairs_{k}_{j}"], data[f"correct_{k}_{j}"]
            rates.append(f"{j}: {100 * correct.mean():.0f}%" if len(pairs) else f"{j}: -")
            shown = rng.choice(len(pairs), size=min(max_lines, len(pairs)), replace=False) if len(pairs) else []
            for m in shown:
                a, b = data[f"pixels_{anchor}"][pairs[m, 0]], data[f"pixels_{j}"][pairs[m, 1]]
                ax.plot([a[0], b[0]], [a[1], b[1]], color="lime" if correct[m] else "red", linewidth=0.7, alpha=0.8)
        ax.set_title(f"{k + 1}. {stage}; right matches {', '.join(rates)} (anchor {anchor})", fontsize=9)
        ax.set_xlim(low[0] - margin, high[0] + margin)
        ax.set_ylim(high[1] + margin, low[1] - margin)
        ax.set_axis_off()
    return save_figure(fig, out_png)
