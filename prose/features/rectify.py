"""Rectifying views: look at an instance's dominant plane face-on before describing it.

In a pile most instances are tilted, so the same face appears foreshortened by a different
amount in every instance, which rotating the crop in the image plane cannot undo. A camera
turned about its centre sees the same rays, so its image is an exact homography of the
real one, ``x_v ~ K R K^-1 x``, for every point at any depth: turning it until its optical
axis meets the instance's dominant plane head-on shows that face fronto-parallel
(:func:`rectifying_homography`). The plane comes from the instance's own depth
(:func:`dominant_plane`); no model or label enters.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Hypotheses of the plane RANSAC and the points it scores them on.
PLANE_HYPOTHESES = 200
PLANE_SCORING_POINTS = 2000


@dataclass(frozen=True)
class Plane:
    """A plane fitted to an instance's points.

    Attributes
    ----------
    normal : (3,) float64
        Unit normal, camera frame, pointing towards the camera (``normal . centre < 0``).
    centre : (3,) float64
        Mean of the inliers, metres.
    inlier_share : float
        Fraction of the instance's points within the distance band, in [0, 1].
    """

    normal: np.ndarray
    centre: np.ndarray
    inlier_share: float


def dominant_plane(points_m: np.ndarray, distance_m: float, rng: np.random.Generator) -> Plane:
    """The plane most of an instance's points lie on (RANSAC, then least squares on its inliers).

    Parameters
    ----------
    points_m : (n, 3) float64, n >= 3
        Instance points, camera frame, metres.
    distance_m : float
        Inlier band, metres.
    rng : numpy.random.Generator
        Draws the minimal samples and the scoring subset.

    Returns
    -------
    Plane
    """
    points_m = np.asarray(points_m, dtype=np.float64)
    if points_m.ndim != 2 or points_m.shape[1] != 3 or len(points_m) < 3:
        raise ValueError(f"points_m must have shape (n >= 3, 3); got {points_m.shape}")
    scoring = points_m[rng.choice(len(points_m), min(PLANE_SCORING_POINTS, len(points_m)), replace=False)]
    triples = points_m[rng.integers(0, len(points_m), size=(PLANE_HYPOTHESES, 3))]
    normals = np.cross(triples[:, 1] - triples[:, 0], triples[:, 2] - triples[:, 0])
    lengths = np.linalg.norm(normals, axis=1)
    usable = lengths > 1e-12
    normals = normals[usable] / lengths[usable, None]
    offsets = np.einsum("bj,bj->b", normals, triples[usable, 0])
    if len(normals):
        counts = (np.abs(scoring @ normals.T - offsets) < distance_m).sum(axis=0)
        best = int(np.argmax(counts))
        inliers = np.abs(points_m @ normals[best] - offsets[best]) < distance_m
    else:  # all samples degenerate (collinear points): fit the whole set
        inliers = np.ones(len(points_m), dtype=bool)
    centre = points_m[inliers].mean(axis=0)
    normal = np.linalg.svd(points_m[inliers] - centre, full_matrices=False)[2][-1]
    if normal @ centre > 0:
        normal = -normal
    share = float(np.mean(np.abs((points_m - centre) @ normal) < distance_m))
    return Plane(normal=normal, centre=centre, inlier_share=share)


def rectifying_homography(K: np.ndarray, plane: Plane, max_turn_rad: float) -> np.ndarray:
    """Image -> virtual-image homography of a camera turned to face ``plane`` head-on.

    The camera turns about its centre by the smallest rotation that brings its optical axis
    onto ``-normal`` (looking at the face along its normal), by at most ``max_turn_rad``
    (very oblique faces would be stretched out of a few pixels). The virtual camera keeps ``K``.

    Parameters
    ----------
    K : (3, 3) float64
        Camera matrix.
    plane : Plane
    max_turn_rad : float
        Largest turn, radians.

    Returns
    -------
    (3, 3) float64
        ``[u_v, v_v, 1] ~ H @ [u, v, 1]``.
    """
    axis = np.cross(-plane.normal, [0.0, 0.0, 1.0])  # turns -normal onto the optical axis
    sin_turn = np.linalg.norm(axis)
    turn = min(float(np.arctan2(sin_turn, -plane.normal[2])), max_turn_rad)
    if sin_turn < 1e-12 or turn == 0.0:
        return np.eye(3)
    axis = axis / sin_turn
    cross = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    R = np.eye(3) + np.sin(turn) * cross + (1.0 - np.cos(turn)) * cross @ cross
    return K @ R @ np.linalg.inv(K)


def apply_homography(H: np.ndarray, pixels: np.ndarray) -> np.ndarray:
    """Map (n, 2) pixel coordinates through a 3x3 homography, (n, 2) float64."""
    homogeneous = np.column_stack([pixels, np.ones(len(pixels))]) @ H.T
    return homogeneous[:, :2] / homogeneous[:, 2:3]


def face_on_view(
    K: np.ndarray, points_m: np.ndarray, pixels: np.ndarray, *, distance_m: float, min_inlier_share: float,
    max_turn_rad: float, rng: np.random.Generator,
) -> np.ndarray | None:
    """The homography that shows an instance's dominant plane face-on, or None to keep the image.

    None when no plane holds ``min_inlier_share`` of the points (a curved or cluttered
    instance: no face to turn to) or when the turned camera would not see all of ``pixels``
    in front of it.

    Parameters
    ----------
    K : (3, 3) float64
    points_m : (n, 3) float64
        The instance's points, camera frame, metres.
    pixels : (m, 2) float64
        Pixels (u, v) the view must keep in front of the camera (e.g. the mask's).
    distance_m, min_inlier_share, max_turn_rad : float
        Plane inlier band (metres), least inlier share, largest turn (radians).
    rng : numpy.random.Generator

    Returns
    -------
    (3, 3) float64 or None
    """
    plane = dominant_plane(points_m, distance_m, rng)
    if plane.inlier_share < min_inlier_share:
        return None
    H = rectifying_homography(K, plane, max_turn_rad)
    w = np.column_stack([pixels, np.ones(len(pixels))]) @ H[2]
    return H if np.all(w > 0) else None
