import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from prose.lift import lift_mask
from prose.hypothesis_pool import HypothesisPool
from prose.registration import inlier_mask, ransac, to_matrix
from prose.verification import (
    FrameView,
    pair_agreement,
    pair_score,
    photometric_agreement,
    principal_flips,
    surface_agreement,
    verified_ransac,
)


@pytest.fixture(scope="module")
def two_boxes(synth):
    poses = synth.random_poses(2, np.random.default_rng(3))
    scene = synth.render(poses)
    masks = np.stack([scene.ids == 1, scene.ids == 2])
    view = FrameView.from_masks(scene.depth, scene.K, masks)
    clouds = [lift_mask(scene.depth, scene.K, m).points[::7] for m in masks]
    return view, clouds, synth.relative(poses[0], poses[1]), poses


def test_frame_view_labels_are_the_mask_indices(two_boxes):
    view, _, _, _ = two_boxes
    assert set(np.unique(view.labels)) == {-1, 0, 1} and view.labels.dtype == np.int32


def _turned(T_true, anchor_pose, anchor_points):
    """T_true after a 90 deg turn about the anchor box's own z axis: a different silhouette."""
    box_axes = anchor_pose[:3, :3]
    turn = np.eye(4)
    turn[:3, :3] = box_axes @ Rotation.from_euler("z", 90, degrees=True).as_matrix() @ box_axes.T
    centre = anchor_points.mean(axis=0)
    return T_true @ to_matrix(np.eye(3), centre) @ turn @ to_matrix(np.eye(3), -centre)


def _apply(T, x):
    return x @ T[:3, :3].T + T[:3, 3]


def test_the_true_pose_is_explained_best(two_boxes):
    view, (a, b), T_true, poses = two_boxes
    shifted = to_matrix(np.eye(3), [0.0, 0.0, -0.02]) @ T_true  # 2 cm towards the camera
    hypotheses = np.stack([T_true, _turned(T_true, poses[0], a), shifted, to_matrix(np.eye(3), [0.015, 0, 0]) @ T_true])
    scores = pair_agreement(hypotheses, a, b, 0, 1, view, tolerance_m=0.004)
    # Only the faces both instances show can be confirmed: well below 2 even for the true pose.
    assert scores[0] > 0.3 and np.argmax(scores) == 0 and scores[1:].max() < scores[0] - 0.2, scores
    # Moved 2 cm towards the camera, the points float in free space: contradicted.
    assert surface_agreement(shifted[None], a, 1, view, 0.004)[0] < 0


def test_points_off_the_image_count_neither_way(two_boxes):
    view, (a, _), _, _ = two_boxes
    far = to_matrix(np.eye(3), [5.0, 0.0, 0.0])[None]
    assert surface_agreement(far, a, 1, view, 0.004)[0] == 0.0


def test_hypothesis_pool_keeps_distinct_poses_with_most_inliers():
    pool = HypothesisPool(2, centre=np.zeros(3), separation_m=0.01)
    near = to_matrix(Rotation.from_euler("z", 3, degrees=True).as_matrix(), [0.002, 0, 0])
    far = to_matrix(np.eye(3), [0.05, 0, 0])
    turned = to_matrix(Rotation.from_euler("z", 90, degrees=True).as_matrix(), [0, 0, 0])
    pool.offer(np.eye(4)[None], np.array([10]))
    pool.offer(near[None], np.array([12]))  # the same hypothesis with more inliers replaces it
    pool.offer(np.stack([far, turned]), np.array([5, 8]))  # turned comes first; far does not fit
    kept, counts = pool.poses()
    assert kept.shape == (2, 4, 4) and counts.tolist() == [12, 8]
    np.testing.assert_array_equal(kept[0], near)
    np.testing.assert_array_equal(kept[1], turned)


