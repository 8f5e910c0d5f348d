"""Appearance realism figure: patch-matching precision of PROSE's default ViT between two
renders of one object under a known rotation, per family and label richness.

Each textured family is built at each ``label_richness`` (``--seeds`` label draws each) and
rendered twice at 640x480 (f = 550 px, 0.6 m, 35 deg elevation: IC-BIN's camera and range)
with the object turned about its vertical axis by each ``--rotations`` angle between the views
(``binsim.inspection.realism.render_pair``). Features come from the same extractor, block, crop size and
padding as the PROSE pipeline's defaults (``prose.pipeline.ProseEstimator.appearance_model``:
the default ViT in int8, ``prose.features.appearance.ViTExtractor``). View-0 samples on a 4 px grid, view-1 samples on a
2 px grid (both 3 px inside the mask); a cosine nearest-neighbour match is correct when its
surface point lies within 5 % of the object diameter of the query's (queries whose point is
not visible in view 1 are not scored). Printed: median precision over seeds x rotations, and
the chance level of a random match.

With ``--sweep FILE`` it measures instead the objects a sweep's points generate (each point's
scenario: its seed's objects and label draws, its camera's resolution, focal length and mean
distance), which shows the achieved effect of a texture axis on the figure.

Usage: .venv/bin/python benchmarks/bench_appearance.py [--richness 0 0.25 0.5 1] [--rotations 20 45]
       [--seeds 2] [--families ...] [--renderer mujoco] [--sheet PNG] [--json FILE]
       .venv/bin/python benchmarks/bench_appearance.py --sweep scenarios/sweep_texture.yaml
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import describe_machine  # noqa: E402

import binsim  # noqa: E402,F401  (sets the headless GL default)
import assets_procedural as ap  # noqa: E402
from binsim.inspection.realism import match_precision, render_pair, sample_pixels  # noqa: E402
from binsim.generation.render.base import Light, Lighting  # noqa: E402
from prose import ProseConfig, ProseEstimator  # noqa: E402
from prose.features.appearance import ViTExtractor  # noqa: E402

TEXTURED = ("coffee_cup", "juice_carton", "shampoo_bottle", "milk_carton", "soda_can", "cereal_box")
#: World-fixed light of both views: a lamp up and to the side, plus ambient.
LIGHTING = Lighting(lights=(Light(direction=np.array([0.3, 0.5, -1.0]), diffuse=0.6),), ambient=0.25)
#: Correct-match radius as a fraction of the object diameter (FACTS section 8 uses the same).
THRESHOLD_FRACTION = 0.05


def features_at(extractor: ViTExtractor, image: np.ndarray, mask: np.ndarray, pixels: np.ndarray) -> np.ndarray:
    """(n, C) features of the upright crop at ``pixels`` (prose versions with a crop-rotation
    search return (R, n, C), rotation 0 first)."""
    out = np.asarray(extractor(image, [mask], [pixels])[0])
    return out[0] if out.ndim == 3 else out


def measure(extractor: ViTExtractor, asset, rotation_deg: float, renderer: str, **camera):
    pair = render_pair(asset, rotation_deg, LIGHTING, renderer=renderer, **camera)
    samples = [sample_pixels(pair.masks[0], stride=4, inset=3), sample_pixels(pair.masks[1], stride=2, inset=3)]
    features = [features_at(extractor, pair.images[k], pair.masks[k], samples[k]) for k in (0, 1)]
    points = [pair.model_points_m[k][samples[k][:, 1].astype(int), samples[k][:, 0].astype(int)] for k in (0, 1)]
    stats = match_precision(*features, *points, threshold_m=THRESHOLD_FRACTION * pair.diameter_m)
    return stats, pair


def measure_sweep(extractor: ViTExtractor, path: Path, rotations: list[float], renderer: str) -> None:
    """Print the figure for the target objects of every point of a sweep, as generated."""
    from binsim.generation.pipeline import dataset_assets
    from binsim.study.spec import load_sweep

    sweep = load_sweep(path)
    print(f"sweep {sweep.name} ({path}): median precision over rotations {rotations} deg (chance)")
    for point in sweep.points:
        scenario = point.scenario
        assets = dataset_assets(scenario)
        camera = {
            "width": scenario.camera.resolution[0], "height": scenario.camera.resolution[1],
            "focal_px": scenario.camera.fx, "distance_m": float(np.mean(scenario.camera.distance_m)),
        }
        cells = []
        for obj_id in range(1, len(scenario.objects) + 1):
            asset = assets[obj_id]
            if not asset.textured:
                continue
            stats = [measure(extractor, asset, r, renderer, **camera)[0] for r in rotations]
            cells.append(f"{asset.family} (richness {asset.params['label_richness']:.2f}): "
                         f"{np.median([s.precision for s in stats]):.3f} ({np.median([s.chance for s in stats]):.3f})")
        print(f"  {point.point_id} {point.label}: " + "; ".join(cells), flush=True)


def write_sheet(pairs: list, path: Path) -> None:
    """Contact sheet: one row per (family, richness), the two views side by side, cropped to the object."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(pairs), 2, figsize=(6, 3 * len(pairs)), dpi=110, squeeze=False)
    for row, (title, pair) in enumerate(pairs):
        rows, cols = np.nonzero(pair.masks.any(axis=0))
        pad = 12
        r0, r1 = max(rows.min() - pad, 0), rows.max() + pad
        c0, c1 = max(cols.min() - pad, 0), cols.max() + pad
        for k in (0, 1):
            axes[row, k].imshow(pair.images[k][r0:r1, c0:c1], interpolation="nearest")
            axes[row, k].set_axis_off()
        axes[row, 0].set_title(title, fontsize=8, loc="left")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--families", nargs="+", default=list(TEXTURED))
    parser.add_argument("--richness", type=float, nargs="+", default=[0.0, 0.25, 0.5, 1.0])
    parser.add_argument("--rotations", type=float, nargs="+", default=[20.0, 45.0])
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--renderer", default="mujoco")
    parser.add_argument("--sheet", type=Path, help="write a contact sheet of the first seed's view pairs (PNG)")
    parser.add_argument("--json", type=Path, help="write every measurement as JSON")
    parser.add_argument("--sweep", type=Path, help="measure the objects of this sweep's points instead")
    args = parser.parse_args()
    print(describe_machine(("numpy", "mujoco", "onnxruntime")))
    config = ProseConfig()
    extractor = ProseEstimator(config).appearance_model()
    print(
        f"ViT block {config.vit_block}, crop {config.crop_size} px, padding {config.crop_padding}; renderer {args.renderer}; "
        f"rotations {args.rotations} deg; {args.seeds} label draws; correct within {THRESHOLD_FRACTION:.0%} of the diameter"
    )
    if args.sweep:
        measure_sweep(extractor, args.sweep, args.rotations, args.renderer)
        return
    header = "family".ljust(16) + "".join(f"r={r:<5g} (chance)".rjust(18) for r in args.richness)
    print(header)
    records, sheet, start = [], [], time.perf_counter()
    table: dict[float, list[float]] = {r: [] for r in args.richness}
    for family in args.families:
        cells = []
        for richness in args.richness:
            precisions, chances = [], []
            for seed in range(args.seeds):
                asset = ap.recipe(family).build({"label_richness": richness}, np.random.default_rng(seed))
                for rotation in args.rotations:
                    stats, pair = measure(extractor, asset, rotation, args.renderer)
                    precisions.append(stats.precision)
                    chances.append(stats.chance)
                    records.append({"family": family, "richness": richness, "seed": seed, "rotation_deg": rotation,
                                    "precision": stats.precision, "chance": stats.chance, "queries": stats.queries})
                    if seed == 0 and rotation == args.rotations[0]:
                        sheet.append((f"{family} r={richness:g}: {rotation:g} deg, precision {stats.precision:.2f}", pair))
            table[richness].append(float(np.median(precisions)))
            cells.append(f"{np.median(precisions):6.3f} ({np.median(chances):.3f})".rjust(18))
        print(family.ljust(16) + "".join(cells), flush=True)
    print("all (median)".ljust(16) + "".join(f"{np.median(table[r]):6.3f}".rjust(18) for r in args.richness))
    print(f"{len(records)} view pairs in {time.perf_counter() - start:.0f} s")
    if args.json:
        args.json.write_text(json.dumps(records, indent=1))
    if args.sheet:
        write_sheet(sheet, args.sheet)
        print(f"contact sheet: {args.sheet}")


if __name__ == "__main__":
    main()
