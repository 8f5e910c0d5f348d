"""An independent audit of a settled pile: restart the simulation from its poses and measure.

``binsim.generation.physics.settle`` accepts a pile only when its own checks pass; this module checks the result
the way a user would: a fresh model, the accepted poses with zero velocity, no guard walls,
then the measures of :mod:`binsim.generation.physics.pile_checks` and how far every instance moves in one more
rest window. Used by ``benchmarks/bench_physics.py`` and the physics tests.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import mujoco
import numpy as np

from assets_procedural import ObjectAsset
from binsim.generation.physics import pile_checks
from binsim.generation.scenario import PhysicsConfig
from binsim.generation.physics.model import build_physics_model, set_guards, set_pose
from binsim.generation.scene import SceneState


@dataclass(frozen=True)
class PileAudit:
    """What an accepted pile looks like from outside.

    Attributes
    ----------
    escaped : int
        Instances outside the container.
    on_rim : int
        Instances touching a wall at its top or reaching over the walls
        (:func:`binsim.generation.physics.pile_checks.on_rim`).
    moving : int
        Instances that move more than ``pile_checks.REST_MAX_MOVE_M`` or turn more than
        ``pile_checks.REST_MAX_TURN_RAD`` over ``pile_checks.REST_WINDOW_S`` of simulation.
    penetration_m : float
        Deepest interpenetration of collision shapes at the accepted poses, metres.
    max_move_m, max_turn_rad : float
        Largest displacement and rotation over the rest window, metres and radians.
    """

    escaped: int
    on_rim: int
    moving: int
    penetration_m: float
    max_move_m: float
    max_turn_rad: float


def audit_pile(assets: Mapping[int, ObjectAsset], scene: SceneState, *, config: PhysicsConfig) -> PileAudit:
    """Measure ``scene`` in a fresh simulation (see the module docstring)."""
    obj_ids = [inst.obj_id for inst in scene.instances]
    poses = np.stack([inst.pose_world for inst in scene.instances])
    physics = build_physics_model(assets, obj_ids, scene.container, config=config)
    set_guards(physics, False)
    model, data = physics.model, mujoco.MjData(physics.model)
    for i, pose in enumerate(poses):
        set_pose(data, i, pose)
    mujoco.mj_forward(model, data)
    n = len(poses)
    start = pile_checks.body_poses(data, n)
    rim = pile_checks.on_rim(model, data, physics.wall_geoms, scene.container)
    depth = pile_checks.penetration_m(model, data)
    mujoco.mj_step(model, data, nstep=max(1, int(round(pile_checks.REST_WINDOW_S / model.opt.timestep))))
    mujoco.mj_forward(model, data)
    end = pile_checks.body_poses(data, n)
    move, turn = pile_checks.motion(start, end)
    moving = (move > pile_checks.REST_MAX_MOVE_M) | (turn > pile_checks.REST_MAX_TURN_RAD)
    return PileAudit(
        escaped=len(pile_checks.escaped(end, scene.container)),
        on_rim=len(rim) if scene.container.mode == "bin" else 0,
        moving=int(moving.sum()),
        penetration_m=depth,
        max_move_m=float(move.max()),
        max_turn_rad=float(turn.max()),
    )