def _pool_by_the_rule(size, centre, separation_m, offers, min_cos=np.cos(np.radians(10.0))):
    """The pool's rule, one offer at a time in plain numpy: (kept poses, counts)."""
    kept_T, kept_moved, kept_counts = np.zeros((0, 4, 4)), np.zeros((0, 3)), np.zeros(0, dtype=np.int64)
    for T, inliers in offers:
        for k in np.argsort(-inliers, kind="stable"):
            if len(kept_counts) == size and inliers[k] <= kept_counts[-1]:
                break
            moved = T[k, :3, :3] @ centre + T[k, :3, 3]
            cos = (np.einsum("hij,ij->h", kept_T[:, :3, :3], T[k, :3, :3]) - 1.0) / 2.0
            same = np.flatnonzero((np.linalg.norm(kept_moved - moved, axis=1) < separation_m) & (cos > min_cos))
            if same.size:
                if inliers[k] > kept_counts[same[0]]:
                    kept_T[same[0]], kept_moved[same[0]], kept_counts[same[0]] = T[k], moved, inliers[k]
            else:
                kept_T = np.concatenate([kept_T, T[k][None]])
                kept_moved = np.concatenate([kept_moved, moved[None]])
                kept_counts = np.append(kept_counts, inliers[k])
            order = np.argsort(-kept_counts, kind="stable")[:size]
            kept_T, kept_moved, kept_counts = kept_T[order], kept_moved[order], kept_counts[order]
    return kept_T, kept_counts


def test_hypothesis_pool_keeps_what_its_rule_keeps():
    """Many batches of near-duplicate poses with tied counts: the compiled pool equals the rule applied offer by offer."""
    rng = np.random.default_rng(7)
    centre = np.array([0.0, 0.0, 0.6])
    base = Rotation.random(6, random_state=8).as_matrix()
    offers = []
    for _ in range(40):
        T = np.tile(np.eye(4), (50, 1, 1))
        T[:, :3, :3] = (Rotation.from_matrix(base[rng.integers(0, 6, 50)])
                        * Rotation.from_rotvec(rng.normal(scale=0.1, size=(50, 3)))).as_matrix()
        T[:, :3, 3] = rng.normal(scale=0.01, size=(50, 3))
        offers.append((T, rng.integers(0, 12, size=50)))
    for size in (1, 5, 16):
        pool = HypothesisPool(size, centre=centre, separation_m=0.01)
        for T, inliers in offers:
            pool.offer(T, inliers)
        kept, counts = pool.poses()
        want_T, want_counts = _pool_by_the_rule(size, centre, 0.01, offers)
        np.testing.assert_array_equal(counts, want_counts)
        np.testing.assert_allclose(kept, want_T, atol=0.0)


def test_verified_ransac_prefers_the_explained_pose_over_the_best_supported(two_boxes):
    view, (a, b), T_true, poses = two_boxes
    T_wrong = _turned(T_true, poses[0], a)
    rng = np.random.default_rng(0)
    src = a[rng.permutation(len(a))[:200]]
    dst = np.concatenate([
        _apply(T_true, src[:45]),  # right matches
        _apply(T_wrong, src[45:135]),  # a structured competitor with twice the support
        b[rng.integers(0, len(b), size=65)],  # random targets
    ]) + rng.normal(scale=0.0005, size=(200, 3))

    def verify(T):
        return pair_agreement(T, a, b, 0, 1, view, tolerance_m=0.004)

    plain = ransac(src, dst, rng=np.random.default_rng(1))
    chosen = verified_ransac(src, dst, verify, rng=np.random.default_rng(1))
    assert _offset_m(plain.T, T_wrong, a) < 0.005 and plain.n_inliers >= 85
    assert _offset_m(chosen.T, T_true, a) < 0.005 < _offset_m(T_wrong, T_true, a) / 4 and 40 <= chosen.n_inliers <= 55


