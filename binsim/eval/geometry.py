"""Rigid transforms, pinhole projection and depth-to-distance conversion.

Conventions (ARCHITECTURE.md): points are ``(n, 3)`` float64 metres, poses are
``(4, 4)`` model->camera transforms, OpenCV camera axes (x right, y down,
z forward). Pixel ``(u, v)`` with integer coordinates is the *centre* of
column ``u``, row ``v``: a camera point ``X`` projects to
``u = fx X/Z + s Y/Z + cx``, ``v = fy Y/Z + cy`` and falls in pixel
``(round(u), round(v))`` (OpenCV, and bop_toolkit's ``depth_im_to_dist_im``).
"""

import numpy as np

from binsim.eval._checks import as_pose, rigid_violation
from binsim.eval.params import ROTATION_ATOL


def transform_points(points_m, pose):
    """Apply a rigid transform to points.

    Parameters
    ----------
    points_m : (..., 3) float64
        Points in metres.
    pose : (4, 4) float64
        Transform applied to the points.

    Returns
    -------
    (..., 3) float64
        Transformed points in metres.
    """
    return points_m @ pose[:3, :3].T + pose[:3, 3]


def project_points(points_cam_m, K):
    """Project camera-frame points with a pinhole matrix (no distortion).

    Parameters
    ----------
    points_cam_m : (..., 3) float64
        Points in the camera frame, metres; z must be non-zero.
    K : (3, 3) float64
        Intrinsic matrix.

    Returns
    -------
    (..., 2) float64
        Image coordinates ``(u, v)`` in pixels, integer values at pixel centres.
    """
    proj = points_cam_m @ K.T
    return proj[..., :2] / proj[..., 2:3]


def pixel_rays(K, width, height, *, origin=(0, 0)):
    """Camera-frame ray directions through pixel centres, scaled to z = 1.

    Parameters
    ----------
    K : (3, 3) float64
        Intrinsic matrix.
    width, height : int
        Size in pixels of the window of pixels.
    origin : (int, int), optional
        Column and row ``(u0, v0)`` of the window's top-left pixel.

    Returns
    -------
    (height, width, 3) float64
        ``rays[i, j] = K^-1 [u0 + j, v0 + i, 1]``: the point at depth z along
        the ray is ``z * rays[i, j]``.
    """
    u0, v0 = origin
    us, vs = np.meshgrid(
        np.arange(u0, u0 + width, dtype=np.float64), np.arange(v0, v0 + height, dtype=np.float64)
    )
    pix = np.stack([us, vs, np.ones_like(us)], axis=-1)
    return pix @ np.linalg.inv(K).T


def depth_to_distance(depth_m, K):
    """Convert a planar depth image to a distance-from-camera-centre image.

    Parameters
    ----------
    depth_m : (H, W) float
        Depth along the optical axis in metres, 0 = no measurement.
    K : (3, 3) float64
        Intrinsic matrix.

    Returns
    -------
    (H, W) float64
        Euclidean distance in metres of the point seen at each pixel centre,
        0 where the depth is 0.
    """
    depth = np.asarray(depth_m, dtype=np.float64)
    rays = pixel_rays(K, depth.shape[1], depth.shape[0])
    return depth * np.linalg.norm(rays, axis=-1)


def relative_to_absolute(pose_rel_est, pose_anchor_gt):
    """Absolute estimate of instance j from an anchor->j relative estimate.

    ``T_j_est = T_aj_est @ T_a_gt`` (ARCHITECTURE.md), so that a relative
    estimate is scored as an absolute pose against ``T_j_gt``.

    Parameters
    ----------
    pose_rel_est : (4, 4) float64
        Estimated relative pose ``T_aj`` mapping anchor points to instance j
        points, both in the camera frame.
    pose_anchor_gt : (4, 4) float64
        Ground-truth model->camera pose of the anchor.

    Returns
    -------
    (4, 4) float64
        Estimated model->camera pose of instance j.
    """
    rel = as_pose(pose_rel_est, "pose_rel_est")
    anchor = as_pose(pose_anchor_gt, "pose_anchor_gt")
    return rel @ anchor



def is_rigid(pose, *, atol=ROTATION_ATOL):
    """Whether a (4, 4) matrix is a rigid transform: rotation block orthonormal with det 1 and
    last row [0, 0, 0, 1], each within ``atol`` (default :data:`binsim.eval.params.ROTATION_ATOL`).

    Parameters
    ----------
    pose : (4, 4) float64
    atol : float, optional

    Returns
    -------
    bool
        False also for a matrix of another shape or with a non-finite entry.
    """
    pose = np.asarray(pose, dtype=np.float64)
    if pose.shape != (4, 4) or not np.all(np.isfinite(pose)):
        return False
    return bool(rigid_violation(pose[None])[0] <= atol)
