"""``binsim.eval.correspondences``: precision, chance and ceiling on planted matches."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from binsim.eval.correspondences import covisibility_ceiling, pair_precision, right_targets, stage_precision


def _pose(rotvec, t):
    pose = np.eye(4)
    pose[:3, :3] = Rotation.from_rotvec(rotvec).as_matrix()
    pose[:3, 3] = t
    return pose


@pytest.fixture
def planted():
    """Anchor samples, j samples = the true counterparts of the first 6 anchor samples, shuffled."""
    rng = np.random.default_rng(0)
    model_pts = rng.uniform(-0.05, 0.05, (10, 3))
    pose_a, pose_j = _pose([0.1, 0.2, 0.3], [0.0, 0.0, 0.5]), _pose([-0.4, 0.1, 1.2], [0.1, 0.05, 0.6])
    samples_a = model_pts @ pose_a[:3, :3].T + pose_a[:3, 3]
    order = rng.permutation(6)
    samples_j = (model_pts[:6] @ pose_j[:3, :3].T + pose_j[:3, 3])[order]
    counterpart = {int(a): int(k) for k, a in enumerate(order)}  # anchor row -> row in samples_j
    return samples_a, samples_j, pose_a, pose_j, counterpart


def test_planted_matches_give_known_precision_chance_and_ceiling(planted):
    samples_a, samples_j, pose_a, pose_j, counterpart = planted
    right_pairs = [[a, counterpart[a]] for a in range(4)]
    wrong_pairs = [[a, (counterpart[a] + 1) % 6] for a in range(4)]
    stages = {"coarse": np.array(right_pairs[:1] + wrong_pairs[1:]), "sync": np.array(right_pairs)}
    figures, ceiling = pair_precision(samples_a, samples_j, stages, pose_a, pose_j, np.eye(4)[None], tol_m=1e-3)
    assert list(figures) == ["coarse", "sync"]
    assert figures["coarse"].precision == pytest.approx(0.25) and figures["sync"].precision == 1.0
    assert figures["sync"].chance == pytest.approx(1 / 6) and figures["sync"].matches == 4
    assert ceiling == pytest.approx(6 / 10)  # anchor samples 6..9 have no counterpart among j's


def test_a_symmetry_makes_the_mirrored_match_right():
    # two points mirrored by a 180 deg turn about the model z axis; the symmetry swaps them
    model_pts = np.array([[0.05, 0.0, 0.0], [-0.05, 0.0, 0.0]])
    pose_a, pose_j = _pose([0, 0, 0], [0, 0, 0.5]), _pose([0, 0, 0.7], [0.2, 0, 0.5])
    a = model_pts @ pose_a[:3, :3].T + pose_a[:3, 3]
    j = model_pts @ pose_j[:3, :3].T + pose_j[:3, 3]
    swapped = np.array([[0, 1], [1, 0]])
    assert stage_precision(right_targets(a, j, pose_a, pose_j, np.eye(4)[None], tol_m=1e-3), swapped).precision == 0.0
    syms = np.stack([np.eye(4), _pose([0, 0, np.pi], [0, 0, 0])])
    right = right_targets(a, j, pose_a, pose_j, syms, tol_m=1e-3)
    assert stage_precision(right, swapped).precision == 1.0 and covisibility_ceiling(right) == 1.0


def test_empty_stage_and_bad_indices():
    right = np.ones((3, 2), bool)
    empty = stage_precision(right, np.zeros((0, 2), int))
    assert empty.matches == 0 and np.isnan(empty.precision)
    with pytest.raises(ValueError, match=r"`pairs` column 1 must index 0..1"):
        stage_precision(right, np.array([[0, 2]]))