def _offset_m(T, T_ref, points):
    """Largest distance between the points moved by T and by T_ref, metres."""
    return np.linalg.norm(_apply(T, points) - _apply(T_ref, points), axis=1).max()


def test_extra_sources_offer_a_pose_the_joined_matches_hide(two_boxes):
    view, (a, b), T_true, poses = two_boxes
    T_wrong = _turned(T_true, poses[0], a)
    rng = np.random.default_rng(3)
    src = a[rng.permutation(len(a))[:300]]
    noise = rng.normal(scale=0.0005, size=(300, 3))
    joined = np.concatenate([  # 3 % right: RANSAC on these alone does not find the pose
        _apply(T_true, src[:9]), _apply(T_wrong, src[9:99]), b[rng.integers(0, len(b), size=201)],
    ]) + noise
    modality = np.concatenate([_apply(T_true, src[:60]), b[rng.integers(0, len(b), size=40)]]) + noise[:100]

    def verify(T):
        return pair_agreement(T, a, b, 0, 1, view, tolerance_m=0.004)

    alone = verified_ransac(src, joined, verify, rng=np.random.default_rng(1))
    helped = verified_ransac(src, joined, verify, extra_sources=[(src[:100], modality)], rng=np.random.default_rng(1))
    assert _offset_m(alone.T, T_true, a) > 0.02
    assert _offset_m(helped.T, T_true, a) < 0.005 and helped.iterations > alone.iterations


@pytest.fixture(scope="module")
def twin_prints():
    """Two square patches of one random print side by side at 0.5 m, facing the camera.

    Returns the view (with the image), the true pose of patch 0 onto patch 1 (a shift of
    160 px = 0.16 m) and that pose after a half-turn about the optical axis through patch 0's
    centre: the same footprint and depth, the print upside down.
    """
    from scipy.ndimage import gaussian_filter

    K = np.array([[500.0, 0.0, 160.0], [0.0, 500.0, 120.0], [0.0, 0.0, 1.0]])
    rng = np.random.default_rng(5)
    texture = gaussian_filter(rng.normal(size=(80, 80)), 2.0)
    texture = np.clip(128 + 60 * texture / texture.std(), 0, 255).astype(np.uint8)
    image = np.zeros((240, 320), np.uint8)
    depth = np.zeros((240, 320), np.float32)
    masks = np.zeros((2, 240, 320), bool)
    for i, u0 in enumerate((40, 200)):
        image[80:160, u0:u0 + 80] = texture
        depth[80:160, u0:u0 + 80] = 0.5
        masks[i, 80:160, u0:u0 + 80] = True
    view = FrameView.from_masks(depth, K, masks, image=np.repeat(image[..., None], 3, axis=2))
    T_true = to_matrix(np.eye(3), [0.16, 0.0, 0.0])
    centre = np.array([(79.5 - 160) * 0.5 / 500, (119.5 - 120) * 0.5 / 500, 0.5])
    half_turn = Rotation.from_euler("z", 180, degrees=True).as_matrix()
    T_turned = T_true @ to_matrix(np.eye(3), centre) @ to_matrix(half_turn, [0, 0, 0]) @ to_matrix(np.eye(3), -centre)
    points = [lift_mask(depth, K, m).points for m in masks]
    return view, T_true, T_turned, points


def test_photometric_agreement_tells_apart_poses_the_depth_explains_alike(twin_prints):
    view, T_true, T_turned, (a, b) = twin_prints
    hypotheses = np.stack([T_true, T_turned])
    depth_only = pair_agreement(hypotheses, a, b, 0, 1, view, tolerance_m=0.004)
    assert depth_only[0] > 1.9 and depth_only[1] > 1.9, depth_only  # both put the patch on the patch
    ncc = photometric_agreement(hypotheses, 0, 1, view.smoothed(1.0), tolerance_m=0.004)
    assert ncc[0] > 0.95 and abs(ncc[1]) < 0.3, ncc
    scores = pair_score(hypotheses, a, b, 0, 1, view.smoothed(1.0), 0.004, photometric_weight=1.0)
    assert scores[0] > scores[1] + 0.5, scores


