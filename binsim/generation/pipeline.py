"""One scene of a scenario, from (scenario, scene index) alone: objects, pile, views, PRENCH entries.

The pile is settled with MuJoCo (:mod:`binsim.generation.physics.settle`), re-seeded when it cannot
be made valid; every view is rendered, lit and passed through the scenario's sensor. A scenario
with a PRENCH mix target builds candidates of each scene (``candidate``), one of which
:mod:`binsim.generation.prench_mix` writes. Nothing is written here: :mod:`binsim.generation.dataset`
writes the scene and keeps the dataset's files.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any, Mapping

import numpy as np

import assets_procedural as ap
from binsim.bop.prench_entries import ModelSamples, annotate_image, model_samples
from binsim.bop.writer import SceneRecord, ViewRecord
from binsim.generation import seeding
from binsim.generation.camera import Camera, intrinsic_matrix, sample_camera
from binsim.generation.lighting import sample_lighting
from binsim.generation.physics.model import PileError
from binsim.generation.physics.settle import settle_pile
from binsim.generation.render import open_renderer
from binsim.generation.scenario import CameraConfig, ConfigError, Scenario
from binsim.generation.scene import Container, SceneState
from binsim.eval.symmetry import symmetry_transforms
from binsim.generation.sensors import get_sensor
from binsim.generation.sensors.pipeline import simulate

#: A scene whose pile fails all its attempts is replaced by up to this many re-seeded stand-ins.
RESEEDS = 3

@dataclass(frozen=True)
class GenerateOptions:
    """How to generate (not what: that is the scenario).

    Attributes
    ----------
    renderer : {"mujoco", "pyrender"}
    write_ideal_exr : bool
        Also write the noise-free depth as float32 EXR (``depth_ideal/``).
    bop_sensor : str or None
        BOP sensor suffix of image folders and JSON files (``"xyz"``: XYZ-IBD's ``gray_xyz/``,
        ``scene_gt_xyz.json``, ``camera_xyz.json`` ...); None writes the classic layout.
    """

    renderer: str = "mujoco"
    write_ideal_exr: bool = False
    bop_sensor: str | None = None


def dataset_assets(scenario: Scenario, *, cache_dir: Path | None | object = None) -> dict[int, ap.ObjectAsset]:
    """obj_id -> asset for every object (targets first, then distractor families).

    Free parameters are drawn once per dataset from the object's stream; the scenario's
    ``label_richness`` overrides that parameter of every textured object.
    """
    entries = [(o.family, dict(o.params)) for o in scenario.objects]
    entries += [(family, {}) for family in scenario.placement.distractor_families]
    assets = {}
    for index, (family, fixed) in enumerate(entries):
        recipe = ap.recipe(family)
        if scenario.label_richness is not None and any(p.name == "label_richness" for p in recipe.params):
            fixed["label_richness"] = scenario.label_richness
        rng = np.random.default_rng(seeding.object_stream(scenario.seed, index))
        params = recipe.sample_params(rng, fixed=fixed)
        kwargs = {} if cache_dir is None else {"cache_dir": cache_dir}
        assets[index + 1] = recipe.build(params, rng, **kwargs)
    return assets


def balanced_target(seed: int, scene_index: int, n_objects: int) -> int:
    """The target obj_id (1-based) of scene ``scene_index`` when objects are drawn ``balanced``.

    Scenes ``b * n_objects`` to ``(b + 1) * n_objects - 1`` take every object once, in the
    order of a permutation drawn from block ``b``'s own stream, so a scene's object depends
    only on (seed, scene index).
    """
    block, position = divmod(scene_index, n_objects)
    order = np.random.default_rng(seeding.object_order_stream(seed, block)).permutation(n_objects)
    return int(order[position]) + 1


def compose_scene(scenario: Scenario, *, rng: np.random.Generator, scene_index: int) -> tuple[list[int], list[bool]]:
    """Which instances scene ``scene_index`` holds: (obj_id per instance, target flag per instance).

    ``rng`` draws the targets (``object_draw: random``), their counts and the distractors.
    """
    n_objects = len(scenario.objects)
    if scenario.object_draw == "balanced":
        target_ids = [balanced_target(scenario.seed, scene_index, n_objects)]
    else:
        n_targets = int(rng.integers(scenario.targets_per_scene[0], scenario.targets_per_scene[1] + 1))
        target_ids = sorted(int(i) + 1 for i in rng.choice(n_objects, size=n_targets, replace=False))
    obj_ids, targets = [], []
    for obj_id in target_ids:
        count = scenario.counts_of(obj_id).draw(rng)
        obj_ids += [obj_id] * count
        targets += [True] * count
    families = scenario.placement.distractor_families
    n_distractors = int(rng.integers(scenario.placement.distractors[0], scenario.placement.distractors[1] + 1))
    if families and n_distractors:
        picks = rng.integers(0, len(families), size=n_distractors)
        obj_ids += [n_objects + 1 + int(p) for p in picks]
        targets += [False] * n_distractors
    return obj_ids, targets


def sample_view(config: CameraConfig, *, rng: np.random.Generator) -> Camera:
    """A camera drawn from a scenario's camera ranges (:func:`binsim.generation.camera.sample_camera`)."""
    K = intrinsic_matrix(config.fx, config.fy, *config.principal_point)
    return sample_camera(K, config.resolution, distance_m=config.distance_m, elevation_deg=config.elevation_deg,
                         azimuth_deg=config.azimuth_deg, target_jitter_m=config.target_jitter_m, rng=rng)


