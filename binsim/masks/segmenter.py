"""A class-agnostic instance segmenter without learned weights: depth, normals and colour.

From one RGB-D frame (depth in metres, K):

1. the depth is smoothed (Gaussian of ``smoothing_px``, over valid pixels only) and lifted to
   camera-frame points; normals come from the point map's image gradients, turned to face the
   camera;
2. support planes (the bin floor, its walls, the table) are sought by RANSAC, one plane per
   round for ``plane_rounds`` rounds among the pixels not yet removed or refused: a plane's inliers lie within ``plane_tol_m`` of it with normals
   within ``plane_normal_deg`` of its normal, in patches of ``min_area_px`` or more (grown by
   the blurred rim of on-plane pixels); the plane is a support when at most
   ``max_behind_fraction`` of the off-plane pixels around its patches lie behind it (farther
   from the camera by more than ``plane_tol_m``): things stand on a support or rise from it
   (walls), while around an object's face lies the floor below it. Supports are removed
   (:func:`binsim.masks.planes.support_planes`);
3. a link between a pixel and its neighbour ``edge_stride_px`` to the right or below is an edge
   when the measured depth steps by more than ``max(depth_step_m, depth_step_rel * z)`` plus
   what the surface's slope explains (the lesser slope of the two sides, taken from the normals
   one stride beyond each end, so a steep face is not cut while an occluding boundary is); or the surface
   folds concavely (a valley between objects: ``(n_p - n_q) . (X_p - X_q) < 0``) by more than
   ``concave_deg``; or the depth steps by more than half the threshold while the colour (or
   gray) value changes by more than ``colour_step`` (0-255 units) — colour only confirms a weak
   depth edge, so printed labels do not cut objects apart; convex folds (the edges of a box)
   never cut;
4. the pixels with depth, off the supports and off the edges, form 4-connected regions; edge
   pixels join a neighbouring region whose surface, carried on linearly, meets their depth
   within the step threshold, one pixel per step for :func:`reach_px` steps (a watershed on
   depth); pixels without depth within that reach join the nearest region; each region's holes
   of unlabelled pixels under ``min_area_px`` are filled; regions under ``min_area_px`` or
   narrower than ``min_width_px`` (no inscribed disk of that diameter: a sliver of wall) are
   dropped, and so are frames, regions that enclose more than they cover (a bin's rim).

Each region is one predicted instance (class-agnostic, obj_id None), scored by its area over
the largest region's area (small fragments rank last).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from scipy import ndimage

from binsim.io.config_reader import KeyReader, read_settings, setting
from binsim.masks.planes import support_planes
from binsim.masks.predicted import PredictedMasks

#: Largest surface slope (tan of 80 deg) whose depth steps a link allows.
MAX_TILT = math.tan(math.radians(80.0))


@dataclass(frozen=True)
class SegmenterSettings:
    """Thresholds of the segmenter (module docstring), with units."""

    smoothing_px: float = setting(1.5, low=0.0, high=10.0, unit="px")
    depth_step_m: float = setting(0.004, low=0.0005, high=0.2, unit="m")
    depth_step_rel: float = setting(0.006, low=0.0, high=0.2)
    concave_deg: float = setting(25.0, low=1.0, high=90.0, unit="deg")
    colour_step: float = setting(40.0, low=1.0, high=255.0, unit="0-255")
    edge_stride_px: int = setting(2, low=1, high=10, unit="px", integer=True)
    min_area_px: int = setting(150, low=1, high=10**7, unit="px", integer=True)
    min_width_px: float = setting(10.0, low=0.0, high=1000.0, unit="px")
    plane_tol_m: float = setting(0.004, low=0.0005, high=0.1, unit="m")
    plane_normal_deg: float = setting(25.0, low=1.0, high=90.0, unit="deg")
    max_behind_fraction: float = setting(0.5, low=0.0, high=1.0)
    plane_rounds: int = setting(16, low=0, high=30, integer=True)

    def as_dict(self) -> dict[str, float]:
        """Field name -> value (what a mask folder records)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


def settings_from_mapping(data, source: str) -> SegmenterSettings:
    """:class:`SegmenterSettings` from a parsed YAML mapping; bad keys or values raise
    :class:`binsim.io.config_reader.ConfigError` naming ``source`` and the key."""
    reader = KeyReader(data, source, "", tuple(f.name for f in fields(SegmenterSettings)))
    return SegmenterSettings(**read_settings(reader, SegmenterSettings))


