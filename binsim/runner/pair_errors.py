"""The errors of one anchor -> instance pair: a relative estimate scored as an absolute pose.

The estimate T_aj is composed with the anchor's GT pose, ``T_aj @ T_a_gt``, and scored against
``T_j_gt`` with every BOP error (:func:`binsim.eval.estimate_errors.pose_errors`; VSD with the
exact ray-cast renderer against the image's test depth).
"""

from __future__ import annotations

import numpy as np

from binsim.eval.estimate_errors import pose_errors
from binsim.eval.params import VSD_TAUS
from binsim.eval.target_errors import PoseErrors


def pair_errors(pose_rel: np.ndarray | None, obs, anchor: int, gt_id: int, model, *, vsd: bool) -> PoseErrors:
    """Errors of one relative estimate of pair (anchor, gt_id).

    Parameters
    ----------
    pose_rel : (4, 4) float64 or None
        The estimate T_aj (metres); None = no estimate (errors all inf).
    obs : binsim.bop.reader.Observation
        The image (GT poses, K, test depth).
    anchor, gt_id : int
        Indices into the image's GT instances.
    model : binsim.bop.models.DatasetModel
        The object's evaluation model and ray-cast renderer.
    vsd : bool
        Evaluate VSD.
    """
    if pose_rel is None:
        return PoseErrors.missing(n_taus=len(VSD_TAUS) if vsd else None)
    pose_abs = pose_rel @ obs.poses[anchor]
    extra = {"depth_test_m": obs.depth_m, "renderer": model.renderer} if vsd else {}
    return pose_errors(pose_abs, obs.poses[gt_id], model.eval_model, obs.K, **extra)
