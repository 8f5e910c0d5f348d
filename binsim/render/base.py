"""What every renderer takes and returns.

A renderer is built once per scene (the meshes, textures and lights of a settled pile) and
renders any number of views of it. Units: metres; depth is planar z in the camera frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Protocol

import numpy as np

from assets_procedural import ObjectAsset
from assets_procedural.asset import readonly
from binsim.camera import Camera
from binsim.lighting import Light, Lighting  # noqa: F401  (the lights every renderer takes)
from binsim.scene import SceneState


@dataclass(frozen=True, eq=False)
class Frame:
    """An ideal (noise-free) rendering of one view.

    Attributes
    ----------
    rgb : (H, W, 3) uint8
    depth_m : (H, W) float32
        Planar depth (camera z), metres; 0 where nothing is hit.
    instance_ids : (H, W) int32
        0 = background or container, k = instance k (1-based, scene order).
    amodal_masks : (N, H, W) bool
        Full silhouette of each instance as if nothing occluded it.
    """

    rgb: np.ndarray
    depth_m: np.ndarray
    instance_ids: np.ndarray
    amodal_masks: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "rgb", readonly(self.rgb, np.uint8))
        object.__setattr__(self, "depth_m", readonly(self.depth_m, np.float32))
        object.__setattr__(self, "instance_ids", readonly(self.instance_ids, np.int32))
        object.__setattr__(self, "amodal_masks", readonly(self.amodal_masks, bool))
        h, w = self.depth_m.shape
        if self.rgb.shape != (h, w, 3) or self.instance_ids.shape != (h, w) or self.amodal_masks.shape[1:] != (h, w):
            raise ValueError("Frame buffers disagree in size")


class Renderer(Protocol):
    """A rendering backend bound to one scene; close() releases its GL resources."""

    def render(self, camera: Camera, lighting: Lighting) -> Frame:
        """Render one view."""

    def close(self) -> None:
        """Release resources; idempotent."""


#: Corners whose smooth normal deviates more than this from their face's normal use the face
#: normal instead, so that sharp edges (box corners, hex flats) stay sharp in shading.
SHARP_EDGE_DEG = 30.0


def split_seams(asset: ObjectAsset) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Vertices split along UV seams and sharp edges, for renderers that need per-vertex data.

    Returns
    -------
    vertices_m : (V', 3) float64
    normals : (V', 3) float64, unit shading normals (smooth, or the face's at sharp edges)
    uv : (V', 2) float32, texture coordinates (v up)
    faces : (F, 3) int64
    """
    import trimesh

    visual = asset.visual
    welded = trimesh.Trimesh(visual.vertices_m, visual.faces, process=False)
    smooth = np.asarray(welded.vertex_normals)[visual.faces]  # (F, 3, 3)
    flat = np.repeat(np.asarray(welded.face_normals)[:, None, :], 3, axis=1)
    sharp = np.einsum("fcd,fcd->fc", smooth, flat) < np.cos(np.radians(SHARP_EDGE_DEG))
    normals = np.where(sharp[..., None], flat, smooth).reshape(-1, 3)
    keys = np.concatenate(
        [visual.faces.reshape(-1, 1).astype(np.float64), visual.uv_corners.reshape(-1, 2), normals], axis=1
    )
    unique, inverse = np.unique(keys, axis=0, return_inverse=True)
    source = unique[:, 0].astype(np.int64)
    return (
        visual.vertices_m[source],
        unique[:, 3:6],
        unique[:, 1:3].astype(np.float32),
        inverse.reshape(-1, 3).astype(np.int64),
    )


def instance_groups(
    assets: Mapping[int, ObjectAsset], scene: SceneState, camera: Camera
) -> list[list[int]]:
    """Partition instances (0-based) into groups whose image bounding boxes do not overlap.

    Instances of one group can be drawn in one segmentation pass and still give exact
    amodal masks, since none of them can cover another.
    """
    boxes = []
    for inst in scene.instances:
        verts = assets[inst.obj_id].visual.vertices_m
        cam = (camera.world_to_cam @ inst.pose_world)
        pts = verts @ cam[:3, :3].T + cam[:3, 3]
        front = pts[:, 2] > 1e-6
        if not front.any():
            boxes.append(None)
            continue
        uv = camera.project(pts[front])
        boxes.append((uv.min(axis=0) - 2.0, uv.max(axis=0) + 2.0))
    groups: list[list[int]] = []
    group_boxes: list[list[tuple[np.ndarray, np.ndarray]]] = []
    for index, box in enumerate(boxes):
        if box is None:
            continue
        for members, member_boxes in zip(groups, group_boxes):
            if all(np.any(box[1] < other[0]) or np.any(other[1] < box[0]) for other in member_boxes):
                members.append(index)
                member_boxes.append(box)
                break
        else:
            groups.append([index])
            group_boxes.append([box])
    return groups
