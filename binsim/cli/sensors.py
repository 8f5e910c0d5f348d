"""``binsim sensors list``, ``compare`` and ``check``: the sensor presets, their effect on a scene, their plane-target figures."""

from __future__ import annotations

import argparse
from pathlib import Path

#: Axial noise model -> the parameter whose source note the table shows.
_NOISE_SOURCE_PARAM = {"triangulation": "sigma_d_px", "kinect": "kinect_a_m"}

def register(sub: argparse._SubParsersAction) -> None:
    sensors = sub.add_parser("sensors", help="depth-sensor presets: list them, compare them on a scene")
    actions = sensors.add_subparsers(dest="sensors_command", required=True)
    listing = actions.add_parser("list", help="table of presets with their key figures and sources")
    listing.add_argument("--sources", action="store_true", help="also print the source note of every parameter")
    listing.set_defaults(run=run_list)

    compare = actions.add_parser("compare", help="one generated scene through every sensor, side by side (PNG)")
    compare.add_argument("scene_dir", type=Path, help="scene folder DATASET/test/000000 of a dataset made by binsim generate")
    compare.add_argument("--out", type=Path, required=True, help="PNG file to write")
    compare.add_argument("--image", type=int, default=0, help="image id in the scene (default 0)")
    compare.add_argument("--sensors", nargs="+", default=None, help="preset names (default: all)")
    compare.add_argument("--scale", type=float, default=0.5, help="fraction of each sensor's native resolution (default 0.5)")
    compare.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    compare.set_defaults(run=run_compare)

    check = actions.add_parser("check", help="plane-target depth-quality metrics of presets against their reference figures")
    check.add_argument("--sensor", nargs="+", default=None, help="preset names (default: all)")
    check.add_argument("--out", type=Path, required=True, help="folder for sensor_check.md, .json and .png")
    check.add_argument("--frames", type=int, default=10, help="frames per condition (default 10)")
    check.add_argument("--scale", type=float, default=0.25, help="fraction of each sensor's native resolution (default 0.25)")
    check.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    check.set_defaults(run=run_check)

def preset_table() -> list[str]:
    """Lines of the preset table: key figures of every preset and the source of its noise model."""
    from binsim.generation.sensors import PRESETS, predicted_sigma

    header = f"{'name':19s} {'kind':32s} {'mod':4s} {'resolution':>10s} {'fx px':>8s} {'range m':>11s} {'base mm':>7s} {'unit mm':>7s} {'sigma@0.7m mm':>13s}  noise source"
    lines = [header, "-" * len(header)]
    for sensor in PRESETS.values():
        w, h = sensor.resolution
        source = sensor.sources.get(_NOISE_SOURCE_PARAM.get(sensor.axial.model, ""), "no noise")
        lines.append(
            f"{sensor.name:19s} {sensor.kind:32s} {sensor.modality:4s} {f'{w}x{h}':>10s} {sensor.intrinsics.fx:8.1f} "
            f"{f'{sensor.min_range_m:.2f}-{sensor.max_range_m:.2f}':>11s} {sensor.emitter.baseline_m * 1000:7.0f} "
            f"{sensor.depth_unit_m * 1000:7.2f} {float(predicted_sigma(sensor, 0.7)) * 1000:13.3f}  {source}"
        )
    return lines

def run_list(args: argparse.Namespace) -> int:
    from binsim.generation.sensors import PRESETS

    print("\n".join(preset_table()))
    print("(v) = read in a primary source, (u) = assumption; see docs/sensors.md")
    if args.sources:
        for sensor in PRESETS.values():
            print(f"\n{sensor.name}:")
            for key, note in sensor.sources.items():
                print(f"  {key:22s} {note}")
    return 0

def run_compare(args: argparse.Namespace) -> int:
    from binsim.io.atomic import check_writable_file, write_bytes_atomic
    from binsim.generation.sensors import PRESETS
    from binsim.generation.limits import SENSOR_SCALE, check_option
    from binsim.inspection.sensor_comparison import comparison_png, scene_from_dataset, views_through_sensors

    check_option("--scale", args.scale, SENSOR_SCALE)
    check_writable_file(args.out)
    assets, state, world_to_cam = scene_from_dataset(args.scene_dir, args.image)
    views = views_through_sensors(
        assets, state, world_to_cam, sensors=args.sensors or list(PRESETS), scale=args.scale, seed=args.seed
    )
    write_bytes_atomic(args.out, comparison_png(views))
    for view in views:
        print(f"{view.sensor:19s} holes {view.stats.hole_fraction * 100:5.1f}%  RMSE {view.stats.rmse_m * 1000:7.3f} mm")
    print(f"wrote {args.out}")
    return 0

def run_check(args: argparse.Namespace) -> int:
    import json

    import numpy as np

    from binsim.io.atomic import check_writable_folder, write_bytes_atomic
    from binsim.generation.sensors import PRESETS, get_sensor
    from binsim.generation.limits import SENSOR_CHECK_FRAMES, SENSOR_SCALE, check_option
    from binsim.inspection.sensor_check import check_png, check_sensor, markdown_report, summarise

    check_option("--frames", args.frames, SENSOR_CHECK_FRAMES)
    check_option("--scale", args.scale, SENSOR_SCALE)
    out = check_writable_folder(args.out)
    rng = np.random.default_rng(args.seed)
    rows, summaries = [], {}
    for name, stream in zip(args.sensor or list(PRESETS), rng.spawn(len(args.sensor or PRESETS))):
        sensor = get_sensor(name)
        sensor_rows = check_sensor(sensor, rng=stream, frames=args.frames, scale=args.scale)
        rows += sensor_rows
        summaries[sensor.name] = summarise(sensor_rows, sensor.axial.reference_distance_m)
        print(f"{sensor.name:19s} " + "  ".join(f"{k} {v:.3g}" for k, v in summaries[sensor.name].items()))
    meta = {"seed": args.seed, "frames": args.frames, "scale": args.scale}
    write_bytes_atomic(out / "sensor_check.md", markdown_report(rows, summaries).encode())
    write_bytes_atomic(out / "sensor_check.json", json.dumps({**meta, "summary": summaries, "rows": rows}, indent=1).encode())
    write_bytes_atomic(out / "sensor_check.png", check_png(rows))
    print(f"wrote {out}/sensor_check.md, .json, .png")
    return 0
