"""Sensor models: pipeline cost per frame, and hole fraction / depth RMSE against the ideal depth.

1. Cost: the noise pipeline (``Sensor.apply``, image formation included) on a frame at each
   preset's native resolution (a box on a plane seen at 0.8 m), median over repeats.
2. Effect: each preset sees the same settled pile from one pose at its native K and
   resolution (times ``--scale``), rendered noise-free by MuJoCo: the ``scenarios/quick.yaml``
   scene (hex nuts in a tote at ~0.5 m) and an XYZ-IBD-like pile (25 hex nuts in a tote seen
   from 0.7 m straight above). Hole fraction = surface pixels without a measurement; RMSE over
   pixels measured and ideal.

Usage: .venv/bin/python benchmarks/bench_sensors.py [--repeats N] [--scale S]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import describe_machine  # noqa: E402

import binsim  # noqa: E402,F401  (sets the headless GL default)
from assets_procedural.asset import Material  # noqa: E402
from binsim.generation.camera import look_at  # noqa: E402
from binsim.generation.scenario import PhysicsConfig, load_scenario  # noqa: E402
from binsim.generation.pipeline import compose_scene, container_of, dataset_assets, sample_view  # noqa: E402
from binsim.generation import seeding  # noqa: E402
from binsim.generation.physics.settle import settle_pile  # noqa: E402
from binsim.generation.render.base import Frame  # noqa: E402
from binsim.generation.scene import Container  # noqa: E402
from binsim.generation.sensors import PRESETS  # noqa: E402
from binsim.generation.sensors.pipeline import simulate  # noqa: E402
from binsim.inspection.sensor_comparison import views_through_sensors  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
MATTE = Material(albedo_rgb=(0.8, 0.8, 0.8), metallic=0.0, roughness=0.8, specular=0.1)


def box_frame(intrinsics) -> Frame:
    """A 10 cm box top at 0.7 m on a plane at 0.8 m, centred, at the given intrinsics."""
    u = (np.arange(intrinsics.width) - intrinsics.cx) / intrinsics.fx
    v = (np.arange(intrinsics.height) - intrinsics.cy) / intrinsics.fy
    top = (np.abs(u[None, :] * 0.7) <= 0.05) & (np.abs(v[:, None] * 0.7) <= 0.05)
    depth = np.where(top, 0.7, 0.8).astype(np.float32)
    rgb = np.full((*depth.shape, 3), 140, np.uint8)
    return Frame(rgb=rgb, depth_m=depth, instance_ids=top.astype(np.int32), amodal_masks=top[None])


def cost_table(repeats: int) -> None:
    print(f"\n1. pipeline cost per frame at native resolution (median of {repeats})")
    print(f"{'sensor':19s} {'resolution':>10s} {'ms':>8s} {'Mpx/s':>6s}")
    for sensor in PRESETS.values():
        frame = box_frame(sensor.intrinsics)
        times = []
        for seed in range(repeats):
            start = time.perf_counter()
            simulate(sensor, frame.rgb, frame.depth_m, frame.instance_ids, K=sensor.intrinsics.K, materials=[MATTE],
                     rng=np.random.default_rng(seed))
            times.append(time.perf_counter() - start)
        w, h = sensor.resolution
        median = float(np.median(times))
        print(f"{sensor.name:19s} {f'{w}x{h}':>10s} {median * 1000:8.1f} {w * h / median / 1e6:6.1f}")


def quick_scene():
    """The first scene of scenarios/quick.yaml and its first camera pose."""
    scenario = load_scenario(ROOT / "scenarios" / "quick.yaml")
    assets = dataset_assets(scenario)
    obj_ids, targets = compose_scene(
        scenario, rng=np.random.default_rng(seeding.scene_stream(scenario.seed, 0, seeding.COMPOSITION)), scene_index=0
    )
    container = container_of(scenario)
    state, _ = settle_pile(
        assets, obj_ids, targets, container, config=scenario.physics,
        seed_sequence=seeding.scene_stream(scenario.seed, 0, seeding.PHYSICS),
    )
    camera = sample_view(scenario.camera, rng=np.random.default_rng(seeding.scene_stream(scenario.seed, 0, seeding.VIEWS)))
    return assets, state, camera.world_to_cam


def metal_pile(count: int):
    """``count`` hex nuts settled in a 40 x 30 cm tote, camera 0.7 m above the floor centre."""
    from binsim.generation.scenario import scenario_from_dict

    scenario = scenario_from_dict({"name": "metal", "seed": 0, "objects": [{"family": "hex_nut"}]})
    assets = dataset_assets(scenario)
    container = Container("bin", (0.4, 0.3), 0.12, 0.01)
    state, _ = settle_pile(
        assets, [1] * count, [True] * count, container, config=PhysicsConfig(max_time_s=12.0),
        seed_sequence=np.random.SeedSequence(0),
    )
    return assets, state, look_at(np.array([0.0, 0.0, 0.7]), np.zeros(3))


def effect_table(title: str, scene, scale: float) -> None:
    print(f"\n2. {title} (each sensor at {scale:g} x its native resolution)")
    print(f"{'sensor':19s} {'resolution':>10s} {'holes %':>8s} {'RMSE mm':>8s} {'sim s':>6s}")
    assets, state, world_to_cam = scene
    for name in PRESETS:
        start = time.perf_counter()
        (view,) = views_through_sensors(assets, state, world_to_cam, sensors=[name], scale=scale)
        elapsed = time.perf_counter() - start
        h, w = view.depth_m.shape
        print(
            f"{name:19s} {f'{w}x{h}':>10s} {view.stats.hole_fraction * 100:8.1f} "
            f"{view.stats.rmse_m * 1000:8.3f} {elapsed:6.1f}"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--scale", type=float, default=1.0, help="fraction of native resolution for part 2")
    parser.add_argument("--nuts", type=int, default=25, help="hex nuts in the metal pile")
    args = parser.parse_args()
    print(describe_machine(("numpy", "opencv-python-headless", "mujoco")))
    cost_table(args.repeats)
    effect_table("scenarios/quick.yaml, scene 0, view 0", quick_scene(), args.scale)
    effect_table(f"XYZ-IBD-like pile: {args.nuts} hex nuts in a tote, camera 0.7 m above", metal_pile(args.nuts), args.scale)
    print("\nsim s = render (MuJoCo, rgb + depth + ids + amodal masks) + sensor pipeline")


if __name__ == "__main__":
    main()
