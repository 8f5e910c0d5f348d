"""What makes a settled pile valid: inside the container, off the rim (not touching the walls'
top, not reaching over them), shallow contacts, at rest.

Pure measurements on MuJoCo state and on pose arrays; ``binsim.generation.physics.settle`` uses them to accept or
retry a drop, and ``benchmarks/bench_physics.py`` to audit accepted piles independently.
All thresholds live here.
"""

from __future__ import annotations

import mujoco
import numpy as np

from binsim.generation.scene import Container

#: Deepest allowed interpenetration between collision shapes, metres.
MAX_PENETRATION_M = 0.002
#: A body is at rest when, over ``REST_WINDOW_S`` of further simulation, its origin moves less
#: than ``REST_MAX_MOVE_M`` and it turns less than ``REST_MAX_TURN_RAD``.
REST_WINDOW_S = 1.0
REST_MAX_MOVE_M = 0.002
REST_MAX_TURN_RAD = np.deg2rad(2.0)
#: A contact with a wall whose point lies this close to the wall's top (or above) is on the rim, metres.
RIM_BAND_M = 0.002
#: Origins may lie this far beyond the inner wall faces (or below the floor) and still count as
#: inside, metres (a model origin need not lie inside the part: the corner of an L bracket).
INSIDE_MARGIN_M = 0.01


def body_poses(data: mujoco.MjData, n: int) -> np.ndarray:
    """(n, 4, 4) float64 model-to-world poses of bodies 1..n (the instances), metres."""
    poses = np.zeros((n, 4, 4))
    poses[:, :3, :3] = data.xmat[1 : n + 1].reshape(n, 3, 3)
    poses[:, :3, 3] = data.xpos[1 : n + 1]
    poses[:, 3, 3] = 1.0
    return poses


def escaped(poses_world: np.ndarray, container: Container) -> np.ndarray:
    """Indices of instances whose origin lies outside the container (or below its floor).

    Parameters
    ----------
    poses_world : (N, 4, 4) float64, metres
    """
    xyz = poses_world[:, :3, 3]
    lx, ly = (0.5 * s for s in container.inner_size_m)
    if container.mode == "bin":
        out = (np.abs(xyz[:, 0]) > lx + INSIDE_MARGIN_M) | (np.abs(xyz[:, 1]) > ly + INSIDE_MARGIN_M)
    else:  # the table: off the floor box
        out = (np.abs(xyz[:, 0]) > 3 * lx) | (np.abs(xyz[:, 1]) > 3 * ly)
    return np.flatnonzero(out | (xyz[:, 2] < -INSIDE_MARGIN_M))


def _contacts(data: mujoco.MjData) -> list:
    return [data.contact[i] for i in range(data.ncon)]


def penetration_m(model: mujoco.MjModel, data: mujoco.MjData) -> float:
    """Deepest interpenetration among active contacts (0 without overlap), metres.

    Only geoms that collide count (a disabled guard's leftover contacts do not).
    """
    live = model.geom_contype | model.geom_conaffinity
    depths = [-c.dist for c in _contacts(data) if live[c.geom[0]] and live[c.geom[1]]]
    return max([0.0, *depths])


def on_rim(model: mujoco.MjModel, data: mujoco.MjData, wall_geoms: np.ndarray, container: Container) -> np.ndarray:
    """Indices of instances (body k -> instance k - 1) on the rim: touching a wall at or above its
    top (a contact within ``RIM_BAND_M`` of it), or reaching over the walls (:func:`over_rim`),
    which an instance can do resting on its neighbours without touching a wall.

    Parameters
    ----------
    wall_geoms : (W,) int
        Geom ids of the container's side walls.
    container : Container
        Its ``wall_height_m`` (top faces above the floor) and ``inner_size_m``, metres.
    """
    walls = set(int(g) for g in wall_geoms)
    hits = set(over_rim(model, data, container).tolist())
    for contact in _contacts(data):
        g1, g2 = int(contact.geom[0]), int(contact.geom[1])
        if (g1 in walls) != (g2 in walls) and contact.pos[2] >= container.wall_height_m - RIM_BAND_M:
            hits.add(int(model.geom_bodyid[g2 if g1 in walls else g1]) - 1)
    return np.array(sorted(hits), dtype=int)


def over_rim(model: mujoco.MjModel, data: mujoco.MjData, container: Container) -> np.ndarray:
    """Indices of instances with a collision vertex beyond the inner wall faces (in x or y) by more
    than ``MAX_PENETRATION_M``: below the walls' top that is a wall penetration, above it the
    instance hangs over the rim.

    Only mesh geoms of the instance bodies (1, 2, ...) are measured: the convex pieces of
    :mod:`binsim.generation.physics.model`.
    """
    half = 0.5 * np.asarray(container.inner_size_m, dtype=np.float64)
    hits = set()
    for g in np.flatnonzero((model.geom_bodyid > 0) & (model.geom_type == mujoco.mjtGeom.mjGEOM_MESH)):
        mesh = model.geom_dataid[g]
        start, count = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
        vertices = model.mesh_vert[start:start + count] @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g]
        if np.any(np.abs(vertices[:, :2]) > half + MAX_PENETRATION_M):
            hits.add(int(model.geom_bodyid[g]) - 1)
    return np.array(sorted(hits), dtype=int)


def motion(before: np.ndarray, after: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """How far each instance moved between two pose sets.

    Parameters
    ----------
    before, after : (N, 4, 4) float64, metres

    Returns
    -------
    move_m : (N,) float64
        Displacement of each origin, metres.
    turn_rad : (N,) float64
        Angle of each relative rotation, radians.
    """
    move = np.linalg.norm(after[:, :3, 3] - before[:, :3, 3], axis=1)
    relative = np.einsum("nji,njk->nik", before[:, :3, :3], after[:, :3, :3])
    cos = np.clip((np.trace(relative, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0)
    return move, np.arccos(cos)


def still(before: np.ndarray, after: np.ndarray) -> bool:
    """True when no instance moved more than ``REST_MAX_MOVE_M`` or turned more than ``REST_MAX_TURN_RAD``."""
    move, turn = motion(before, after)
    return bool(move.max() <= REST_MAX_MOVE_M and turn.max() <= REST_MAX_TURN_RAD)
