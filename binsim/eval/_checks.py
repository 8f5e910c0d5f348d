"""Validation of array arguments shared by the ``binsim.eval`` modules.

Every helper returns a NumPy array (or float) and raises ``ValueError`` naming
the argument, what was expected and what was received.
"""

import numpy as np

from binsim.eval.params import ROTATION_ATOL


def _shape_text(shape):
    parts = ["n" if s is None else str(s) for s in shape]
    return "(" + ", ".join(parts) + (",)" if len(parts) == 1 else ")")


def as_array(value, name, shape, *, dtype=np.float64, finite=True):
    """Return ``value`` as an array of ``dtype`` whose shape matches ``shape``.

    Parameters
    ----------
    value : array_like
        The argument.
    name : str
        Name of the argument, used in the error message.
    shape : tuple of (int or None)
        Expected shape; ``None`` matches any length.
    dtype : numpy dtype, optional
        Target dtype.
    finite : bool, optional
        Reject NaN and inf in float arrays.

    Returns
    -------
    numpy.ndarray
    """
    arr = np.asarray(value, dtype=dtype)
    if arr.ndim != len(shape) or any(s is not None and s != a for s, a in zip(shape, arr.shape)):
        raise ValueError(f"`{name}` must have shape {_shape_text(shape)}; got {arr.shape}")
    if finite and arr.dtype.kind == "f" and not np.all(np.isfinite(arr)):
        raise ValueError(f"`{name}` must be finite; got NaN or inf")
    return arr


def as_points(value, name):
    """Return ``value`` as a non-empty ``(n, 3)`` float64 array."""
    pts = as_array(value, name, (None, 3))
    if len(pts) == 0:
        raise ValueError(f"`{name}` must hold at least one point; got shape {pts.shape}")
    return pts


def rigid_violation(poses):
    """Largest deviation from rigidity of each pose of a ``(k, 4, 4)`` stack."""
    rot = poses[:, :3, :3]
    ortho = np.abs(rot @ np.swapaxes(rot, 1, 2) - np.eye(3)).max(axis=(1, 2))
    det = np.abs(np.linalg.det(rot) - 1.0)
    last = np.abs(poses[:, 3] - [0.0, 0.0, 0.0, 1.0]).max(axis=1)
    return np.maximum(np.maximum(ortho, det), last)


def _require_rigid(poses, names):
    bad = np.flatnonzero(rigid_violation(poses) > ROTATION_ATOL)
    if len(bad):
        pose = poses[bad[0]]
        raise ValueError(
            f"`{names(bad[0])}` must be a rigid transform (rotation block with R R^T = I and det 1, "
            f"last row [0, 0, 0, 1], tolerance {ROTATION_ATOL}); got rotation block "
            f"{np.round(pose[:3, :3], 6).tolist()} with det {np.linalg.det(pose[:3, :3]):.6g} "
            f"and last row {pose[3].tolist()}"
        )


def as_pose(value, name):
    """Return ``value`` as a ``(4, 4)`` float64 rigid transform.

    Raises
    ------
    ValueError
        If the shape is not (4, 4), the last row is not [0, 0, 0, 1] or the
        rotation block is not a proper rotation within ``ROTATION_ATOL``.
    """
    pose = as_array(value, name, (4, 4))
    _require_rigid(pose[None], lambda i: name)
    return pose


def as_poses(value, name):
    """Return ``value`` as a ``(k, 4, 4)`` float64 stack of rigid transforms."""
    poses = as_array(value, name, (None, 4, 4))
    _require_rigid(poses, lambda i: f"{name}[{i}]")
    return poses


def as_intrinsics(value, name="K"):
    """Return ``value`` as a ``(3, 3)`` pinhole matrix with positive focal lengths."""
    K = as_array(value, name, (3, 3))
    if K[0, 0] <= 0 or K[1, 1] <= 0 or np.abs(K[2] - [0.0, 0.0, 1.0]).max() > 0 or K[1, 0] != 0:
        raise ValueError(
            f"`{name}` must be a pinhole matrix [[fx, s, cx], [0, fy, cy], [0, 0, 1]] with fx, fy > 0; "
            f"got {K.tolist()}"
        )
    return K


def as_symmetries(value, name="symmetries"):
    """Return ``value`` as a ``(k, 4, 4)`` float64 stack of rigid transforms, k >= 1."""
    syms = as_poses(value, name)
    if len(syms) == 0:
        raise ValueError(f"`{name}` must hold at least the identity; got shape {syms.shape}")
    return syms


def as_positive(value, name):
    """Return ``value`` as a float > 0."""
    number = float(value)
    if not number > 0 or not np.isfinite(number):
        raise ValueError(f"`{name}` must be a finite number > 0; got {value!r}")
    return number


def as_image_size(width, height):
    """Return ``(width, height)`` as positive ints."""
    for name, value in (("width", width), ("height", height)):
        if int(value) != value or value <= 0:
            raise ValueError(f"`{name}` must be a positive integer; got {value!r}")
    return int(width), int(height)


def read_only(arr):
    """Return a read-only copy of ``arr``."""
    out = np.array(arr, copy=True)
    out.setflags(write=False)
    return out