def container_of(scenario: Scenario) -> Container:
    p = scenario.placement
    return Container(p.mode, p.inner_size_m, p.wall_height_m, p.wall_thickness_m)


def settle_scene(
    scenario: Scenario, assets: Mapping[int, ap.ObjectAsset], scene_index: int, *, candidate: int = 0
) -> tuple[SceneState, int, list[dict[str, Any]], float]:
    """The pile of scene ``scene_index``, re-seeded (up to ``RESEEDS`` times) when it cannot be made valid.

    ``candidate`` c >= 1: the pile of the scene's c-th candidate for a PRENCH mix (the scene's
    composition, its own physics stream).

    Returns
    -------
    state : SceneState
    replacement : int
        0 for the scene's own seed, k for its k-th re-seeded stand-in (``seeding.scene_stream``).
    reseeds : list of {"replacement": int, "reason": str}
        Why each earlier seed was given up.
    wall_s : float
        Wall-clock seconds of physics, all seeds.
    """
    reseeds, start = [], time.perf_counter()
    for replacement in range(RESEEDS + 1):
        stream = partial(seeding.scene_stream, scenario.seed, scene_index, replacement=replacement)
        obj_ids, targets = compose_scene(scenario, rng=np.random.default_rng(stream(seeding.COMPOSITION)),
                                       scene_index=scene_index)
        try:
            state, _ = settle_pile(assets, obj_ids, targets, container_of(scenario), config=scenario.physics,
                                   seed_sequence=stream(seeding.PHYSICS, candidate=candidate),
                                   placement=scenario.placement)
        except PileError as err:
            reseeds.append({"replacement": replacement, "reason": str(err)})
            continue
        return state, replacement, reseeds, time.perf_counter() - start
    raise PileError(
        f"{scenario.source}: scene {scene_index} has no valid pile from its seed or {RESEEDS} re-seeded ones "
        f"(last: {reseeds[-1]['reason']}); fewer or smaller instances, or a larger container, would fit"
    )


