"""BOP pose-error metrics, BOP19 scoring and PRENCH annotation, headless on CPU.

Pure functions over arrays (SI units, ``(4, 4)`` model->camera poses); no file
access. Modules:

- :mod:`~binsim.eval.params` - BOP19 thresholds, tolerances and PRENCH bins, as data
- :mod:`~binsim.eval.geometry` - transforms, projection, relative -> absolute poses
- :mod:`~binsim.eval.symmetry` - discretised symmetry transforms (bop_toolkit rule)
- :mod:`~binsim.eval.pose_error` - VSD, MSSD, MSPD, ADD, ADI, ADD(S), RE, TE
- :mod:`~binsim.eval.raycast` - exact depth rendering for VSD (Open3D ray casting)
- :mod:`~binsim.eval.estimate_errors` - all errors of one estimate, with bop_toolkit's shortcuts
- :mod:`~binsim.eval.correspondences` - precision of a method's matches against the GT
- :mod:`~binsim.eval.target_errors` - one target's errors (PoseErrors, TargetErrors)
- :mod:`~binsim.eval.matching` - BOP19 greedy matching for unlabelled instances
- :mod:`~binsim.eval.scoring` - recall, AR, ADD(S) accuracy, RE/TE statistics, groups
- :mod:`~binsim.eval.prench` - PRENCH anchor, overlap and difficulty
"""

from binsim.eval.estimate_errors import EvalModel, pose_errors
from binsim.eval.geometry import relative_to_absolute
from binsim.eval.matching import greedy_match, match_correct, valid_gt_mask
from binsim.eval.pose_error import add, add_s, adi, mspd, mssd, re, re_sym, te, te_sym, vsd
from binsim.eval.prench import PrenchAnnotation, annotate, sample_surface
from binsim.eval.raycast import RaycastDepthRenderer
from binsim.eval.target_errors import PoseErrors, TargetErrors
from binsim.eval.scoring import Summary, instance_count_bin, summarize, summarize_by
from binsim.eval.symmetry import symmetry_transforms

__all__ = [
    "EvalModel",
    "PoseErrors",
    "PrenchAnnotation",
    "RaycastDepthRenderer",
    "Summary",
    "TargetErrors",
    "add",
    "add_s",
    "adi",
    "annotate",
    "greedy_match",
    "instance_count_bin",
    "match_correct",
    "mspd",
    "mssd",
    "pose_errors",
    "re",
    "re_sym",
    "relative_to_absolute",
    "sample_surface",
    "summarize",
    "summarize_by",
    "symmetry_transforms",
    "te",
    "te_sym",
    "valid_gt_mask",
    "vsd",
]
