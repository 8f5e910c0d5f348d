"""All errors of one estimated pose against one GT pose, as bop_toolkit computes them.

Composes :mod:`binsim.eval.pose_error` with the shortcuts of bop_toolkit's
``scripts/eval_calc_errors.py``:

- ADD, ADI and MSSD are infinite when the bounding spheres at the two poses do
  not overlap (model origins at least one diameter apart);
- VSD is 1 for every tau when the projections of the bounding spheres do not
  overlap (the model is then not rendered);
- MSPD, RE and TE have no shortcut.
"""

from dataclasses import dataclass

import numpy as np

from binsim.eval import pose_error
from binsim.eval._checks import as_array, as_points, as_positive, as_symmetries, read_only
from binsim.eval.params import VSD_DELTA_M, VSD_TAUS
from binsim.eval.target_errors import PoseErrors


@dataclass(frozen=True)
class EvalModel:
    """What the metrics need to know about one object model.

    Attributes
    ----------
    points_m : (n, 3) float64
        Model vertices in metres (read-only).
    diameter_m : float
        Object diameter in metres (``models_info.json`` ``diameter`` / 1000).
    symmetries : (k, 4, 4) float64
        Symmetry transforms with the identity first
        (:func:`binsim.eval.symmetry.symmetry_transforms`), read-only.
    """

    points_m: np.ndarray
    diameter_m: float
    symmetries: np.ndarray

    def __post_init__(self):
        object.__setattr__(self, "points_m", read_only(as_points(self.points_m, "points_m")))
        object.__setattr__(self, "diameter_m", as_positive(self.diameter_m, "diameter_m"))
        object.__setattr__(self, "symmetries", read_only(as_symmetries(self.symmetries)))

    @property
    def symmetric(self):
        """bool: whether the model has a symmetry besides the identity."""
        return len(self.symmetries) > 1


def pose_errors(
    pose_est,
    pose_gt,
    model,
    K,
    *,
    depth_test_m=None,
    renderer=None,
    taus=VSD_TAUS,
    delta_m=VSD_DELTA_M,
):
    """Every error of one estimate against one GT pose of the same object.

    Parameters
    ----------
    pose_est, pose_gt : (4, 4) float64
        Estimated and GT model->camera poses (metres). A relative estimate
        ``T_aj`` is passed as ``binsim.eval.geometry.relative_to_absolute(T_aj, T_a_gt)``.
    model : EvalModel
        The object's points, diameter and symmetries.
    K : (3, 3) float64
        Intrinsic matrix of the evaluated image.
    depth_test_m : (H, W) float, optional
        Test depth in metres (0 = missing). Required for VSD.
    renderer : object with ``depth(pose, K, width, height)``, optional
        Depth renderer of this model, e.g.
        :class:`binsim.eval.raycast.RaycastDepthRenderer`. Required for VSD.
    taus : sequence of float, optional
        VSD tolerances as fractions of the diameter.
    delta_m : float, optional
        VSD visibility tolerance in metres.

    Returns
    -------
    PoseErrors
        ``vsd`` is None when neither ``depth_test_m`` nor ``renderer`` is given.
    """
    if (depth_test_m is None) != (renderer is None):
        raise ValueError(
            "`depth_test_m` and `renderer` must be given together (VSD) or both omitted; "
            f"got depth_test_m={'an array' if depth_test_m is not None else None}, renderer={renderer!r}"
        )
    syms = model.symmetries
    near = pose_error.spheres_overlap(pose_est, pose_gt, model.diameter_m)
    errors = dict(
        mssd_m=pose_error.mssd(pose_est, pose_gt, model.points_m, syms) if near else np.inf,
        mspd_px=pose_error.mspd(pose_est, pose_gt, model.points_m, syms, K),
        add_m=pose_error.add(pose_est, pose_gt, model.points_m) if near else np.inf,
        adi_m=pose_error.adi(pose_est, pose_gt, model.points_m) if near else np.inf,
        re_deg=pose_error.re_sym(pose_est, pose_gt, syms),
        te_m=pose_error.te_sym(pose_est, pose_gt, syms),
    )
    if renderer is not None:
        errors["vsd"] = _vsd_or_one(pose_est, pose_gt, model, K, depth_test_m, renderer, taus, delta_m)
    return PoseErrors(**errors)


def _vsd_or_one(pose_est, pose_gt, model, K, depth_test_m, renderer, taus, delta_m):
    """VSD per tau, or ones when the projected bounding spheres do not overlap."""
    taus = as_array(taus, "taus", (None,))
    if not pose_error.projected_spheres_overlap(pose_est, pose_gt, model.diameter_m):
        return np.ones(len(taus))
    depth_test = as_array(depth_test_m, "depth_test_m", (None, None))
    height, width = depth_test.shape
    return pose_error.vsd(
        renderer.depth(pose_est, K, width, height),
        renderer.depth(pose_gt, K, width, height),
        depth_test,
        K,
        diameter_m=model.diameter_m,
        taus=taus,
        delta_m=delta_m,
    )
