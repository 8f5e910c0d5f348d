import numpy as np
from scipy.spatial.transform import Rotation

from prose.registration import to_matrix
from prose.relay import choose_relays, relayed_poses


def _poses(n, seed=0):
    """Camera-frame poses of n copies (model -> camera), metres."""
    rng = np.random.default_rng(seed)
    return [to_matrix(Rotation.random(random_state=rng).as_matrix(), rng.uniform(-0.1, 0.1, 3) + [0, 0, 0.6])
            for _ in range(n)]


def _truth(poses):
    """The true relative pose c -> j (X_j = T X_c) of every ordered pair."""
    return lambda c, j: poses[j] @ np.linalg.inv(poses[c])


def _registered(truth, score=1.0):
    """A planted registration: the true pose c -> j with the given view score."""
    return lambda c, j: (truth(c, j), score)


def test_choose_relays_most_confident_first_without_the_instance():
    confidence = {1: 0.2, 2: 0.9, 3: 0.9, 4: 0.5}
    assert choose_relays(confidence, 3, 2) == [2, 4]
    assert choose_relays(confidence, 1, 5) == [2, 3, 4]


def test_a_path_is_as_strong_as_its_weakest_step():
    poses = _poses(3, seed=3)
    truth = _truth(poses)
    direct = {1: truth(0, 1), 2: truth(0, 2) @ to_matrix(np.eye(3), [0.03, 0, 0])}
    # 2's direct pose is wrong but scored 0.5; the path through 1 is right at both steps, yet
    # 1's own pose scores only 0.6, or the step 1 -> 2 only 0.6: not enough above 0.5 (margin
    # 0.2), so 2 stays direct.
    chosen = relayed_poses(direct, {1: 0.6, 2: 0.5}, _registered(truth), relays=1)
    assert chosen[2][1] is None
    chosen = relayed_poses(direct, {1: 0.9, 2: 0.5}, _registered(truth, 0.6), relays=1)
    assert chosen[2][1] is None
    chosen = relayed_poses(direct, {1: 0.8, 2: 0.5}, _registered(truth), relays=1)
    assert chosen[2][1] == 1
    np.testing.assert_allclose(chosen[2][0], truth(0, 2), atol=1e-9)


def test_a_pose_missed_directly_comes_through_a_well_posed_relay():
    poses = _poses(4, seed=1)
    truth = _truth(poses)
    turned = to_matrix(Rotation.from_euler("z", 180, degrees=True).as_matrix(), [0, 0, 0])
    # instances 1 and 2 are posed right directly, 3 wrongly (a turned copy)
    direct = {1: truth(0, 1), 2: truth(0, 2), 3: turned @ truth(0, 3)}
    confidence = {1: 0.9, 2: 0.8, 3: 0.1}
    calls = []

    def register(c, j):
        calls.append((c, j))
        return truth(c, j), 1.0

    chosen = relayed_poses(direct, confidence, register, relays=2)
    np.testing.assert_allclose(chosen[3][0], truth(0, 3), atol=1e-9)
    assert chosen[3][1] == 1
    for j in (1, 2):  # right direct poses stay: their paths are no stronger
        np.testing.assert_array_equal(chosen[j][0], direct[j])
        assert chosen[j][1] is None
    pairs = {frozenset(p) for p in calls}
    assert len(calls) == len(pairs) == 3  # each pair registered once, reused inverted


def test_unregistrable_relays_leave_the_direct_pose():
    poses = _poses(3, seed=2)
    truth = _truth(poses)
    direct = {1: truth(0, 1) @ to_matrix(np.eye(3), [0.02, 0, 0]), 2: truth(0, 2)}
    chosen = relayed_poses(direct, {1: 0.5, 2: 0.5}, lambda c, j: None, relays=1)
    for j in direct:
        np.testing.assert_array_equal(chosen[j][0], direct[j])
        assert chosen[j][1] is None
