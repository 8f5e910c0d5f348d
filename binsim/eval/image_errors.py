"""BOP19 error matrices of the estimates of one object in one image against its GT instances.

What bop_toolkit's ``eval_calc_errors.py`` computes for ``eval_bop19_pose.py`` (MSSD, MSPD and
VSD with their bounding-sphere shortcuts, :mod:`binsim.eval.estimate_errors`), batched: each
estimate and each GT pose is rendered and turned into a distance image once (not once per
pair), only inside the pixels its silhouette can cover, the test image's distance image is
computed once, and VSD of a pair (all taus at once) runs on the union of the two crops, which
gives the same value as on the whole image (pixels outside both silhouettes are in neither
visibility mask). ADD, ADI, RE and TE, which BOP19 does not score, are not computed.
"""

from __future__ import annotations

import numpy as np

from binsim.eval import pose_error
from binsim.eval.estimate_errors import EvalModel
from binsim.eval.geometry import depth_to_distance
from binsim.eval.params import MSPD_REFERENCE_WIDTH_PX, VSD_DELTA_M, VSD_TAUS


def _distance_crop(renderer, pose, K, width, height):
    """(u0, v0, (h, w) float64 distance image in metres) of one render, computed once per pose."""
    u0, v0, depth = renderer.depth_window(pose, K, width, height)
    K_crop = np.array(K, dtype=np.float64)
    K_crop[0, 2] -= u0
    K_crop[1, 2] -= v0
    return u0, v0, depth_to_distance(depth, K_crop)


def _crop_vsd(est, gt, dist_test_m, *, diameter_m, taus, delta_m) -> np.ndarray:
    """VSD per tau of two (u0, v0, distance crop) renders on the union of their crops."""
    boxes = [(u0, v0, u0 + d.shape[1], v0 + d.shape[0]) for u0, v0, d in (est, gt) if d.size]
    if not boxes:
        return np.ones(len(taus))
    u0, v0 = min(b[0] for b in boxes), min(b[1] for b in boxes)
    u1, v1 = max(b[2] for b in boxes), max(b[3] for b in boxes)
    union = []
    for cu, cv, dist in (est, gt):
        canvas = np.zeros((v1 - v0, u1 - u0))
        canvas[cv - v0 : cv - v0 + dist.shape[0], cu - u0 : cu - u0 + dist.shape[1]] = dist
        union.append(canvas)
    return pose_error.vsd_from_distances(
        union[0], union[1], dist_test_m[v0:v1, u0:u1], diameter_m=diameter_m, taus=taus, delta_m=delta_m
    )


def image_error_matrices(
    poses_est, poses_gt, model: EvalModel, K, *, width_px, depth_test_m=None, renderer=None, taus=VSD_TAUS,
    delta_m=VSD_DELTA_M,
) -> dict[str, np.ndarray]:
    """Scored (normalised) errors of every estimate against every GT instance.

    Parameters
    ----------
    poses_est : (E, 4, 4) float64
        Estimated model->camera poses, metres.
    poses_gt : (G, 4, 4) float64
        GT poses of the instances of the same object, metres.
    model : EvalModel
    K : (3, 3) float64
    width_px : int
        Image width, pixels (MSPD is scored in pixels of a 640-px-wide image).
    depth_test_m : (H, W) float, optional
        Test depth, metres, 0 = missing; with ``renderer``, VSD is computed.
    renderer : RaycastDepthRenderer, optional
        Depth renderer of the model (:meth:`~binsim.eval.raycast.RaycastDepthRenderer.depth_window`).
    taus : sequence of float
        VSD tolerances, fractions of the diameter.
    delta_m : float
        VSD visibility tolerance, metres.

    Returns
    -------
    dict
        ``"mssd"`` (E, G): MSSD / diameter (inf when the bounding spheres do not overlap);
        ``"mspd"`` (E, G): MSPD in pixels of a 640-px-wide image; ``"vsd"`` (E, G, len(taus)) when VSD is computed (1 when
        the projected bounding spheres do not overlap).
    """
    poses_est, poses_gt = np.asarray(poses_est).reshape(-1, 4, 4), np.asarray(poses_gt).reshape(-1, 4, 4)
    if (depth_test_m is None) != (renderer is None):
        raise ValueError("`depth_test_m` and `renderer` must be given together (VSD) or both omitted")
    shape = (len(poses_est), len(poses_gt))
    mssd, mspd = np.full(shape, np.inf), np.full(shape, np.inf)
    width_factor = MSPD_REFERENCE_WIDTH_PX / float(width_px)
    for e, pose_est in enumerate(poses_est):
        for g, pose_gt in enumerate(poses_gt):
            if pose_error.spheres_overlap(pose_est, pose_gt, model.diameter_m):
                mssd[e, g] = pose_error.mssd(pose_est, pose_gt, model.points_m, model.symmetries) / model.diameter_m
            mspd[e, g] = pose_error.mspd(pose_est, pose_gt, model.points_m, model.symmetries, K) * width_factor
    out = {"mssd": mssd, "mspd": mspd}
    if renderer is None:
        return out
    height, width = np.shape(depth_test_m)
    dist_test = depth_to_distance(depth_test_m, K)
    taus = np.asarray(taus, dtype=np.float64)
    vsd = np.ones((*shape, len(taus)))
    renders_est: dict[int, tuple] = {}
    renders_gt: dict[int, tuple] = {}
    for e, pose_est in enumerate(poses_est):
        for g, pose_gt in enumerate(poses_gt):
            if not pose_error.projected_spheres_overlap(pose_est, pose_gt, model.diameter_m):
                continue
            if e not in renders_est:
                renders_est[e] = _distance_crop(renderer, pose_est, K, width, height)
            if g not in renders_gt:
                renders_gt[g] = _distance_crop(renderer, pose_gt, K, width, height)
            vsd[e, g] = _crop_vsd(renders_est[e], renders_gt[g], dist_test, diameter_m=model.diameter_m, taus=taus,
                                  delta_m=delta_m)
    out["vsd"] = vsd
    return out