def test_photometric_gate_drops_the_image_when_no_pose_makes_the_instances_look_alike(twin_prints):
    view, T_true, T_turned, (a, b) = twin_prints
    smoothed = view.smoothed(1.0)
    depth_only = pair_agreement(np.stack([T_true, T_turned]), a, b, 0, 1, view, tolerance_m=0.004)
    gated = dict(photometric_weight=1.0, photometric_gate=0.9)
    # with the true pose among the candidates the gate opens; with the turned copy alone it stays shut
    both = pair_score(np.stack([T_true, T_turned]), a, b, 0, 1, smoothed, 0.004, **gated)
    assert both[0] > both[1] + 0.5, both
    turned_only = pair_score(T_turned[None], a, b, 0, 1, smoothed, 0.004, **gated)
    np.testing.assert_array_equal(turned_only, depth_only[1:])


def test_without_a_gate_the_image_always_counts_even_against_every_pose(twin_prints):
    view, T_true, _, (a, b) = twin_prints
    smoothed = view.smoothed(1.0)
    gray = smoothed.gray.copy()
    gray[:, 160:] = 255.0 - gray[:, 160:]  # patch 1 in negative: the true pose now anti-correlates
    negative = dataclasses.replace(smoothed, gray=gray)
    ncc = 0.5 * (photometric_agreement(T_true[None], 0, 1, negative, 0.004)
                 + photometric_agreement(np.linalg.inv(T_true)[None], 1, 0, negative, 0.004))
    assert ncc[0] < -0.95, ncc
    depth_only = pair_agreement(T_true[None], a, b, 0, 1, view, tolerance_m=0.004)
    scores = pair_score(T_true[None], a, b, 0, 1, negative, 0.004, photometric_weight=1.0, photometric_gate=0.0)
    np.testing.assert_allclose(scores, depth_only + ncc)


@pytest.mark.parametrize("gate", [0.0, 0.9, 1.5])  # 1.5: the gate stays shut
def test_pair_score_best_only_keeps_the_best_and_skips_what_cannot_reach_it(twin_prints, gate):
    view, T_true, T_turned, (a, b) = twin_prints
    rng = np.random.default_rng(8)
    shifts = [to_matrix(Rotation.from_rotvec(rng.normal(0, 0.05, 3)).as_matrix(), rng.normal(0, 0.01, 3)) for _ in range(70)]
    hypotheses = np.stack([s @ T for s in shifts for T in (T_true, T_turned)][:139] + [T_true])
    smoothed = view.smoothed(1.0)
    options = dict(photometric_weight=0.5, photometric_gate=gate)
    full = pair_score(hypotheses, a, b, 0, 1, smoothed, 0.004, **options)
    best = pair_score(hypotheses, a, b, 0, 1, smoothed, 0.004, **options, best_only=True)
    assert np.argmax(best) == np.argmax(full) and best.max() == full.max()
    scored = np.isfinite(best)
    np.testing.assert_array_equal(best[scored], full[scored])
    assert scored.all() if gate > 1 else not scored.all()


def test_photometric_agreement_is_zero_where_nothing_is_covisible(twin_prints):
    view, T_true, _, _ = twin_prints
    far = to_matrix(np.eye(3), [5.0, 0.0, 0.0])[None]
    wrong_depth = to_matrix(np.eye(3), [0.0, 0.0, 0.05])[None] @ T_true  # 5 cm behind the patch
    assert photometric_agreement(far, 0, 1, view, 0.004)[0] == 0.0
    assert photometric_agreement(wrong_depth, 0, 1, view, 0.004)[0] == 0.0


