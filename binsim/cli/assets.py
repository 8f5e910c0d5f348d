"""``binsim assets list|export|preview``: the procedural object library."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import assets_procedural as ap
from assets_procedural.geometry import point_set_diameter
from binsim.io.atomic import check_writable_file, check_writable_folder
from binsim.bop.models_writer import write_models_folder


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("assets", help="list, export and preview the procedural object families")
    verbs = parser.add_subparsers(dest="verb", required=True)

    listing = verbs.add_parser("list", help="families with size, symmetry class, textured/metal")
    listing.set_defaults(run=run_list)

    export = verbs.add_parser("export", help="write a BOP models/ folder (PLY in mm, models_info.json)")
    export.add_argument("--out", type=Path, required=True, help="dataset folder; models/ is written inside")
    _add_selection(export)
    export.set_defaults(run=run_export)

    preview = verbs.add_parser("preview", help="contact sheet PNG of the families, rendered 1:1 as a scene camera sees them")
    preview.add_argument("--out", type=Path, required=True, help="PNG file to write")
    preview.add_argument("--resolution", type=int, nargs=2, default=(640, 480), metavar=("W", "H"), help="camera image size")
    preview.add_argument("--fx", type=float, default=550.0, help="focal length, pixels (default: IC-BIN's camera)")
    preview.add_argument("--distance", type=float, default=0.7, help="camera distance, metres")
    preview.add_argument("--renderer", choices=("mujoco", "pyrender"), default="mujoco")
    _add_selection(preview)
    preview.set_defaults(run=run_preview)


def _add_selection(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--families", nargs="+", default=list(ap.FAMILIES), metavar="NAME", help="default: all")
    parser.add_argument(
        "--seed", type=int, default=None,
        help="draw parameters within the documented ranges from this seed (default: each family's defaults)",
    )


def selected_assets(families: list[str], seed: int | None) -> dict[int, ap.ObjectAsset]:
    """obj_id (1-based, in the given order) -> asset; parameters sampled when ``seed`` is given."""
    recipes = [ap.recipe(name) for name in families]  # fails early on an unknown name
    root = np.random.SeedSequence(0 if seed is None else seed)
    assets = {}
    for obj_id, (recipe, child) in enumerate(zip(recipes, root.spawn(len(recipes))), start=1):
        rng = np.random.default_rng(child)
        params = recipe.sample_params(rng) if seed is not None else None
        assets[obj_id] = recipe.build(params, rng)
    return assets


def run_list(args: argparse.Namespace) -> int:
    rows = [("family", "kind", "size x*y*z (mm)", "diameter (mm)", "symmetry (defaults)", "collision")]
    for name in ap.FAMILIES:
        recipe = ap.recipe(name)
        _, visual, symmetries = recipe.visual(None, np.random.default_rng(0))
        size = np.ptp(visual.vertices_m, axis=0) * 1000.0
        diameter = point_set_diameter(visual.vertices_m) * 1000.0
        rows.append((
            name,
            "textured" if recipe.textured else "metal",
            " x ".join(f"{s:.0f}" for s in size),
            f"{diameter:.0f}",
            symmetries.symmetry_class,
            recipe.collision,
        ))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    for i, row in enumerate(rows):
        print("  ".join(cell.ljust(w) for cell, w in zip(row, widths)).rstrip())
        if i == 0:
            print("  ".join("-" * w for w in widths))
    return 0


def run_export(args: argparse.Namespace) -> int:
    out = check_writable_folder(args.out)
    assets = selected_assets(args.families, args.seed)
    write_models_folder(out / "models", assets)
    print(f"wrote {len(assets)} models to {out / 'models'}")
    return 0


def run_preview(args: argparse.Namespace) -> int:
    from binsim.generation.limits import RESOLUTION_PX, check_option
    from binsim.inspection.asset_preview import contact_sheet

    for option, value in zip(("--resolution W", "--resolution H"), args.resolution):
        check_option(option, value, RESOLUTION_PX)
    check_writable_file(args.out)
    assets = selected_assets(args.families, args.seed)
    contact_sheet(
        list(assets.values()), args.out, resolution=tuple(args.resolution), focal_px=args.fx,
        distance_m=args.distance, renderer=args.renderer,
    )
    print(f"wrote {args.out}")
    return 0
