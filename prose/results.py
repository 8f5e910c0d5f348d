"""What PROSE returns: relative poses, failures, the frame's features and the diagnostics.

Instance ids are 0-based indices into the observation's mask stack (for an id map: the
map value - 1; for the CLI on BOP data: the index into the image's ``scene_gt.json``
list). A relative pose ``T`` of instance j maps anchor points to instance j in the
camera frame, ``X_j ≈ T X_a`` (4x4 float64, metres).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .config import ProseConfig
from .sync import SyncResult
from .verification import FrameView


@dataclass(frozen=True)
class RelativePose:
    """Estimated pose of one instance relative to the anchor.

    Attributes
    ----------
    instance : int
        0-based instance index.
    T : (4, 4) float64
        Anchor -> instance in the camera frame (metres), ``X_j ≈ T X_a``.
    inliers : int
        RANSAC inlier correspondences (of the RANSAC pose, before the optional ICP).
    correspondences : int
        Correspondences given to RANSAC.
    confidence : float
        Inlier ratio ``inliers / correspondences`` in [0, 1] (a score, not a probability).
    """

    instance: int
    T: np.ndarray
    inliers: int
    correspondences: int
    confidence: float


@dataclass(frozen=True)
class Failure:
    """An instance without an estimate, and why."""

    instance: int
    reason: str


@dataclass(frozen=True)
class Diagnostics:
    """Intermediate results, for plots and studies (indices refer to the samples).

    Attributes
    ----------
    instances : tuple of int
        Instances that entered matching, in the block order of the synchroniser.
    samples : dict of int -> (W_i, 3) float64
        Farthest-point samples per instance, metres.
    sample_pixels : dict of int -> (W_i, 2) float64
        Their pixels (u, v).
    features : dict of int -> (W_i, F) float32
        Fused, row-normalised features of the samples.
    coarse : dict of int -> Correspondences
        Pi^0 from the anchor to each instance (nearest neighbours in feature space).
    refined : dict of int -> Correspondences
        Pi from the anchor to each instance after synchronisation, read out by the row
        argmax (empty when sync is off).
    modality_matches : dict of int -> dict of str -> Correspondences
        Nearest-neighbour matches from the anchor to each instance per single modality
        ("appearance", "geometry"; fused mode only), to show what each modality contributes.
    registration_input : dict of int -> Correspondences
        What registration received per instance (``refined``, or ``coarse`` without sync; with
        ``match_union`` joined by the single-modality matches). A joined pair keeps the score of
        the first set that holds it, so scores may mix C* entries and cosine similarities.
    registration_inliers : dict of int -> Correspondences
        The inliers of the final pose among ``registration_input``.
    crop_angles_rad : dict of int -> float
        In-plane crop rotation chosen per instance (0 for the anchor and without search).
    sync : SyncResult or None
        The synchroniser's output (query any pair with ``sync.correspondences(bi, bj)``,
        block indices = positions in ``instances``).
    ransac_iterations : dict of int -> int
        Hypotheses evaluated per instance (direct registration with the anchor), summed over
        the RANSAC runs on the input and on each further hypothesis source (``hypothesis_sources``).
    """

    instances: tuple[int, ...] = ()
    samples: dict = field(default_factory=dict)
    sample_pixels: dict = field(default_factory=dict)
    features: dict = field(default_factory=dict)
    coarse: dict = field(default_factory=dict)
    refined: dict = field(default_factory=dict)
    sync: SyncResult | None = None
    ransac_iterations: dict = field(default_factory=dict)
    modality_matches: dict = field(default_factory=dict)
    registration_input: dict = field(default_factory=dict)
    registration_inliers: dict = field(default_factory=dict)
    crop_angles_rad: dict = field(default_factory=dict)


@dataclass(frozen=True)
class PresyncMatches:
    """The matches PROSE makes before synchronisation (Sec. 3.2), from the features alone: what
    every variant with the same features shares, with sync or without
    (:func:`prose.backend.presync_matches`).

    Attributes
    ----------
    anchor : int
        Key of the anchor instance.
    coarse : dict of int -> Correspondences
        Pi^0: nearest neighbours from the anchor's samples to instance j's, per other instance j.
    modality : dict of int -> dict of str -> Correspondences
        The same in each single modality (fused mode; empty mappings otherwise).
    seconds : float
        Time these matches took.
    """

    anchor: int
    coarse: dict
    modality: dict
    seconds: float


@dataclass(frozen=True)
class FrameFeatures:
    """Everything PROSE computes before matching, for one frame.

    Attributes
    ----------
    anchor : int
        0-based index of the anchor instance.
    samples : dict of int -> (W_i, 3) float64
        Farthest-point samples of every usable instance, metres.
    sample_pixels : dict of int -> (W_i, 2) float64
        Their pixels (u, v).
    clouds : dict of int -> (n_i, 3) float64
        Full instance clouds, metres.
    features : dict of int -> (W_i, F) float32
        Fused (or single-modality) unit features of the samples.
    modality_features : dict of str -> dict of int -> (W_i, D) float32
        Each modality alone (fused mode only; for diagnostics).
    crop_angles_rad : dict of int -> float
        Crop rotation chosen per instance.
    view : FrameView
        Depth, K and instance labels of the frame (for ``verification = "view"``).
    failed : tuple of Failure
        Instances without enough depth.
    timings : dict of str -> float
        Seconds: lift, sampling, appearance, geometry, fusion, features_total.
    """

    anchor: int
    samples: dict
    sample_pixels: dict
    clouds: dict
    features: dict
    modality_features: dict
    crop_angles_rad: dict
    view: FrameView
    failed: tuple
    timings: dict


@dataclass(frozen=True)
class Estimate:
    """Output of :func:`prose.pipeline.estimate`.

    Attributes
    ----------
    anchor : int
        0-based index of the anchor instance.
    poses : tuple of RelativePose
        One per estimated instance (anchor excluded), by increasing instance index.
    failed : tuple of Failure
        Instances without an estimate.
    timings : dict of str -> float
        Seconds per stage: lift, sampling, appearance, geometry, fusion, matching, sync,
        registration (incl. ICP when enabled), total.
    diagnostics : Diagnostics
    """

    anchor: int
    poses: tuple[RelativePose, ...]
    failed: tuple[Failure, ...]
    timings: dict
    diagnostics: Diagnostics

    def pose(self, instance: int) -> np.ndarray:
        """The 4x4 anchor -> ``instance`` pose (identity for the anchor itself)."""
        if instance == self.anchor:
            return np.eye(4)
        for p in self.poses:
            if p.instance == instance:
                return p.T
        raise KeyError(f"instance {instance} has no estimate; estimated: {[p.instance for p in self.poses]}")

    def to_dict(self, config: ProseConfig | None = None) -> dict:
        """The stable JSON form (see the README of the CLI, :mod:`prose.cli`)."""
        return {
            "anchor": self.anchor,
            "poses": [
                {"instance": p.instance, "T": p.T.tolist(), "inliers": p.inliers, "confidence": p.confidence}
                for p in self.poses
            ],
            "failed": [{"instance": f.instance, "reason": f.reason} for f in self.failed],
            "timings_s": dict(self.timings),
            "config": config.to_dict() if config is not None else {},
        }