def build_scene(
    scenario: Scenario, assets: Mapping[int, ap.ObjectAsset], scene_index: int, options: GenerateOptions,
    *, candidate: int = 0,
) -> tuple[SceneRecord, dict[str, float]]:
    """Settle one pile and render its views (no file output).

    ``candidate`` c >= 1 builds the c-th candidate of the scene for a PRENCH mix: the same
    composition, its own pile and views (:mod:`binsim.generation.prench_mix`). Returns the
    record (its ``info`` is deterministic: it becomes the scene's marker file) and the
    wall-clock timings of physics and rendering, seconds.
    """
    timings: dict[str, float] = {}
    state, replacement, reseeds, timings["physics_s"] = settle_scene(scenario, assets, scene_index, candidate=candidate)
    stream = partial(seeding.scene_stream, scenario.seed, scene_index, replacement=replacement, candidate=candidate)
    sensor = get_sensor(scenario.sensor)
    view_rng = np.random.default_rng(stream(seeding.VIEWS))
    sensor_rng = np.random.default_rng(stream(seeding.SENSOR))
    width, height = scenario.camera.resolution
    start = time.perf_counter()
    views = []
    with open_renderer(options.renderer, assets, state, width=width, height=height) as renderer:
        for _ in range(scenario.images_per_scene):
            camera = sample_view(scenario.camera, rng=view_rng)
            lighting = sample_lighting(scenario.lighting, camera, np.zeros(3), rng=view_rng)
            frame = renderer.render(camera, lighting)
            if not frame.instance_ids.any():
                c = scenario.camera
                raise ConfigError(
                    f"{scenario.source}: the camera of scene {scene_index} sees no instance (camera.distance_m = "
                    f"{list(c.distance_m)}, elevation_deg = {list(c.elevation_deg)}, fx = {c.fx:g} px at "
                    f"{width} x {height}); bring the camera closer or widen its view of the container"
                )
            materials = [assets[inst.obj_id].visual.material for inst in state.instances]
            measured = simulate(sensor, frame.rgb, frame.depth_m, frame.instance_ids, K=camera.K, materials=materials,
                                rng=sensor_rng)
            views.append(ViewRecord(
                camera=camera, image=measured.image, depth_m=measured.depth_m, ideal_depth_m=frame.depth_m,
                instance_ids=frame.instance_ids, amodal_masks=frame.amodal_masks,
            ))
    timings["render_s"] = time.perf_counter() - start
    info = {
        "scene_index": scene_index,
        "instances": len(state.instances),
        "targets": sum(inst.target for inst in state.instances),
        "attempts": state.attempts,
        "settle_time_sim_s": state.settle_time_s,
    }
    if reseeds:  # the scene stands in for one whose pile failed: say so, and why
        info.update(replacement=replacement, reseeds=reseeds)
    return SceneRecord(scene_id=scene_index, state=state, views=views, info=info), timings


def prench_models(assets: Mapping[int, ap.ObjectAsset]) -> dict[int, ModelSamples]:
    """obj_id -> surface samples and discretised symmetries of each asset (as ``binsim prench`` reads them)."""
    out = {}
    for obj_id, asset in assets.items():
        symmetries = symmetry_transforms(
            asset.symmetries.discrete, [{"axis": c.axis, "offset": c.offset_m} for c in asset.symmetries.continuous]
        )
        out[obj_id] = model_samples(asset.visual.vertices_m, asset.visual.faces, asset.diameter_m, obj_id=obj_id,
                                    symmetries=symmetries)
    return out


def scene_prench(record: SceneRecord, models: Mapping[int, ModelSamples], *, overlap: str) -> dict[str, list]:
    """``prench.json`` content of a generated scene, measured on the ideal depth.

    ``models``: :func:`prench_models`; ``overlap``: "symmetric" or "plain" (``binsim.eval.prench``).
    """
    obj_ids = [inst.obj_id for inst in record.state.instances]
    targets = [inst.target for inst in record.state.instances]
    out = {}
    for im_id, view in enumerate(record.views):
        w2c = view.camera.world_to_cam
        poses = np.stack([w2c @ inst.pose_world for inst in record.state.instances])
        visible = np.stack([view.instance_ids == k + 1 for k in range(len(obj_ids))])
        px_all = view.amodal_masks.reshape(len(obj_ids), -1).sum(axis=1)
        visib_fract = np.where(px_all > 0, visible.reshape(len(obj_ids), -1).sum(axis=1) / np.maximum(px_all, 1), 0.0)
        out[str(im_id)] = annotate_image(
            obj_ids, poses, view.camera.K, visible, view.ideal_depth_m, visib_fract, models, target=targets,
            overlap=overlap,
        )
    return out
