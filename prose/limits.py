"""Sizes prose accepts, in one place: instances per frame and the ranges of the count options of
:class:`prose.config.ProseConfig`, checked when a frame or a config is built.

The maxima bound the work and memory of one call; they are far above the paper's settings and
binsim's scenes (at most 200 instances too). Features cost grows with the instances and the
samples, registration with the pairs (instances - 1), the synchroniser with all samples
together; the ``prose`` command prints a line as each stage starts from
:data:`PROGRESS_INSTANCES` instances on.
"""

from __future__ import annotations

#: Most instances in one frame (masks of an :class:`prose.observation.Observation`).
MAX_INSTANCES = 200
#: From this many instances, ``prose estimate`` prints a line as each stage starts.
PROGRESS_INSTANCES = 20

#: (minimum, maximum) of each integer count option of ``ProseConfig``.
COUNT_LIMITS: dict[str, tuple[int, int]] = {
    "n_samples": (3, 4096),
    "crop_size": (14, 1022),
    "vit_batch_size": (1, 256),
    "fpfh_normal_max_nn": (3, 10_000),
    "fpfh_feature_max_nn": (3, 10_000),
    "appearance_rotations": (1, 36),
    "min_points": (3, 1_000_000),
    "sync_iterations": (1, 10_000),
    "ransac_iterations": (1, 10_000_000),
    "ransac_batch_size": (1, 100_000),
    "verification_hypotheses": (1, 10_000),
    "verification_refine_iterations": (0, 1_000),
    "verification_refine_full_iterations": (0, 1_000),
    "verification_flips": (0, 64),
    "icp_iterations": (1, 1_000),
}
