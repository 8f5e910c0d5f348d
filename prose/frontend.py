"""The front end of PROSE (paper Sec. 3.1): lift every instance, sample it, describe the samples.

Everything PROSE computes before matching, for one frame: :func:`frame_features`. The models
(the ViT, an ONNX point descriptor) are passed in, so that a caller keeps them loaded across
frames (:class:`prose.pipeline.ProseEstimator`).
"""

from __future__ import annotations

import time
from typing import Mapping

import numpy as np

from .config import ProseConfig
from .features.appearance import ViTExtractor, best_rotation
from .features.fuse import fuse_frame
from .features.geometry import FpfhParams, OnnxPointDescriptor, fpfh_clouds, object_size
from .lift import InstanceCloud, lift_mask
from .observation import Observation, choose_anchor
from .results import Failure, FrameFeatures
from .sampling import farthest_point_sampling
from .verification import FrameView


def frame_features(
    obs: Observation,
    config: ProseConfig,
    *,
    vit: ViTExtractor | None = None,
    point_model: OnnxPointDescriptor | None = None,
    threads: int = 1,
) -> FrameFeatures:
    """Lift, sample and describe every instance of a frame (everything before matching).

    Parameters
    ----------
    obs : Observation
    config : ProseConfig
        Only its :data:`prose.config.FEATURE_FIELDS` are read.
    vit : ViTExtractor, optional
        The appearance model, required unless ``config.features == "geometry"``.
    point_model : OnnxPointDescriptor, optional
        The geometric descriptor, required when ``config.geometry_descriptor == "onnx"`` and
        ``config.features != "appearance"``.
    threads : int, optional
        Instances whose FPFH descriptors are computed side by side (the same bits at any count).

    Returns
    -------
    FrameFeatures
        Instances with fewer than ``config.min_points`` valid depth points are in ``failed``.

    Raises
    ------
    ValueError
        When fewer than two instances have enough points, the given anchor has too few, or a
        model the configuration needs is not given.
    """
    c = config
    if c.features != "geometry" and vit is None:
        raise ValueError(f"vit must be given when config.features is {c.features!r}; got None")
    if c.features != "appearance" and c.geometry_descriptor == "onnx" and point_model is None:
        raise ValueError("point_model must be given when config.geometry_descriptor is 'onnx'; got None")
    start = time.perf_counter()
    timings: dict[str, float] = {}

    t0 = time.perf_counter()
    clouds, failed = _lift(obs, c)
    timings["lift"] = time.perf_counter() - t0
    anchor = _anchor(obs, clouds, failed)

    t0 = time.perf_counter()
    picks = {i: farthest_point_sampling(cl.points, c.n_samples) for i, cl in clouds.items()}
    samples = {i: clouds[i].points[picks[i]] for i in clouds}
    pixels = {i: clouds[i].pixels[picks[i]] for i in clouds}
    timings["sampling"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    appearance, angles = None, {i: 0.0 for i in sorted(clouds)}
    if c.features != "geometry":
        appearance, angles = _appearance(obs, vit, anchor, pixels, c.appearance_rotations)
    timings["appearance"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    geometry = None
    if c.features != "appearance":
        geometry = _geometry(clouds, picks, c, point_model, threads)
    timings["geometry"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    options = dict(fusion=c.fusion, appearance_weight=c.appearance_weight, geometry_weight=c.geometry_weight)
    features = fuse_frame(appearance, geometry, mode=c.features, **options)
    modality_features = {}
    if c.features == "fused":
        modality_features = {
            name: fuse_frame(appearance if name == "appearance" else None, geometry if name == "geometry" else None,
                             mode=name, **options)
            for name in ("appearance", "geometry")
        }
    timings["fusion"] = time.perf_counter() - t0
    timings["features_total"] = time.perf_counter() - start
    return FrameFeatures(
        anchor=anchor,
        samples=samples,
        sample_pixels=pixels,
        clouds={i: cl.points for i, cl in clouds.items()},
        features=features,
        modality_features=modality_features,
        crop_angles_rad=angles,
        view=FrameView.from_masks(obs.depth, obs.K, obs.masks, image=obs.image),
        failed=tuple(failed),
        timings=timings,
    )


def _lift(obs: Observation, config: ProseConfig) -> tuple[dict[int, InstanceCloud], list[Failure]]:
    """The cloud of every instance with at least ``config.min_points`` valid depth points, and the failures."""
    clouds: dict[int, InstanceCloud] = {}
    failed: list[Failure] = []
    for i, mask in enumerate(obs.masks):
        cloud = lift_mask(obs.depth, obs.K, mask)
        if len(cloud) < config.min_points:
            failed.append(Failure(i, f"too few valid depth points: {len(cloud)} < min_points={config.min_points}"))
        else:
            clouds[i] = cloud
    return clouds, failed


def _anchor(obs: Observation, clouds: Mapping[int, InstanceCloud], failed: list[Failure]) -> int:
    """The given anchor, else the usable instance with the most visible pixels."""
    reasons = "; ".join(f"instance {f.instance}: {f.reason}" for f in failed)
    if len(clouds) < 2:
        raise ValueError(f"at least 2 instances with enough depth points are needed; got {len(clouds)} ({reasons})")
    if obs.anchor is not None:
        if obs.anchor not in clouds:
            reason = next(f.reason for f in failed if f.instance == obs.anchor)
            raise ValueError(f"anchor instance {obs.anchor} cannot be used: {reason}")
        return obs.anchor
    return choose_anchor(obs.visible_pixels(), sorted(clouds))


def _appearance(
    obs: Observation, vit: ViTExtractor, anchor: int, pixels: Mapping[int, np.ndarray], rotations: int
) -> tuple[dict[int, np.ndarray], dict[int, float]]:
    """ViT tokens at the sampled pixels, each non-anchor crop at its best-matching in-plane rotation.

    Parameters
    ----------
    pixels : dict of int -> (W_i, 2) float64
        Sampled pixels of every usable instance.
    rotations : int
        R crop rotations (360 / R degree steps) tried for every non-anchor instance.

    Returns
    -------
    features : dict of int -> (W_i, A) float32
    angles : dict of int -> float
        Chosen crop rotation per instance, radians (0 for the anchor).
    """
    ids = sorted(pixels)
    angles_rad = tuple(2.0 * np.pi * r / rotations for r in range(rotations))
    others = [i for i in ids if i != anchor]
    reference = vit(obs.image, [obs.masks[anchor]], [pixels[anchor]])[0][0]
    stacked = dict(zip(others, vit(obs.image, [obs.masks[i] for i in others], [pixels[i] for i in others], angles_rad)))
    best = {i: best_rotation(reference, stacked[i]) for i in others}
    features = {i: reference if i == anchor else stacked[i][best[i]] for i in ids}
    return features, {i: 0.0 if i == anchor else angles_rad[best[i]] for i in ids}


def _geometry(
    clouds: Mapping[int, InstanceCloud],
    picks: Mapping[int, np.ndarray],
    config: ProseConfig,
    point_model: OnnxPointDescriptor | None,
    threads: int,
) -> dict[int, np.ndarray]:
    """Geometric descriptors of the sampled points of every instance.

    Parameters
    ----------
    clouds : dict of int -> InstanceCloud
        Every usable instance's cloud (n_i points); the descriptors see all of it.
    picks : dict of int -> (W_i,) int64
        The sampled points of each cloud (indices into its points).

    Returns
    -------
    dict of int -> (W_i, G) float32
        Row k describes ``clouds[i].points[picks[i][k]]``: FPFH is computed at those points only
        (:func:`prose.features.geometry.fpfh_clouds`, ``threads`` instances at a time), an ONNX
        point model runs on the whole cloud.
    """
    if config.geometry_descriptor == "onnx":
        return {i: point_model(cl.points)[picks[i]] for i, cl in clouds.items()}
    params = FpfhParams(
        config.fpfh_normal_radius, config.fpfh_feature_radius, config.fpfh_normal_max_nn, config.fpfh_feature_max_nn,
        config.fpfh_voxel,
    )
    size = object_size([cl.points for cl in clouds.values()])
    ids = list(clouds)
    described = fpfh_clouds([clouds[i].points for i in ids], size=size, params=params, at=[picks[i] for i in ids],
                            threads=threads)
    return dict(zip(ids, described))
