"""Pose-error functions of the BOP benchmark, as pure functions over arrays.

Semantics of ``bop_toolkit_lib/pose_error.py`` (VSD, MSSD, MSPD, ADD, ADI,
RE, TE) and of the bounding-sphere checks that ``scripts/eval_calc_errors.py``
applies before calling them (see :mod:`binsim.eval.estimate_errors`). Units: metres,
pixels, degrees. Poses are ``(4, 4)`` model->camera transforms; symmetries are
``(k, 4, 4)`` model->model transforms from
:func:`binsim.eval.symmetry.symmetry_transforms` (identity included).

Normalisations happen at scoring time, as in bop_toolkit's
``eval_calc_scores.py``: MSSD, ADD and ADI are divided by the diameter and MSPD
is multiplied by 640 / image width in :mod:`binsim.eval.scoring`; the values
returned here are raw (metres, pixels).
"""

import numpy as np
from scipy.spatial import cKDTree

from binsim.eval._checks import (
    as_array,
    as_intrinsics,
    as_points,
    as_pose,
    as_positive,
    as_symmetries,
)
from binsim.eval.geometry import depth_to_distance, project_points, transform_points
from binsim.eval.params import VSD_DELTA_M, VSD_TAUS

#: Number of points used to bound MSSD/MSPD per symmetry before the exact evaluation.
_BOUND_POINTS = 256


def visible_mask(dist_test, dist_model, delta_m, visib_mode="bop19"):
    """Model pixels visible in the test image (bop_toolkit ``visibility._estimate_visib_mask``).

    Parameters
    ----------
    dist_test, dist_model : (H, W) float
        Distance images (camera centre to surface, one unit for both and ``delta_m``), 0 = none.
    delta_m : float
        Visibility tolerance in the unit of the distances.
    visib_mode : {"bop19", "bop18"}
        "bop19": missing test depth counts as visible; "bop18": as not visible.

    Returns
    -------
    (H, W) bool
    """
    diff = dist_model.astype(np.float32) - dist_test.astype(np.float32)
    if visib_mode == "bop19":
        return ((diff <= delta_m) | (dist_test == 0)) & (dist_model > 0)
    if visib_mode == "bop18":
        return (diff <= delta_m) & (dist_test > 0) & (dist_model > 0)
    raise ValueError(f"`visib_mode` must be 'bop19' or 'bop18'; got {visib_mode!r}")


def vsd(
    depth_est_m,
    depth_gt_m,
    depth_test_m,
    K,
    *,
    diameter_m,
    taus=VSD_TAUS,
    delta_m=VSD_DELTA_M,
    visib_mode="bop19",
):
    """Visible Surface Discrepancy (Hodan, Michel et al., ECCV 2018), step cost.

    Depth images are converted to distance images; the visibility masks are
    estimated against the test image ("bop19": a model pixel is visible where
    ``d_model - d_test <= delta`` or the test depth is missing; "bop18":
    missing test depth means not visible); the estimate's mask also includes
    its pixels inside the GT visibility mask. The error for each tau is the
    fraction of the union of both masks where the estimate is not within
    ``tau * diameter`` of the GT surface (pixels outside the intersection count
    as wrong). An empty union gives 1 for every tau.

    The "projected bounding spheres miss each other -> error 1" shortcut is
    applied by the caller before rendering (:func:`projected_spheres_overlap`,
    :func:`binsim.eval.estimate_errors.pose_errors`), as in bop_toolkit.

    Parameters
    ----------
    depth_est_m : (H, W) float
        Model rendered at the estimated pose, planar depth in metres, 0 = no model.
    depth_gt_m : (H, W) float
        Model rendered at the GT pose, same convention.
    depth_test_m : (H, W) float
        Test (measured or ideal) depth in metres, 0 = missing.
    K : (3, 3) float64
        Intrinsic matrix of the three images.
    diameter_m : float
        Object diameter in metres.
    taus : sequence of float, optional
        Misalignment tolerances as fractions of the diameter (BOP19: 0.05..0.5).
    delta_m : float, optional
        Visibility tolerance in metres (BOP19: 15 mm; 5 mm for ITODD).
    visib_mode : {"bop19", "bop18"}, optional
        Visibility rule.

    Returns
    -------
    (len(taus),) float64
        VSD error in [0, 1] per tau.
    """
    depth_test = as_array(depth_test_m, "depth_test_m", (None, None))
    depth_est = as_array(depth_est_m, "depth_est_m", depth_test.shape)
    depth_gt = as_array(depth_gt_m, "depth_gt_m", depth_test.shape)
    K = as_intrinsics(K)
    diameter_m = as_positive(diameter_m, "diameter_m")
    taus = as_array(taus, "taus", (None,))
    return vsd_from_distances(
        depth_to_distance(depth_est, K), depth_to_distance(depth_gt, K), depth_to_distance(depth_test, K),
        diameter_m=diameter_m, taus=taus, delta_m=delta_m, visib_mode=visib_mode,
    )


