"""Sanity methods: ``oracle`` (ground-truth relative poses, AR = 1) and ``identity`` (T_aj = I)."""

from __future__ import annotations

import numpy as np

from binsim.methods.base import MethodInput, MethodOutput


class Oracle:
    """Returns T_aj = T_j inv(T_a) from the ground truth: every metric must be perfect.

    An instance whose GT pose is unknown (NaN: a predicted mask paired with no GT instance)
    gets no estimate."""

    name = "oracle"

    def estimate(self, problem: MethodInput) -> MethodOutput:
        if problem.gt_poses is None:
            raise ValueError("the oracle method needs ground-truth poses (MethodInput.gt_poses)")
        anchor_inv = np.linalg.inv(problem.gt_poses[problem.anchor])
        poses = {j: problem.gt_poses[j] @ anchor_inv for j in range(len(problem.masks))
                 if j != problem.anchor and np.all(np.isfinite(problem.gt_poses[j]))}
        return MethodOutput(poses=poses, confidence={j: 1.0 for j in poses})


class Identity:
    """Returns the identity for every instance: the floor any real method must beat."""

    name = "identity"

    def estimate(self, problem: MethodInput) -> MethodOutput:
        poses = {j: np.eye(4) for j in range(len(problem.masks)) if j != problem.anchor}
        return MethodOutput(poses=poses, confidence={j: 0.0 for j in poses})


def make_oracle(**options) -> Oracle:
    if options:
        raise TypeError(f"oracle takes no options; got {sorted(options)}")
    return Oracle()


def make_identity(**options) -> Identity:
    if options:
        raise TypeError(f"identity takes no options; got {sorted(options)}")
    return Identity()
