"""How well the XFeat backend's sampled descriptors survive a shift and an in-plane rotation of the image.

    .venv/bin/python benchmarks/probe_xfeat_invariance.py MODEL.onnx DATASET [--points 400] [--seed 0]

On the first RGB image of scene 0 of a BOP dataset, descriptors are read
(:class:`prose.features.xfeat.XFeatDescriptor`) at random pixels, then at the same scene points
in the image shifted by a few pixels and turned by 30 and 90 deg about its centre. Prints the
share of points whose nearest descriptor lies within one 8 px cell of the true position.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from PIL import Image

from prose.features.xfeat import CELL_PX, XFeatDescriptor


def within_a_cell(model: XFeatDescriptor, image, points, moved_image, moved_points) -> float:
    """Share of ``points`` whose nearest neighbour among the moved points' descriptors is within a cell of its own."""
    a = model.describe(image, {0: points})[0]
    b = model.describe(moved_image, {0: moved_points})[0]
    nearest = np.argmax(a @ b.T, axis=1)
    return float(np.mean(np.linalg.norm(points[nearest] - points, axis=1) < CELL_PX))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("model", type=Path)
    parser.add_argument("dataset", type=Path)
    parser.add_argument("--points", type=int, default=400)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    image = np.asarray(Image.open(sorted((args.dataset / "test" / "000000" / "rgb").glob("*.png"))[0]).convert("RGB"))
    model = XFeatDescriptor(args.model)
    h, w = image.shape[:2]
    rng = np.random.default_rng(args.seed)
    points = np.stack([rng.uniform(64, w - 64, args.points), rng.uniform(64, h - 64, args.points)], axis=1)
    for dx, dy in [(13, 7), (40, 25)]:
        shifted = np.roll(image, (dy, dx), axis=(0, 1))
        print(f"shift ({dx}, {dy}) px: {100 * within_a_cell(model, image, points, shifted, points + [dx, dy]):.1f} %")
    centre = np.array([w / 2, h / 2])
    for degrees in (30, 90):
        turned = np.asarray(Image.fromarray(image).rotate(degrees, resample=Image.BILINEAR, center=tuple(centre)))
        c, s = np.cos(np.radians(degrees)), np.sin(np.radians(degrees))
        d = points - centre
        moved = np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1) + centre
        inside = np.all((moved > CELL_PX) & (moved < [w - CELL_PX, h - CELL_PX]), axis=1)
        share = within_a_cell(model, image, points[inside], turned, moved[inside])
        print(f"turned {degrees} deg: {100 * share:.1f} % ({inside.sum()} points in view)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