def segment(image: np.ndarray, depth_m: np.ndarray, K: np.ndarray, settings: SegmenterSettings = SegmenterSettings(),
            *, rng: np.random.Generator) -> PredictedMasks:
    """Class-agnostic instance masks of one frame.

    Parameters
    ----------
    image : (H, W, 3) uint8 rgb or (H, W) uint8 gray
    depth_m : (H, W) float, metres, 0 = missing
    K : (3, 3) float64
    settings : SegmenterSettings
    rng : numpy.random.Generator
        Draws the RANSAC hypotheses.

    Returns
    -------
    PredictedMasks with obj_id None, scores = area / largest area.
    """
    depth = np.asarray(depth_m, dtype=np.float64)
    if depth.ndim != 2 or np.asarray(image).shape[:2] != depth.shape:
        raise ValueError(f"`image` {np.asarray(image).shape} and `depth_m` {depth.shape} must be images of one size")
    valid = depth > 0
    smooth = _smoothed_depth(depth, valid, settings.smoothing_px)
    points = lift(smooth, K)
    normals = point_normals(points)
    foreground = valid & ~support_planes(
        lift(depth, K), normals, valid, tol_m=settings.plane_tol_m, normal_deg=settings.plane_normal_deg,
        max_behind_fraction=settings.max_behind_fraction, rounds=settings.plane_rounds,
        min_area_px=settings.min_area_px, reach_px=reach_px(settings), rng=rng)
    edges = edge_pixels(depth, points, normals, _intensity(image), (K[0, 0], K[1, 1]), settings) | ~foreground
    regions, _ = ndimage.label(~edges)
    regions = _grown(regions, foreground, depth, settings)
    regions = _into_missing_depth(regions, valid, reach_px(settings))
    masks = [mask for mask in _region_masks(regions, settings.min_area_px)
             if _inscribed_radius(mask) * 2 >= settings.min_width_px]
    if not masks:
        return PredictedMasks.empty(depth.shape)
    areas = np.array([m.sum() for m in masks], dtype=np.float64)
    return PredictedMasks(np.stack(masks), (None,) * len(masks), areas / areas.max())


def _region_masks(regions: np.ndarray, min_area_px: int) -> list[np.ndarray]:
    """(H, W) bool mask of each labelled region of ``min_area_px`` or more, its holes under
    ``min_area_px`` filled where no such region lies; frames (regions that enclose more than
    they cover, such as a bin's rim) are left out."""
    areas = np.bincount(regions.ravel())
    regions = np.where(areas[regions] >= min_area_px, regions, 0)
    masks = []
    for k, box in enumerate(ndimage.find_objects(regions), start=1):
        if box is None:
            continue
        crop = regions[box] == k
        filled = ndimage.binary_fill_holes(crop)
        holes, n = ndimage.label(filled & ~crop)
        small = 1 + np.flatnonzero(np.bincount(holes.ravel(), minlength=n + 1)[1:] < min_area_px)
        crop |= np.isin(holes, small) & (regions[box] == 0)
        if crop.sum() >= min_area_px and 2 * crop.sum() >= filled.sum():
            mask = np.zeros(regions.shape, dtype=bool)
            mask[box] = crop
            masks.append(mask)
    return masks


def _inscribed_radius(mask: np.ndarray) -> float:
    """Radius (pixels) of the largest disk inside an (H, W) bool mask."""
    return float(ndimage.distance_transform_edt(np.pad(mask, 1)).max())


def _smoothed_depth(depth: np.ndarray, valid: np.ndarray, sigma_px: float) -> np.ndarray:
    """Gaussian-smoothed depth over valid pixels only (normalised convolution); 0 where invalid."""
    if sigma_px == 0:
        return depth
    weight = ndimage.gaussian_filter(valid.astype(np.float64), sigma_px)
    total = ndimage.gaussian_filter(np.where(valid, depth, 0.0), sigma_px)
    return np.where(valid, total / np.maximum(weight, 1e-12), 0.0)


def lift(depth_m: np.ndarray, K: np.ndarray) -> np.ndarray:
    """(H, W, 3) float64 camera-frame points (metres) of a depth image; (0, 0, 0) where depth is 0."""
    height, width = depth_m.shape
    v, u = np.mgrid[:height, :width].astype(np.float64)
    x = (u - K[0, 2]) * depth_m / K[0, 0]
    y = (v - K[1, 2]) * depth_m / K[1, 1]
    return np.stack([x, y, depth_m], axis=-1)


def point_normals(points: np.ndarray) -> np.ndarray:
    """(H, W, 3) unit normals of a point map ((H, W, 3) metres), facing the camera."""
    d_dv = np.gradient(points, axis=0)
    d_du = np.gradient(points, axis=1)
    normals = np.cross(d_du, d_dv)
    norm = np.linalg.norm(normals, axis=-1, keepdims=True)
    normals = normals / np.maximum(norm, 1e-12)
    facing = np.sum(normals * points, axis=-1, keepdims=True) > 0
    return np.where(facing, -normals, normals)


