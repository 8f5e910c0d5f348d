"""``binsim segment``: predicted instance masks for a BOP dataset, from the segmenter or the noise model.

The last line printed gives the masks' quality against the GT: ``AP50 ...  mean IoU ...``
(:mod:`binsim.masks.quality`); the same figures go to ``DIR/mask_quality.json``.
"""

from __future__ import annotations

import argparse
from pathlib import Path


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser(
        "segment", help="write predicted instance masks (segmenter or GT + noise model) and their quality",
        description="By default the class-agnostic segmenter (depth, normals, colour; no learned weights). "
                    "With --noise: the GT visible masks through the seeded noise model. With --onnx: your own "
                    "segmentation model. Output: a folder with the "
                    "dataset's scene layout (SPLIT/SCENE/mask_pred/, mask_pred.json), read by `binsim eval --masks`.",
    )
    parser.add_argument("dataset", type=Path, help="BOP dataset folder")
    parser.add_argument("--out", type=Path, required=True, help="mask folder to write (not the dataset)")
    parser.add_argument("--noise", action="append", default=None, metavar="FILE.yaml|KEY=VALUE",
                        help="use the noise model: a YAML file of its parameters, or KEY=VALUE (repeatable), "
                             "e.g. --noise jitter_px=2 --noise merge_prob=0.2 (docs/masks.md)")
    parser.add_argument("--settings", type=Path, default=None, metavar="FILE.yaml",
                        help="segmenter thresholds (docs/masks.md); default the built-in ones")
    parser.add_argument("--onnx", type=Path, default=None, metavar="MODEL.onnx",
                        help="use a segmentation model of your own: image (1, 3, H, W) in [0, 1] in, outputs 'masks' "
                             "(N, H, W) and 'scores' (N,) (docs/masks.md)")
    parser.add_argument("--min-score", type=float, default=0.5, help="with --onnx: drop instances scoring less")
    parser.add_argument("--seed", type=int, default=0, help="seed of the noise model / RANSAC (default 0)")
    parser.add_argument("--scenes", type=int, nargs="+", default=None, help="scene ids (default: all)")
    parser.add_argument("--split", default="test")
    parser.add_argument("--sensor", default=None, help="BOP sensor suffix of file names, e.g. xyz for XYZ-IBD")
    parser.set_defaults(run=run_segment)


def noise_mapping(values: list[str]) -> tuple[dict, str]:
    """The noise parameters named by ``--noise`` values (YAML files and KEY=VALUE pairs, later
    ones winning) and a source text for messages."""
    from binsim.generation.scenario import ConfigError
    from binsim.io.yaml_io import parse_yaml, read_yaml

    data: dict = {}
    for value in values:
        if "=" in value:
            key, text = value.split("=", 1)
            data[key.strip()] = parse_yaml(text)
        elif value.endswith((".yaml", ".yml")):
            loaded = read_yaml(Path(value), what="mask-noise file", error=ConfigError) or {}
            if not isinstance(loaded, dict):
                raise ConfigError(f"{value} must be a mapping of noise parameters; got {type(loaded).__name__}")
            data.update(loaded)
        else:
            raise ConfigError(f"--noise {value!r}: expected KEY=VALUE or a .yaml file")
    return data, f"--noise {' '.join(values)}"


def run_segment(args: argparse.Namespace) -> int:
    from binsim.cli.progress import progress_bar
    from binsim.bop.reader import scene_ids
    from binsim.generation.scenario import ConfigError
    from binsim.io.atomic import check_writable_folder
    from binsim.io.yaml_io import read_yaml
    from binsim.masks.dataset_run import noise_source, onnx_source, segmenter_source, write_masks
    from binsim.masks.onnx_segmenter import OnnxSegmenter
    from binsim.masks.files import check_mask_folder
    from binsim.masks.noise import noise_from_mapping
    from binsim.masks.segmenter import settings_from_mapping

    chosen = [name for name, value in (("--noise", args.noise), ("--settings", args.settings), ("--onnx", args.onnx))
              if value]
    if len(chosen) > 1:
        raise ConfigError(f"{' and '.join(chosen)} choose different mask sources; give one")
    check_writable_folder(check_mask_folder(args.out, args.dataset))
    if args.onnx:
        model = OnnxSegmenter(args.onnx, min_score=args.min_score)
        name, settings, source = "onnx", model.settings, onnx_source(model)
    elif args.noise:
        noise = noise_from_mapping(*noise_mapping(args.noise))
        name, settings, source = "noise", noise.as_dict(), noise_source(noise)
    else:
        data = read_yaml(args.settings, what="segmenter settings file", error=ConfigError) if args.settings else {}
        segmenter = settings_from_mapping(data or {}, str(args.settings or "segmenter settings"))
        name, settings, source = "segmenter", segmenter.as_dict(), segmenter_source(segmenter)
    total = len(args.scenes) if args.scenes else len(scene_ids(args.dataset, args.split))
    with progress_bar(total, f"segment ({name})") as bar:
        quality = write_masks(args.dataset, args.out, source, name=name, settings=settings, seed=args.seed,
                              split=args.split, sensor=args.sensor, scenes=args.scenes, progress=bar.update)
    print(f"wrote {args.out} ({name})")
    print(quality.summary_line())
    return 0