def vsd_from_distances(dist_est_m, dist_gt_m, dist_test_m, *, diameter_m, taus, delta_m, visib_mode="bop19"):
    """:func:`vsd` on distance images (camera centre to surface, metres, 0 = none), unchecked.

    For callers that share distance images between pairs (:mod:`binsim.eval.image_errors`);
    ``taus`` a (T,) float64 array. Returns (T,) float64.
    """
    visib_gt = visible_mask(dist_test_m, dist_gt_m, delta_m, visib_mode)
    visib_est = visible_mask(dist_test_m, dist_est_m, delta_m, visib_mode) | (visib_gt & (dist_est_m > 0))
    inter = visib_gt & visib_est
    union_count = np.count_nonzero(visib_gt | visib_est)
    if union_count == 0:
        return np.ones(len(taus))
    complement_count = union_count - np.count_nonzero(inter)
    dists = np.abs(dist_gt_m[inter] - dist_est_m[inter]) / diameter_m
    costs = np.count_nonzero(dists[None, :] >= taus[:, None], axis=1)
    return (costs + complement_count) / float(union_count)


def _max_distances(points_m, est_image, poses_gt, to_image):
    """Largest distance between estimate points and points at each GT pose: ``(k,)``."""
    gt = points_m @ np.swapaxes(poses_gt[:, :3, :3], 1, 2) + poses_gt[:, None, :3, 3]
    return np.linalg.norm(est_image[None] - to_image(gt), axis=-1).max(axis=1)


