"""Per-target error records: the data that scoring pools.

A *target* is one ground-truth instance to be found (BOP19: a valid GT pose;
binsim: the instance j of an anchor->j pair). Its record carries the errors of
the estimate assigned to it, or :meth:`PoseErrors.missing` when there is none
(a missing estimate is wrong at every threshold, as in bop_toolkit).
"""

from dataclasses import dataclass
from typing import Optional

import numpy as np

from binsim.eval._checks import as_array, as_positive, read_only


@dataclass(frozen=True)
class PoseErrors:
    """Errors of one estimated pose against one GT pose (raw, not normalised).

    Attributes
    ----------
    mssd_m : float
        MSSD in metres (inf when the bounding spheres do not overlap).
    mspd_px : float
        MSPD in pixels of the evaluated image (normalised to 640 px at scoring).
    add_m : float
        ADD in metres (inf when the bounding spheres do not overlap).
    adi_m : float
        ADI (ADD-S) in metres (inf when the bounding spheres do not overlap).
    re_deg : float
        Rotation error in degrees, minimised over symmetric GT poses.
    te_m : float
        Translation error in metres, minimised over symmetric GT poses.
    vsd : (n_taus,) float64 or None
        VSD error per tau (read-only), or None when VSD is not evaluated.
    estimated : bool
        False for a target without an estimate (all errors inf).
    """

    mssd_m: float
    mspd_px: float
    add_m: float
    adi_m: float
    re_deg: float
    te_m: float
    vsd: Optional[np.ndarray] = None
    estimated: bool = True

    def __post_init__(self):
        for name in ("mssd_m", "mspd_px", "add_m", "adi_m", "re_deg", "te_m"):
            value = float(getattr(self, name))
            if np.isnan(value) or value < 0:
                raise ValueError(f"`{name}` must be a number >= 0 (inf allowed); got {value!r}")
            object.__setattr__(self, name, value)
        if self.vsd is not None:
            vsd = np.asarray(self.vsd, dtype=np.float64)
            if vsd.ndim != 1 or np.isnan(vsd).any():
                raise ValueError(f"`vsd` must be a 1-D array of per-tau errors; got shape {vsd.shape}")
            object.__setattr__(self, "vsd", read_only(vsd))

    @classmethod
    def missing(cls, *, n_taus=None):
        """Errors of a target without an estimate: inf everywhere.

        Parameters
        ----------
        n_taus : int or None, optional
            Number of VSD taus; None when VSD is not evaluated.
        """
        vsd = None if n_taus is None else np.full(int(n_taus), np.inf)
        inf = np.inf
        return cls(inf, inf, inf, inf, inf, inf, vsd=vsd, estimated=False)


@dataclass(frozen=True)
class TargetErrors:
    """One scored target: identity, object facts, grouping labels and errors.

    Attributes
    ----------
    scene_id, im_id, obj_id : int
        BOP identifiers of the image and the object.
    gt_id : int
        Index of the target instance in the image's ``scene_gt`` list.
    errors : PoseErrors
        Errors of the estimate assigned to this target.
    diameter_m : float
        Object diameter in metres.
    im_width_px : int
        Width of the evaluated image in pixels (for the 640 / width MSPD factor).
    symmetric : bool
        Whether the object has symmetries (ADD(S) then uses ADI).
    difficulty : str or None, optional
        PRENCH difficulty bin ("easy", "medium", "hard") of the pair.
    inst_count : int or None, optional
        Number of instances in the image.
    """

    scene_id: int
    im_id: int
    obj_id: int
    gt_id: int
    errors: PoseErrors
    diameter_m: float
    im_width_px: int
    symmetric: bool
    difficulty: Optional[str] = None
    inst_count: Optional[int] = None

    def __post_init__(self):
        if not isinstance(self.errors, PoseErrors):
            raise ValueError(f"`errors` must be a PoseErrors; got {type(self.errors).__name__}")
        object.__setattr__(self, "diameter_m", as_positive(self.diameter_m, "diameter_m"))
        width = as_array(self.im_width_px, "im_width_px", (), dtype=np.float64)
        if width <= 0 or width != np.round(width):
            raise ValueError(f"`im_width_px` must be a positive integer; got {self.im_width_px!r}")
        object.__setattr__(self, "im_width_px", int(width))
        object.__setattr__(self, "symmetric", bool(self.symmetric))