def _intensity(image: np.ndarray) -> np.ndarray:
    """(H, W, C) float64 colour channels (C = 3 for rgb, 1 for gray), 0-255."""
    image = np.asarray(image, dtype=np.float64)
    return image[..., None] if image.ndim == 2 else image


def _shifted(array: np.ndarray, offset: int, axis: int) -> np.ndarray:
    """``out[i] = array[i + offset]`` along ``axis``, indices clipped to the image."""
    index = np.clip(np.arange(array.shape[axis]) + offset, 0, array.shape[axis] - 1)
    return np.take(array, index, axis=axis)


def edge_pixels(depth_m: np.ndarray, points: np.ndarray, normals: np.ndarray, colour: np.ndarray,
                focal_px: tuple[float, float], settings: SegmenterSettings) -> np.ndarray:
    """(H, W) bool: both ends of every edge link (module docstring, step 3).

    Parameters
    ----------
    depth_m : (H, W) float, metres
        The measured depth (unsmoothed: steps stay sharp).
    points, normals : (H, W, 3) float64
        Smoothed points (metres) and their camera-facing unit normals.
    colour : (H, W, C) float64, 0-255
    focal_px : (fx, fy), pixels
    """
    s = settings.edge_stride_px
    edges = np.zeros(depth_m.shape, dtype=bool)
    cos_concave = math.cos(math.radians(settings.concave_deg))
    for axis, focal in ((1, focal_px[0]), (0, focal_px[1])):
        q_points, q_normals = _shifted(points, s, axis), _shifted(normals, s, axis)
        step = np.abs(_shifted(depth_m, s, axis) - depth_m)
        # a tilted surface steps by its slope: allowed, judged on each side beyond the (smoothed) link
        tilt = np.minimum(np.abs(normals[..., 1 - axis]) / np.maximum(np.abs(normals[..., 2]), 1e-3), MAX_TILT)
        slope = s * depth_m / focal * np.minimum(_shifted(tilt, -s, axis), _shifted(tilt, 2 * s, axis))
        limit = np.maximum(settings.depth_step_m, settings.depth_step_rel * depth_m)
        concave = ((np.sum((normals - q_normals) * (points - q_points), axis=-1) < 0)
                   & (np.sum(normals * q_normals, axis=-1) < cos_concave))
        changes = np.abs(_shifted(colour, s, axis) - colour).max(axis=-1) > settings.colour_step
        link = (step > limit + slope) | concave | ((step > limit / 2 + slope) & changes)
        link[(slice(None),) * axis + (slice(depth_m.shape[axis] - s, None),)] = False
        edges |= link | _shifted(link, -s, axis)
    return edges


def _grown(regions: np.ndarray, foreground: np.ndarray, depth_m: np.ndarray, settings: SegmenterSettings) -> np.ndarray:
    """Labels grown pixel by pixel into the unlabelled foreground (edge pixels), for
    :func:`reach_px` steps; a pixel joins a neighbouring region when its depth is within the
    edge threshold of the region's depth carried on linearly from the two region pixels in line
    (the neighbour's own depth where only one is in the region)."""
    regions = regions.copy()
    limit = np.maximum(settings.depth_step_m, settings.depth_step_rel * depth_m)
    for _ in range(reach_px(settings)):
        open_px = foreground & (regions == 0)
        if not open_px.any():
            break
        for axis, offset in ((0, 1), (0, -1), (1, 1), (1, -1)):
            label = _shifted(regions, offset, axis)
            # the region's depth carried on linearly from its two pixels in line (slopes grow on)
            inner = _shifted(depth_m, offset, axis)
            carried = np.where(_shifted(regions, 2 * offset, axis) == label,
                               2.0 * inner - _shifted(depth_m, 2 * offset, axis), inner)
            take = open_px & (label > 0) & (np.abs(carried - depth_m) < limit)
            regions[take] = label[take]
            open_px &= ~take
    return regions


def _into_missing_depth(regions: np.ndarray, valid: np.ndarray, reach: int) -> np.ndarray:
    """Labels with pixels without depth given the nearest region's label within ``reach`` pixels."""
    gap, (rows, cols) = ndimage.distance_transform_edt(regions == 0, return_indices=True)
    return np.where(~valid & (gap <= reach), regions[rows, cols], regions)


def reach_px(settings: SegmenterSettings) -> int:
    """How far (pixels) labels grow into edges and support planes reach into their blurred rim:
    the edge stride plus the smoothing's width (2 sigma)."""
    return settings.edge_stride_px + int(math.ceil(2.0 * settings.smoothing_px))
