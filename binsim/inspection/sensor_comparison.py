"""One scene through every sensor: re-render a generated BOP scene and run each preset on it.

The scene's geometry comes from the dataset itself: the scenario in ``binsim_manifest.json``
rebuilds the objects exactly (meshes, textures, materials; seeds are part of the scenario),
the container comes from its placement, and the instance poses and the camera pose from
``scene_gt.json`` and ``scene_camera.json`` (``cam_R_w2c``, ``cam_t_w2c``). Each sensor then
sees the scene from that pose with its own native K and resolution (times ``scale``),
rendered noise-free by the MuJoCo renderer under a fixed light, so its ideal depth is exact
and the error maps compare like with like. Only datasets written by ``binsim generate``
carry what this needs.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from binsim.bop.layout import MANIFEST, pose_from_bop
from binsim.bop.reader import BopFormatError, load_json
from binsim.generation.camera import Camera, invert_rigid
from binsim.generation.limits import SENSOR_SCALE, check_option
from binsim.generation.scenario import scenario_from_dict
from binsim.generation.pipeline import container_of, dataset_assets
from binsim.generation.render import open_renderer
from binsim.generation.render.base import Light, Lighting
from binsim.report.figures import figure_png, pyplot
from binsim.generation.scene import InstanceState, SceneState
from binsim.generation.sensors import PRESETS, get_sensor
from binsim.generation.sensors.pipeline import simulate

#: Pixel error beyond which the error panel saturates, metres.
ERROR_SCALE_M = 0.005
#: The fixed light of every comparison render: one directional light from above, some ambient.
COMPARE_LIGHTING = Lighting(lights=(Light(direction=np.array([0.3, 0.2, -1.0]), diffuse=0.6),), ambient=0.2)


@dataclass(frozen=True)
class DepthStats:
    """Measured depth against the ideal one.

    Attributes
    ----------
    hole_fraction : float
        Share of pixels with an ideal surface but no measurement.
    rmse_m : float
        Root-mean-square error over pixels measured and ideal, metres (nan if none).
    """

    hole_fraction: float
    rmse_m: float


def depth_stats(measured_m: np.ndarray, ideal_m: np.ndarray) -> DepthStats:
    """Hole fraction and RMSE of a measured (H, W) depth map against the ideal one (metres)."""
    surface = ideal_m > 0
    both = surface & (measured_m > 0)
    holes = float((surface & ~both).sum() / max(int(surface.sum()), 1))
    error = measured_m[both].astype(np.float64) - ideal_m[both]
    return DepthStats(hole_fraction=holes, rmse_m=float(np.sqrt(np.mean(error**2))) if error.size else float("nan"))


@dataclass(frozen=True, eq=False)
class SensorView:
    """One sensor's result on the scene: its image, depth and the ideal depth it is scored against."""

    sensor: str
    image: np.ndarray
    depth_m: np.ndarray
    ideal_depth_m: np.ndarray
    stats: DepthStats


def scene_from_dataset(scene_dir: Path, im_id: int = 0):
    """Rebuild image ``im_id`` of a generated scene: (assets, SceneState, world_to_cam (4, 4)).

    Parameters
    ----------
    scene_dir : Path
        ``DATASET/SPLIT/SCENE_ID`` folder of a dataset made by ``binsim generate``.
    """
    scene_dir = Path(scene_dir)
    dataset = scene_dir.parents[1]
    manifest = load_json(dataset / MANIFEST)
    if "scenario" not in manifest:
        raise BopFormatError(f"{dataset / MANIFEST}: no 'scenario' entry; compare needs a dataset made by binsim generate")
    scenario = scenario_from_dict(manifest["scenario"], source=str(dataset / MANIFEST))
    camera_entry = load_json(scene_dir / "scene_camera.json").get(str(im_id))
    gts = load_json(scene_dir / "scene_gt.json").get(str(im_id))
    if camera_entry is None or gts is None or "cam_R_w2c" not in camera_entry:
        raise BopFormatError(f"{scene_dir}: image {im_id} has no scene_camera entry with cam_R_w2c / cam_t_w2c or no scene_gt entry")
    world_to_cam = pose_from_bop(camera_entry["cam_R_w2c"], camera_entry["cam_t_w2c"])
    cam_to_world = invert_rigid(world_to_cam)
    instances = tuple(
        InstanceState(obj_id=int(gt["obj_id"]), pose_world=cam_to_world @ pose_from_bop(gt["cam_R_m2c"], gt["cam_t_m2c"]))
        for gt in gts
    )
    state = SceneState(instances=instances, container=container_of(scenario), settle_time_s=0.0, attempts=1)
    return dataset_assets(scenario), state, world_to_cam