def _min_max_distance(pose_est, pose_gt, points_m, symmetries, to_image):
    """``min_S max_x |to_image(T_est x) - to_image(T_gt S x)|``, exact (arguments checked here).

    A strided subset of the points gives a lower bound of the maximum for
    every symmetry; symmetries are then evaluated on all points in increasing
    order of their bound until the bound reaches the best exact value, so the
    result equals the exhaustive minimum at a fraction of its cost.
    """
    points_m = as_points(points_m, "points_m")
    pose_est, pose_gt = as_pose(pose_est, "pose_est"), as_pose(pose_gt, "pose_gt")
    symmetries = as_symmetries(symmetries)
    est = to_image(transform_points(points_m, pose_est))
    poses_gt = pose_gt @ symmetries
    stride = max(1, len(points_m) // _BOUND_POINTS)
    bounds = _max_distances(points_m[::stride], est[::stride], poses_gt, to_image)
    best = np.inf
    for s in np.argsort(bounds, kind="stable"):
        if bounds[s] >= best:
            break
        best = min(best, float(_max_distances(points_m, est, poses_gt[s : s + 1], to_image)[0]))
    return best


def mssd(pose_est, pose_gt, points_m, symmetries):
    """Maximum Symmetry-aware Surface Distance.

    ``min_S max_x ||T_est x - T_gt S x||`` over the symmetry transforms S.

    Parameters
    ----------
    pose_est, pose_gt : (4, 4) float64
        Estimated and GT model->camera poses (metres).
    points_m : (n, 3) float64
        Model vertices in metres.
    symmetries : (k, 4, 4) float64
        Symmetry transforms, identity included.

    Returns
    -------
    float
        MSSD in metres (divide by the diameter to score).
    """
    return _min_max_distance(pose_est, pose_gt, points_m, symmetries, lambda pts: pts)


def mspd(pose_est, pose_gt, points_m, symmetries, K):
    """Maximum Symmetry-aware Projection Distance.

    ``min_S max_x ||pi(T_est x) - pi(T_gt S x)||`` with the pinhole projection
    ``pi`` of ``K`` (no distortion).

    Parameters
    ----------
    pose_est, pose_gt, points_m, symmetries
        As in :func:`mssd`.
    K : (3, 3) float64
        Intrinsic matrix.

    Returns
    -------
    float
        MSPD in pixels of this image; scoring multiplies it by 640 / width
        (:func:`binsim.eval.scoring.normalized_mspd`).
    """
    K = as_intrinsics(K)
    return _min_max_distance(pose_est, pose_gt, points_m, symmetries, lambda pts: project_points(pts, K))


def _posed_points(pose_est, pose_gt, points_m):
    points_m = as_points(points_m, "points_m")
    est = transform_points(points_m, as_pose(pose_est, "pose_est"))
    gt = transform_points(points_m, as_pose(pose_gt, "pose_gt"))
    return est, gt


def add(pose_est, pose_gt, points_m):
    """Average Distance of model points (ADD, Hinterstoisser et al. ACCV 2012).

    Parameters
    ----------
    pose_est, pose_gt, points_m
        As in :func:`mssd`: (4, 4) model->camera poses and (n, 3) model vertices, metres.

    Returns
    -------
    float
        Mean ``||T_est x - T_gt x||`` in metres.
    """
    est, gt = _posed_points(pose_est, pose_gt, points_m)
    return float(np.linalg.norm(est - gt, axis=1).mean())


def adi(pose_est, pose_gt, points_m):
    """Average closest-point Distance (ADI / ADD-S) for indistinguishable views.

    Parameters
    ----------
    pose_est, pose_gt, points_m
        As in :func:`add`.

    Returns
    -------
    float
        Mean over GT-posed vertices of the distance to the nearest
        estimate-posed vertex, metres.
    """
    est, gt = _posed_points(pose_est, pose_gt, points_m)
    dists, _ = cKDTree(est).query(gt, k=1)
    return float(dists.mean())


def add_s(pose_est, pose_gt, points_m, *, symmetric):
    """ADD(S): ADI for symmetric objects, ADD otherwise (metres)."""
    return (adi if symmetric else add)(pose_est, pose_gt, points_m)


def _angle_deg(rot_est, rots_gt):
    """Angles in degrees of ``R_est inv(R_gt)`` for a ``(k, 3, 3)`` stack of GT rotations."""
    traces = np.trace(rot_est @ np.linalg.inv(rots_gt), axis1=-2, axis2=-1)
    cos = np.clip(0.5 * (traces - 1.0), -1.0, 1.0)
    return np.degrees(np.arccos(cos))


def re(pose_est, pose_gt):
    """Rotation error: angle of ``R_est R_gt^-1`` in degrees, in [0, 180]."""
    rot_gt = as_pose(pose_gt, "pose_gt")[:3, :3]
    return float(_angle_deg(as_pose(pose_est, "pose_est")[:3, :3], rot_gt[None])[0])


def te(pose_est, pose_gt):
    """Translation error ``||t_est - t_gt||`` in metres."""
    diff = as_pose(pose_gt, "pose_gt")[:3, 3] - as_pose(pose_est, "pose_est")[:3, 3]
    return float(np.linalg.norm(diff))


def re_sym(pose_est, pose_gt, symmetries):
    """Rotation error minimised over the symmetric GT poses ``T_gt S``, degrees.

    Parameters
    ----------
    pose_est, pose_gt : (4, 4) float64
        Estimated and GT model->camera poses.
    symmetries : (k, 4, 4) float64
        Symmetry transforms, identity included.

    Returns
    -------
    float
        ``min_S RE(R_est, R_gt R_S)``. Minimised independently of
        :func:`te_sym`, which may pick another S.
    """
    poses_gt = as_pose(pose_gt, "pose_gt") @ as_symmetries(symmetries)
    return float(_angle_deg(as_pose(pose_est, "pose_est")[:3, :3], poses_gt[:, :3, :3]).min())


def te_sym(pose_est, pose_gt, symmetries):
    """Translation error minimised over the symmetric GT poses ``T_gt S``, metres.

    ``min_S ||t_est - (R_gt t_S + t_gt)||``; differs from :func:`te` only for
    symmetries with a translation (axis or centre off the model origin).
    """
    poses_gt = as_pose(pose_gt, "pose_gt") @ as_symmetries(symmetries)
    diff = poses_gt[:, :3, 3] - as_pose(pose_est, "pose_est")[:3, 3]
    return float(np.linalg.norm(diff, axis=1).min())


def spheres_overlap(pose_est, pose_gt, diameter_m):
    """Whether the bounding spheres at both poses overlap.

    bop_toolkit's check before ADD, ADI and MSSD: the model origins are closer
    than one diameter. When False those errors are set to infinity.
    """
    return bool(te(pose_est, pose_gt) < as_positive(diameter_m, "diameter_m"))


def projected_spheres_overlap(pose_est, pose_gt, diameter_m):
    """Whether the image projections of the bounding spheres overlap (approximated).

    bop_toolkit's ``misc.overlapping_sphere_projections`` with radius
    ``diameter / 2`` centred at the model origins, the check before VSD: the
    distance between the normalised projections of the origins must be below
    ``r (1 / z_est + 1 / z_gt)``; a zero depth gives False. When False the VSD
    error is 1 for every tau.
    """
    p_est = as_pose(pose_est, "pose_est")[:3, 3]
    p_gt = as_pose(pose_gt, "pose_gt")[:3, 3]
    radius = 0.5 * as_positive(diameter_m, "diameter_m")
    if p_est[2] == 0 or p_gt[2] == 0:
        return False
    dist = np.linalg.norm(p_est[:2] / p_est[2] - p_gt[:2] / p_gt[2])
    return bool(dist < radius * (1.0 / p_est[2] + 1.0 / p_gt[2]))
