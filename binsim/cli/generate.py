"""``binsim generate`` and ``binsim preview``: make a dataset, look at a scene."""

from __future__ import annotations

import argparse
from pathlib import Path

from binsim.cli import scale_out
from binsim.scenarios import resolve
from binsim.generation.render import BACKENDS


def register(sub: argparse._SubParsersAction) -> None:
    gen = sub.add_parser("generate", help="generate (or resume) a BOP dataset from a scenario YAML")
    gen.add_argument("scenario", type=Path, help="scenario YAML file, or the name of a shipped one (binsim scenarios list)")
    gen.add_argument("--out", type=Path, required=True, help="dataset folder (created; resumed when it exists)")
    gen.add_argument("--scenes", type=int, default=4, help="number of scenes (default 4)")
    gen.add_argument("--images-per-scene", type=int, default=None, help="override the scenario's images_per_scene")
    gen.add_argument("--seed", type=int, default=None, help="override the scenario's seed")
    scale_out.add_arguments(gen)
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
    from binsim.io.atomic import check_writable_folder
    from binsim.scaleout.cluster import check_workers_see
    from binsim.generation.scenario import load_scenario
    from binsim.cli.progress import progress_bar
    from binsim.generation.dataset import generate_dataset
    from binsim.generation.prench_mix import format_mix
    from binsim.generation.pipeline import GenerateOptions
    from binsim.generation.limits import MAX_SCENES, check_option, check_scene_memory
    from binsim.report.prench_stats import stats_table
    from binsim.report.table import to_markdown
    from binsim.runner.dataset_stats import dataset_stats

    check_option("--scenes", args.scenes, (1, MAX_SCENES))
    scale_out.check_arguments(args)
    scenario = load_scenario(resolve(args.scenario))
    changes = {}
    if args.seed is not None:
        changes["seed"] = args.seed
    if args.images_per_scene is not None:
        changes["images_per_scene"] = args.images_per_scene
    if changes:
        scenario = scenario.with_overrides(**changes)
    check_scene_memory(scenario, workers=args.workers)
    options = GenerateOptions(renderer=args.renderer, write_ideal_exr=args.ideal_depth_exr, bop_sensor=args.bop_sensor)
    with scale_out.opened_executor(args) as executor:
        check_workers_see(executor, check_writable_folder(args.out).resolve(), write=True)
        with progress_bar(args.scenes, f"generate {scenario.name}") as bar:
            manifest = generate_dataset(
                scenario, args.out, scenes=args.scenes, options=options, workers=args.workers, executor=executor,
                progress=bar.update,
            )
    print(f"{len(manifest['scenes'])} scenes of {scenario.name!r} in {args.out}")
    stats = dataset_stats(args.out, sensor=args.bop_sensor)
    print(to_markdown(stats_table([(f"{scenario.name} (PRENCH)", stats)], compact=True)))
    if manifest.get("prench_mix"):  # the target and the candidates; the achieved shares are in the table above
        print(format_mix(manifest["prench_mix"]))
    return 0


def run_preview(args: argparse.Namespace) -> int:
    from binsim.io.atomic import check_writable_file
    from binsim.inspection.preview import scene_contact_sheet

    check_writable_file(args.out)
    scene_contact_sheet(args.dataset, args.split, args.scene, args.image, args.out)
    print(f"wrote {args.out}")
    return 0
