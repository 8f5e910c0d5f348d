"""``scene_gt_info.json`` entries computed as bop_toolkit's ``scripts/calc_gt_info.py`` does.

Facts (bop_toolkit ``scripts/calc_gt_info.py``, ``visibility.py``, ``misc.calc_2d_bbox``):

- each GT object is rendered alone into an image three times the test image's width and
  height, with the test image in the middle (principal point shifted by one width and one
  height), so that the part cut off by the image border is counted too;
- a pixel of the object is visible where ``d_model - d_test <= delta`` (distances, delta 15 mm)
  or where the test depth (the depth file as written, with its noise and holes) is missing
  ("bop19" mode);
- ``px_count_all`` counts the whole (large) silhouette, ``px_count_valid`` the in-image
  silhouette pixels with a depth measurement, ``px_count_visib`` the visible pixels;
  ``visib_fract = px_count_visib / px_count_all`` (0 when the silhouette is empty);
- ``bbox_obj`` spans the large silhouette in test-image coordinates (it may start at negative
  x, y), ``bbox_visib`` the visible pixels, each ``[x_min, y_min, x_max - x_min, y_max - y_min]``
  (no +1), and both are ``[-1, -1, -1, -1]`` when no pixel is visible.

binsim also records its exact visibility from the renderer's instance-id buffer beside the BOP
fields, under names of its own (:data:`ID_BUFFER_FIELDS`); BOP's tools ignore them.

Pixel convention: the silhouettes come from :class:`binsim.eval.raycast.RaycastDepthRenderer`
(rays through pixel centres at integer image coordinates); bop_toolkit's OpenGL renderer sits
half a pixel away, so counts differ by about one pixel along the silhouette.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from binsim.bop.reader import ID_BUFFER_VISIB_FRACT
from binsim.eval.geometry import depth_to_distance
from binsim.eval.params import VSD_DELTA_M
from binsim.eval.pose_error import visible_mask
from binsim.eval.raycast import RaycastDepthRenderer

#: calc_gt_info renders into an image this many times the test image's width and height.
RENDER_SCALE = 3
#: bop_toolkit's bounding box of an object with no visible pixel.
EMPTY_BBOX = (-1, -1, -1, -1)
#: binsim's own visibility fields in each entry (exact, from the instance-id buffer):
#: visible pixels of the instance (= its ``mask_visib`` pixels) and their ratio to its
#: in-image amodal mask (``mask/``) pixels.
ID_BUFFER_FIELDS = ("px_count_visib_ids", ID_BUFFER_VISIB_FRACT)


def bop_bbox(xs: np.ndarray, ys: np.ndarray) -> list[int]:
    """bop_toolkit's ``calc_2d_bbox`` (no clipping): ``[x_min, y_min, x_max - x_min, y_max - y_min]``."""
    return [int(xs.min()), int(ys.min()), int(xs.max() - xs.min()), int(ys.max() - ys.min())]


def render_large(renderer: RaycastDepthRenderer, pose_m: np.ndarray, K: np.ndarray, width: int, height: int) -> np.ndarray:
    """(RENDER_SCALE * height, RENDER_SCALE * width) float32 depth (metres) of one object,
    the test image occupying rows ``height .. 2 height`` and columns ``width .. 2 width``."""
    K_large = np.array(K, dtype=np.float64)
    K_large[0, 2] += width
    K_large[1, 2] += height
    return renderer.depth(pose_m, K_large, RENDER_SCALE * width, RENDER_SCALE * height)


def gt_info_entry(depth_large_m: np.ndarray, dist_test_m: np.ndarray, K: np.ndarray, *, delta_m: float = VSD_DELTA_M) -> dict[str, Any]:
    """One BOP ``scene_gt_info.json`` entry.

    Parameters
    ----------
    depth_large_m : (3 H, 3 W) float
        The object alone at its GT pose, from :func:`render_large`, metres, 0 = no object.
    dist_test_m : (H, W) float64
        Distance image of the test depth as written (:func:`binsim.eval.geometry.depth_to_distance`), metres.
    K : (3, 3) float64
        Intrinsics of the test image.
    delta_m : float
        Visibility tolerance, metres (bop_toolkit: 15 mm).
    """
    height, width = dist_test_m.shape
    depth_gt = depth_large_m[height : 2 * height, width : 2 * width]
    dist_gt = depth_to_distance(depth_gt, K)
    visib = visible_mask(dist_test_m, dist_gt, delta_m, "bop19")
    px_all = int(np.count_nonzero(depth_large_m > 0))
    px_visib = int(np.count_nonzero(visib))
    bbox_obj, bbox_visib = list(EMPTY_BBOX), list(EMPTY_BBOX)
    if px_visib > 0:
        ys, xs = np.nonzero(depth_large_m > 0)
        bbox_obj = bop_bbox(xs - width, ys - height)
        ys, xs = np.nonzero(visib)
        bbox_visib = bop_bbox(xs, ys)
    return {
        "bbox_obj": bbox_obj,
        "bbox_visib": bbox_visib,
        "px_count_all": px_all,
        "px_count_valid": int(np.count_nonzero(dist_test_m[dist_gt > 0] > 0)),
        "px_count_visib": px_visib,
        "visib_fract": px_visib / px_all if px_all > 0 else 0.0,
    }


def id_buffer_fields(amodal: np.ndarray, visible: np.ndarray) -> dict[str, Any]:
    """binsim's exact visibility of one instance (:data:`ID_BUFFER_FIELDS`).

    Parameters
    ----------
    amodal, visible : (H, W) bool
        The instance's in-image amodal mask and its pixels in the instance-id buffer.
    """
    px_amodal, px_visible = int(amodal.sum()), int(visible.sum())
    return dict(zip(ID_BUFFER_FIELDS, (px_visible, px_visible / px_amodal if px_amodal else 0.0)))


def image_gt_info(
    renderers: Sequence[RaycastDepthRenderer], poses_m: np.ndarray, K: np.ndarray, depth_test_m: np.ndarray,
    *, delta_m: float = VSD_DELTA_M,
) -> list[dict[str, Any]]:
    """BOP entries of every GT instance of one image.

    Parameters
    ----------
    renderers : (N,) RaycastDepthRenderer
        The model of each GT instance (the mesh written to ``models/``).
    poses_m : (N, 4, 4) float64
        Model-to-camera GT poses, metres.
    K : (3, 3) float64
    depth_test_m : (H, W) float
        The test depth as read back from the written depth file, metres, 0 = missing.
    """
    height, width = np.shape(depth_test_m)
    dist_test = depth_to_distance(depth_test_m, K)
    return [
        gt_info_entry(render_large(renderer, pose, K, width, height), dist_test, K, delta_m=delta_m)
        for renderer, pose in zip(renderers, poses_m, strict=True)
    ]
