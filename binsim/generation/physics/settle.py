"""Drop instances into a container with MuJoCo and let them come to rest.

The pile's model (container, guard walls, one free body per instance) comes from
:mod:`binsim.generation.physics.model`. Instances are released in batches, each instance with a
uniformly random orientation into the lowest of a few random spots just above the pile (over
the whole floor, or over a heap's drop zone; a standing table releases everything at once in
stable poses: :mod:`binsim.generation.physics.release_plan`); the next batch follows once the
pile has calmed down. While batches fall, invisible guard walls extend the side walls upwards so that nothing
bounces out. The simulated time allowed grows with the number of batches. Once every body is
slow, the guards are removed; instances then on the rim or outside are dropped in again, and the
pile must pass a real rest check: over ``pile_checks.REST_WINDOW_S`` of further simulation no
instance may move or turn more than the thresholds of
:mod:`binsim.generation.physics.pile_checks`. See ``docs/physics.md``. A pile is rejected (and
the caller retries from a derived seed) on NaN state, an instance outside the container or on
its rim, penetration deeper than ``pile_checks.MAX_PENETRATION_M``, or no rest within the
allowed time.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Mapping, Sequence

import mujoco
import numpy as np

from assets_procedural import ObjectAsset
from binsim.generation.physics import pile_checks
from binsim.generation.physics.model import (
    GUARD_DIAMETERS, PhysicsModel, PileError, build_physics_model, set_guards, set_pose,
)
from binsim.generation.physics.release_plan import (
    ReleaseError, ReleasePlan, make_release_plan, make_standing_plan, place,
)
from binsim.generation.physics.stable_poses import stable_poses
from binsim.generation.scenario import PhysicsConfig, PlacementConfig
from binsim.generation.scene import Container, InstanceState, SceneState

#: Simulated time between settle checks.
CHECK_INTERVAL_S = 0.05
#: The next batch is released when every released body is slower than this (m/s) ...
RELEASE_SPEED_MPS = 0.3
#: ... or this long (simulated s) after the previous release.
RELEASE_AFTER_S = 0.5
#: Times the instances that came to rest on the rim or outside are dropped in again (the way a
#: person tidies a tote) before the attempt fails.
REDROPS = 5
#: ... into spots within this fraction of the floor about its centre (away from the walls).
REDROP_REACH = 0.5
#: Rest checks allowed after the pile first calms down (each one ``pile_checks.REST_WINDOW_S``).
REST_CHECKS = 4


@dataclass(frozen=True)
class DropResult:
    """Outcome of one drop attempt.

    Attributes
    ----------
    poses_world : (N, 4, 4) float64, model-to-world, metres
    settled : bool
    simulated_s : float
    wall_s : float
    failure : str
        Empty when the pile is valid, otherwise why it was rejected.
    """

    poses_world: np.ndarray
    settled: bool
    simulated_s: float
    wall_s: float
    failure: str


def simulated_time_cap_s(plan: ReleasePlan, config: PhysicsConfig) -> float:
    """Simulated seconds one drop may take: a release interval per batch, the settle allowance
    ``config.max_time_s`` after the last one, and the rest checks."""
    rest = REST_CHECKS * pile_checks.REST_WINDOW_S
    return (plan.batches - 1 + REDROPS) * RELEASE_AFTER_S + config.max_time_s + rest


def _parking_pose(index: int) -> np.ndarray:
    """Far above and apart from everything: where unreleased instances wait."""
    pose = np.eye(4)
    pose[:3, 3] = [10.0 + 2.0 * index, 0.0, 50.0]
    return pose


def _invalid(physics: PhysicsModel, data: mujoco.MjData, container: Container) -> str:
    """Why the pile in ``data`` (after ``mj_forward``) is invalid, or ``""``."""
    if not np.all(np.isfinite(data.qpos)) or not np.all(np.isfinite(data.qvel)):
        return "the simulation diverged (NaN state)"
    n = len(physics.radii_m)
    out = pile_checks.escaped(pile_checks.body_poses(data, n), container)
    if len(out):
        return f"instances {out.tolist()} left the container"
    rim = pile_checks.on_rim(physics.model, data, physics.wall_geoms, container)
    if container.mode == "bin" and len(rim):
        return f"instances {rim.tolist()} rest on the rim of the container"
    depth = pile_checks.penetration_m(physics.model, data)
    if depth > pile_checks.MAX_PENETRATION_M:
        return f"penetration of {depth * 1000:.1f} mm exceeds {pile_checks.MAX_PENETRATION_M * 1000:.1f} mm"
    return ""


def _drop_in(
    physics: PhysicsModel,
    data: mujoco.MjData,
    plan: ReleasePlan,
    members: np.ndarray,
    released: np.ndarray,
    container: Container,
    *,
    ceiling_m: float = np.inf,
    reach: float,
) -> bool:
    """Place ``members`` over the ``released`` instances (:func:`binsim.generation.physics.release_plan.place`) and
    mark them released; False (nothing moved) when a start would reach above ``ceiling_m``."""
    mujoco.mj_forward(physics.model, data)
    radii = physics.radii_m
    pile = data.xpos[1 : len(radii) + 1][released]
    starts = place(plan, members, radii, container, pile, radii[released], reach=reach)
    if float((starts[:, 2, 3] + radii[members]).max()) > ceiling_m:
        return False
    for i, pose in zip(members, starts):
        set_pose(data, i, pose)
    released[members] = True
    return True


def _step(model: mujoco.MjModel, data: mujoco.MjData, steps: int) -> str:
    """Advance ``steps`` timesteps; returns why MuJoCo gave up, or ``""``."""
    try:
        mujoco.mj_step(model, data, nstep=steps)
    except mujoco.FatalError as err:
        return f"MuJoCo stopped: {str(err).splitlines()[0]}"
    return ""


def _calm(data: mujoco.MjData, n: int, config: PhysicsConfig) -> bool:
    qvel = data.qvel.reshape(n, 6)
    return bool(
        np.linalg.norm(qvel[:, :3], axis=1).max() < config.settle_linear_mps
        and np.linalg.norm(qvel[:, 3:], axis=1).max() < config.settle_angular_radps
    )


def drop_once(
    physics: PhysicsModel,
    plan: ReleasePlan,
    container: Container,
    *,
    config: PhysicsConfig,
) -> DropResult:
    """Simulate one drop of ``plan`` (:mod:`binsim.generation.physics.release_plan`) until at rest or the cap.

    Batch k is released into the lowest spots over the pile once the released instances move
    slower than ``RELEASE_SPEED_MPS`` or ``RELEASE_AFTER_S`` has passed; unreleased instances
    wait, frozen, far from the scene. When every body has stayed slow for
    ``config.settle_window_s``, the guards go and rest checks run until one passes.
    """
    start = time.perf_counter()
    model, radii = physics.model, physics.radii_m
    n = len(radii)
    data = mujoco.MjData(model)
    set_guards(physics, True)
    ceiling_m = np.inf
    if container.mode == "bin":
        ceiling_m = container.wall_height_m + GUARD_DIAMETERS * 2.0 * float(radii.max())
    for i in range(n):
        set_pose(data, i, _parking_pose(i))
    steps_per_check = max(1, int(round(CHECK_INTERVAL_S / model.opt.timestep)))
    calm_needed = int(np.ceil(config.settle_window_s / (steps_per_check * model.opt.timestep)))
    rest_steps = max(1, int(round(pile_checks.REST_WINDOW_S / model.opt.timestep)))
    cap = simulated_time_cap_s(plan, config)
    calm, next_batch, released_at, rest_checks, redrops = 0, 0, -np.inf, 0, 0
    released = np.zeros(n, dtype=bool)
    failure = ""
    while True:
        if data.time >= cap:
            failure = f"the pile did not come to rest within {cap:.1f} s of simulated time"
            break
        speed = np.linalg.norm(data.qvel.reshape(n, 6)[:, :3], axis=1)
        if next_batch < plan.batches and (
            not released.any() or speed[released].max() < RELEASE_SPEED_MPS or data.time - released_at > RELEASE_AFTER_S
        ):
            members = np.flatnonzero(plan.batch == next_batch)
            if not _drop_in(physics, data, plan, members, released, container, ceiling_m=ceiling_m, reach=plan.zone):
                failure = "the pile rises too far above the rim: the container is too full for these instances"
                break
            next_batch, released_at = next_batch + 1, data.time
        for i in np.flatnonzero(~released):
            set_pose(data, i, _parking_pose(i))
        failure = _step(model, data, steps_per_check)
        if failure:
            break
        if not np.all(np.isfinite(data.qvel)):
            failure = "the simulation diverged (NaN state)"
            break
        calm = calm + 1 if (released.all() and _calm(data, n, config)) else 0
        if calm < calm_needed:
            continue
        # At rest by speed: the guards go; strays on the rim or outside are dropped in again.
        set_guards(physics, False)
        mujoco.mj_forward(model, data)
        stray = np.union1d(pile_checks.escaped(pile_checks.body_poses(data, n), container),
                           pile_checks.on_rim(model, data, physics.wall_geoms, container))
        if container.mode == "bin" and len(stray) and redrops < REDROPS:
            released[stray] = False
            _drop_in(physics, data, plan, stray, released, container, reach=min(REDROP_REACH, plan.zone))
            set_guards(physics, True)
            redrops, calm = redrops + 1, 0
            continue
        before = pile_checks.body_poses(data, n)
        qpos = data.qpos.copy()
        failure = _step(model, data, rest_steps)
        if failure:
            break
        mujoco.mj_forward(model, data)
        rest_checks += 1
        if pile_checks.still(before, pile_checks.body_poses(data, n)):
            data.qpos[:] = qpos
            data.qvel[:] = 0.0
            mujoco.mj_forward(model, data)
            failure = _invalid(physics, data, container)
            break
        if rest_checks >= REST_CHECKS:
            failure = _invalid(physics, data, container) or f"the pile was still moving after {rest_checks} rest checks"
            break
        calm = 0
    mujoco.mj_forward(model, data)
    return DropResult(pile_checks.body_poses(data, n), not failure, float(data.time), time.perf_counter() - start,
                      failure)


def settle_pile(
    assets: Mapping[int, ObjectAsset],
    obj_ids: Sequence[int],
    targets: Sequence[bool],
    container: Container,
    *,
    config: PhysicsConfig,
    seed_sequence: np.random.SeedSequence,
    placement: PlacementConfig = PlacementConfig(),
) -> tuple[SceneState, float]:
    """Drop and settle; retry from derived seeds until the pile is valid.

    ``placement`` chooses the release by its ``release``, ``drop_zone_fraction``, ``table_pose``,
    ``yaw_spread_deg`` and ``upright_fraction`` (:mod:`binsim.generation.physics.release_plan`;
    the default is the spread release); its container fields are not read (``container`` is).
    A standing table whose footprints do not fit counts as a failed attempt (the next one
    draws again).

    Returns
    -------
    scene : SceneState
    wall_s : float
        Wall-clock seconds spent in physics (all attempts).
    """
    if not obj_ids:
        raise PileError("a scene needs at least one instance")
    physics = build_physics_model(assets, obj_ids, container, config=config)
    standing = container.mode == "table" and placement.table_pose == "standing"
    stable = {o: stable_poses(assets[o].collision_pieces) for o in sorted(set(obj_ids))} if standing else {}
    zone = placement.drop_zone_fraction if placement.release == "heap" else 1.0
    failures, wall = [], 0.0
    for attempt, child in enumerate(seed_sequence.spawn(config.max_attempts), start=1):
        rng = np.random.default_rng(child)
        try:
            if standing:
                plan = make_standing_plan(
                    [assets[o].collision_pieces for o in obj_ids], [stable[o] for o in obj_ids], container,
                    yaw_spread_rad=np.deg2rad(placement.yaw_spread_deg),
                    upright_fraction=placement.upright_fraction, rng=rng,
                )
            else:
                plan = make_release_plan(physics.radii_m, container, zone=zone, rng=rng)
        except ReleaseError as err:
            if not standing:
                raise PileError(str(err)) from None
            failures.append(f"attempt {attempt}: {err}")
            continue
        result = drop_once(physics, plan, container, config=config)
        wall += result.wall_s
        if not result.failure:
            instances = tuple(
                InstanceState(obj_id=o, pose_world=p, target=t)
                for o, p, t in zip(obj_ids, result.poses_world, targets)
            )
            return SceneState(instances, container, result.simulated_s, attempt), wall
        failures.append(f"attempt {attempt}: {result.failure}")
    raise PileError("no valid pile after {} attempts: {}".format(config.max_attempts, "; ".join(failures)))