def views_through_sensors(
    assets, state, world_to_cam: np.ndarray, *, sensors: Sequence[str] = tuple(PRESETS), scale: float = 1.0,
    seed: int = 0, renderer: str = "mujoco",
) -> list[SensorView]:
    """Render a scene from one pose for each sensor (its native K and resolution x ``scale``) and apply its model.

    Parameters
    ----------
    assets : mapping obj_id -> ObjectAsset
    state : SceneState
    world_to_cam : (4, 4) float
        Camera pose shared by every sensor.
    sensors : sequence of preset names
    scale : float in :data:`binsim.generation.limits.SENSOR_SCALE` ([0.05, 1])
        Fraction of each sensor's native resolution to render at (K scales with it).
    seed : int
        Seed of every sensor's noise.
    """
    check_option("scale", scale, SENSOR_SCALE)
    materials = [assets[inst.obj_id].visual.material for inst in state.instances]
    views = []
    for name in sensors:
        sensor = get_sensor(name)
        width, height = (max(16, round(s * scale)) for s in sensor.resolution)
        intrinsics = sensor.intrinsics.scaled_to(width, height)
        camera = Camera(K=intrinsics.K, width=width, height=height, world_to_cam=world_to_cam)
        with open_renderer(renderer, assets, state, width=width, height=height) as backend:
            frame = backend.render(camera, COMPARE_LIGHTING)
        out = simulate(sensor, frame.rgb, frame.depth_m, frame.instance_ids, K=camera.K, materials=materials,
                       rng=np.random.default_rng(seed))
        views.append(SensorView(name, out.image, out.depth_m, np.array(frame.depth_m), depth_stats(out.depth_m, frame.depth_m)))
    return views


def comparison_png(views: Sequence[SensorView]) -> bytes:
    """PNG bytes of the side-by-side panel: one row per sensor, columns image / depth / holes / error."""
    fig, axes = pyplot().subplots(len(views), 4, figsize=(16, 3.2 * len(views)), dpi=90, squeeze=False)
    surfaces = np.concatenate([v.ideal_depth_m[v.ideal_depth_m > 0] for v in views])
    depth_range = (float(np.percentile(surfaces, 1)), float(np.percentile(surfaces, 99))) if surfaces.size else (0, 1)
    for row, view in zip(axes, views):
        gray = view.image.ndim == 2
        row[0].imshow(view.image, cmap="gray" if gray else None, vmin=0, vmax=255)
        row[0].set_title(f"{view.sensor}: {'gray' if gray else 'rgb'} {view.image.shape[1]}x{view.image.shape[0]}")
        shown = row[1].imshow(np.where(view.depth_m > 0, view.depth_m, np.nan), cmap="turbo", vmin=depth_range[0], vmax=depth_range[1])
        fig.colorbar(shown, ax=row[1], label="depth (m)")
        row[1].set_title("measured depth")
        holes = (view.ideal_depth_m > 0) & (view.depth_m == 0)
        row[2].imshow(holes, cmap="gray_r")
        row[2].set_title(f"holes: {view.stats.hole_fraction * 100:.1f}% of surface pixels")
        both = (view.ideal_depth_m > 0) & (view.depth_m > 0)
        error = np.where(both, view.depth_m - view.ideal_depth_m, np.nan) * 1000.0
        shown = row[3].imshow(error, cmap="coolwarm", vmin=-ERROR_SCALE_M * 1000, vmax=ERROR_SCALE_M * 1000)
        fig.colorbar(shown, ax=row[3], label="measured - ideal (mm)")
        row[3].set_title(f"error: RMSE {view.stats.rmse_m * 1000:.2f} mm")
        for ax in row:
            ax.set_axis_off()
    return figure_png(fig)
