"""``binsim generate`` and ``binsim preview``: make a dataset, look at a scene."""

from __future__ import annotations

import argparse
from pathlib import Path

from binsim.render import BACKENDS


def register(sub: argparse._SubParsersAction) -> None:
    gen = sub.add_parser("generate", help="generate (or resume) a BOP dataset from a scenario YAML")
    gen.add_argument("scenario", type=Path, help="scenario YAML file (see scenarios/)")
    gen.add_argument("--out", type=Path, required=True, help="dataset folder (created; resumed when it exists)")
    gen.add_argument("--scenes", type=int, default=4, help="number of scenes (default 4)")
    gen.add_argument("--images-per-scene", type=int, default=None, help="override the scenario's images_per_scene")
    gen.add_argument("--seed", type=int, default=None, help="override the scenario's seed")
    gen.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    gen.add_argument("--renderer", choices=sorted(BACKENDS), default="mujoco")
    gen.add_argument("--ideal-depth-exr", action="store_true", help="also write noise-free depth as EXR")
    gen.add_argument("--bop-sensor", default=None, metavar="SENSOR",
                     help="write BOP's sensor-suffixed layout (e.g. xyz: gray_xyz/, depth_xyz/, scene_gt_xyz.json, "
                          "camera_xyz.json as XYZ-IBD); read it back with --sensor SENSOR")
    gen.set_defaults(run=run_generate)

    prev = sub.add_parser("preview", help="contact sheet of one scene: image, depth, masks, GT axes")
    prev.add_argument("dataset", type=Path, help="BOP dataset folder")
    prev.add_argument("--scene", type=int, default=0)
    prev.add_argument("--image", type=int, default=0)
    prev.add_argument("--split", default="test")
    prev.add_argument("--out", type=Path, required=True, help="PNG file to write")
    prev.set_defaults(run=run_preview)


def run_generate(args: argparse.Namespace) -> int:
    from binsim.config import load_scenario
    from binsim.cli.progress import progress_bar
    from binsim.generate import GenerateOptions, generate_dataset

    scenario = load_scenario(args.scenario)
    changes = {}
    if args.seed is not None:
        changes["seed"] = args.seed
    if args.images_per_scene is not None:
        changes["images_per_scene"] = args.images_per_scene
    if changes:
        scenario = scenario.with_overrides(**changes)
    options = GenerateOptions(renderer=args.renderer, write_ideal_exr=args.ideal_depth_exr, bop_sensor=args.bop_sensor)
    with progress_bar(args.scenes, f"generate {scenario.name}") as bar:
        manifest = generate_dataset(
            scenario, args.out, scenes=args.scenes, options=options, workers=args.workers, progress=bar.update,
        )
    print(f"{len(manifest['scenes'])} scenes of {scenario.name!r} in {args.out}")
    return 0


def run_preview(args: argparse.Namespace) -> int:
    from binsim.preview import scene_contact_sheet

    scene_contact_sheet(args.dataset, args.split, args.scene, args.image, args.out)
    print(f"wrote {args.out}")
    return 0