def test_photometric_agreement_needs_the_image(two_boxes):
    view, (a, b), T_true, _ = two_boxes
    bare = FrameView(depth_m=view.depth_m, K=view.K, labels=view.labels)
    with pytest.raises(ValueError, match="image"):
        photometric_agreement(T_true[None], 0, 1, bare, 0.004)
    with pytest.raises(ValueError, match="image"):
        bare.smoothed(2.0)
    with pytest.raises(ValueError, match="image"):
        pair_score(T_true[None], a, b, 0, 1, bare, 0.004, photometric_weight=1.0)


def _matches_of_the_turned_box(two_boxes):
    """150 matches that all support the anchor box turned 90 deg (``_turned``): (src, dst, T_wrong)."""
    _, (a, _), T_true, poses = two_boxes
    T_wrong = _turned(T_true, poses[0], a)
    rng = np.random.default_rng(4)
    src = a[rng.permutation(len(a))[:150]]
    return src, _apply(T_wrong, src) + rng.normal(scale=0.0005, size=src.shape), T_wrong


def test_verified_ransac_scores_and_returns_the_refined_candidates(two_boxes):
    """With ``refine``, every candidate is moved before it is scored, and the chosen one is not refitted."""
    view, (a, b), T_true, poses = two_boxes
    src, dst, T_wrong = _matches_of_the_turned_box(two_boxes)
    seen = []

    def verify(T):
        seen.append(T.copy())
        return pair_agreement(T, a, b, 0, 1, view, tolerance_m=0.004)

    def refine(T):
        return np.broadcast_to(T_true, T.shape).copy()  # a refinement that always finds the truth

    plain = verified_ransac(src, dst, verify, rng=np.random.default_rng(1))
    refined = verified_ransac(src, dst, verify, refine=refine, rng=np.random.default_rng(1))
    assert _offset_m(plain.T, T_wrong, a) < 0.005
    np.testing.assert_array_equal(refined.T, T_true)
    np.testing.assert_array_equal(seen[-1], np.broadcast_to(T_true, seen[-1].shape))
    np.testing.assert_array_equal(refined.inliers, inlier_mask(T_true, src, dst, 0.005))


def test_principal_flips_turn_a_box_onto_itself():
    rng = np.random.default_rng(6)
    R = Rotation.random(random_state=6).as_matrix()
    centre = np.array([0.05, -0.02, 0.6])
    box = rng.uniform(-1, 1, size=(3000, 3)) * [0.05, 0.03, 0.01]  # three distinct extents
    points = box @ R.T + centre
    T = np.stack([np.eye(4), to_matrix(np.eye(3), [0.01, 0.0, 0.0])])
    turned = principal_flips(T, points)
    assert turned.shape == (6, 4, 4)
    np.testing.assert_allclose(np.linalg.det(turned[:, :3, :3]), 1.0, atol=1e-9)
    from scipy.spatial import cKDTree
    tree = cKDTree(points)
    for F in turned[[0, 2, 4]]:  # the identity's three turns: the box onto itself, about its centre
        assert np.median(tree.query(_apply(F, points))[0]) < 0.002
        np.testing.assert_allclose(F @ F, np.eye(4), atol=1e-9)
        assert not np.allclose(F[:3, :3], np.eye(3))
    np.testing.assert_allclose(turned[1], turned[0] @ T[1], atol=1e-12)  # F_k T, hypothesis by hypothesis


def test_verified_ransac_scores_the_expanded_candidates(two_boxes):
    view, (a, b), T_true, _ = two_boxes
    src, dst, _ = _matches_of_the_turned_box(two_boxes)
    offered = []

    def expand(T):
        offered.append(len(T))
        return T_true[None]

    def verify(T):
        return pair_agreement(T, a, b, 0, 1, view, tolerance_m=0.004)

    chosen = verified_ransac(src, dst, verify, expand=expand, expand_count=2, rng=np.random.default_rng(1))
    assert offered == [2] and _offset_m(chosen.T, T_true, a) < 0.005
