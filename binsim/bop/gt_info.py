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


def render_large(renderer: RaycastDepthRenderer, pose_m: np.ndarray, K: np.ndarray, width: int, height: int):
    """One object rendered as calc_gt_info renders it, cropped to its silhouette's pixel window.

    Returns
    -------
    u0, v0 : int
        Top-left pixel of the crop in test-image coordinates (negative left of / above the image).
    (h, w) float32
        Depth (metres, 0 = no object) of the crop, inside the (RENDER_SCALE * height,
        RENDER_SCALE * width) image whose middle third is the test image.
    """
    K_large = np.array(K, dtype=np.float64)
    K_large[0, 2] += width
    K_large[1, 2] += height
    u0, v0, crop = renderer.depth_window(pose_m, K_large, RENDER_SCALE * width, RENDER_SCALE * height)
    return u0 - width, v0 - height, crop


def gt_info_entry(render, dist_test_m: np.ndarray, K: np.ndarray, *, delta_m: float = VSD_DELTA_M) -> dict[str, Any]:
    """One BOP ``scene_gt_info.json`` entry.

    Parameters
    ----------
    render : (u0, v0, (h, w) float32)
        The object alone at its GT pose, from :func:`render_large`: crop origin in test-image
        pixels and depth in metres (0 = no object).
    dist_test_m : (H, W) float64
        Distance image of the test depth as written (:func:`binsim.eval.geometry.depth_to_distance`), metres.
    K : (3, 3) float64
        Intrinsics of the test image.
    delta_m : float
        Visibility tolerance, metres (bop_toolkit: 15 mm).
    """
    u0, v0, crop = render
    height, width = dist_test_m.shape
    silhouette = crop > 0
    # the crop's part inside the test image, in test-image coordinates [x0, x1) x [y0, y1);
    # the depth test runs there only (distances do not depend on the window, K is shifted)
    x0, y0 = max(u0, 0), max(v0, 0)
    x1, y1 = min(u0 + crop.shape[1], width), min(v0 + crop.shape[0], height)
    x1, y1 = max(x1, x0), max(y1, y0)
    K_window = np.array(K, dtype=np.float64)
    K_window[0, 2] -= x0
    K_window[1, 2] -= y0
    dist_gt = depth_to_distance(crop[y0 - v0 : y1 - v0, x0 - u0 : x1 - u0], K_window)
    dist_test = dist_test_m[y0:y1, x0:x1]
    visib = visible_mask(dist_test, dist_gt, delta_m, "bop19")
    px_all = int(np.count_nonzero(silhouette))
    px_visib = int(np.count_nonzero(visib))
    bbox_obj, bbox_visib = list(EMPTY_BBOX), list(EMPTY_BBOX)
    if px_visib > 0:
        ys, xs = np.nonzero(silhouette)
        bbox_obj = bop_bbox(xs + u0, ys + v0)
        ys, xs = np.nonzero(visib)
        bbox_visib = bop_bbox(xs + x0, ys + y0)
    return {
        "bbox_obj": bbox_obj,
        "bbox_visib": bbox_visib,
        "px_count_all": px_all,
        "px_count_valid": int(np.count_nonzero(dist_test[dist_gt > 0] > 0)),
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
