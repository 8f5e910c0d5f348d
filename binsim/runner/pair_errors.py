"""The errors of one anchor -> instance pair: a relative estimate scored as an absolute pose.

The estimate T_aj is composed with the anchor's GT pose, ``T_aj @ T_a_gt``, and scored against
``T_j_gt`` with every BOP error (:func:`binsim.eval.estimate_errors.pose_errors`; VSD with the
exact ray-cast renderer against the image's test depth). When the method declared its matches
(``samples`` / ``matches``, :mod:`binsim.methods.base`), each stage's correspondence precision
is scored too (:mod:`binsim.eval.correspondences`, tolerance
:data:`binsim.eval.params.CORRESPONDENCE_TOL_DIAMETER_FRACTION` of the diameter).
"""

from __future__ import annotations

import numpy as np

from binsim.eval.correspondences import StagePrecision, pair_precision
from binsim.eval.estimate_errors import pose_errors
from binsim.eval.params import CORRESPONDENCE_TOL_DIAMETER_FRACTION, VSD_TAUS
from binsim.eval.target_errors import PoseErrors
from binsim.methods.base import MethodOutput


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


def pair_correspondences(output: MethodOutput, j: int, anchor_index: int, pose_anchor: np.ndarray,
                         pose_j: np.ndarray, model) -> tuple[dict[str, StagePrecision], float | None]:
    """Per-stage precision of the method's matches anchor -> j, and the co-visibility ceiling.

    Parameters
    ----------
    output : MethodOutput
        The method's validated output (indices into the problem's instances).
    j, anchor_index : int
        Problem indices of the instance and the anchor.
    pose_anchor, pose_j : (4, 4) float64
        Their GT model->camera poses, metres.
    model : binsim.bop.models.DatasetModel

    Returns
    -------
    ({}, None) when the method declares no matches for j.
    """
    stages = output.matches.get(j)
    if not stages:
        return {}, None
    return pair_precision(
        output.samples[anchor_index], output.samples[j], stages, pose_anchor, pose_j, model.eval_model.symmetries,
        tol_m=CORRESPONDENCE_TOL_DIAMETER_FRACTION * model.diameter_m,
    )
