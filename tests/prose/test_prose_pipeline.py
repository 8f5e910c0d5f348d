import dataclasses
import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import prose
import prose.backend
from prose.config import PAPER_SETTINGS
from prose.features.geometry import object_size
from prose.features.vit_model import ModelNotFoundError, default_vit
from prose.features.fuse import l2_normalise
from prose.icp import icp_batch
from prose.onnx_session import INTRA_OP_THREADS
from prose.plugin import make_prose
from prose.registration import to_matrix
from prose.sampling import farthest_point_sampling


def _object(n=300, seed=0):
    """A curved, bumpy 6 cm shell: model points (n, 3), metres."""
    rng = np.random.default_rng(seed)
    theta, h = rng.uniform(0, 1.6 * np.pi, n), rng.uniform(-0.03, 0.03, n)
    r = 0.025 + 0.004 * np.sin(3 * theta) * np.cos(60 * h)
    return np.column_stack([r * np.cos(theta), r * np.sin(theta), h])


def _descriptor(index, rng, noise):
    """A fixed random descriptor per model point (by index) plus per-observation noise."""
    base = np.random.default_rng(123).normal(size=(300, 48))[index]
    return l2_normalise((base + rng.normal(scale=noise, size=base.shape)).astype(np.float32))


def _featured_instances(n_inst=4, *, seed=0, W=300, point_noise=0.0002, feature_noise=0.8):
    """Rigidly moved, noisy, partially cropped (80%) copies of one cloud with per-point features.

    W >= the points per copy, so FPS keeps every point and matches can be exact up to noise.
    """
    rng = np.random.default_rng(seed)
    model = _object(seed=seed)
    poses, samples, features = [], {}, {}
    for i in range(n_inst):
        T = to_matrix(Rotation.random(random_state=rng).as_matrix(), [0.1 * i - 0.2, 0.02 * i, 0.6])
        direction = rng.normal(size=3)
        keep = model @ direction / np.linalg.norm(direction) < np.quantile(model @ direction / np.linalg.norm(direction), 0.8)
        index = np.flatnonzero(keep)
        part = model[index]  # partially cropped copy
        pts = part @ T[:3, :3].T + T[:3, 3] + rng.normal(scale=point_noise, size=part.shape)
        pick = farthest_point_sampling(pts, W)
        poses.append(T)
        samples[i] = pts[pick]
        features[i] = _descriptor(index[pick], rng, feature_noise)
    return poses, samples, features


@pytest.mark.parametrize("options", [
    dict(sync=False), dict(sync_solver="spectral"), dict(sync_solver="sparse", sync_rank=600)])
def test_relative_poses_recovered_within_1deg_1mm(options, synth):
    poses, samples, features = _featured_instances()
    config = prose.ProseConfig(n_samples=300, verification="inliers", **options)
    sync = config.sync
    est = prose.relative_poses(samples, features, 0, config)
    assert est.anchor == 0 and [p.instance for p in est.poses] == [1, 2, 3] and not est.failed
    for p in est.poses:
        re, te = synth.pose_error(p.T, poses[0], poses[p.instance])
        assert re < 1.0 and te < 0.001, (p.instance, re, te)
        assert p.inliers > 50 and 0 < p.confidence <= 1 and p.correspondences >= p.inliers
    assert set(est.timings) == {"matching", "sync", "registration"}
    assert (est.diagnostics.sync is not None) == sync and bool(est.diagnostics.refined) == sync


def _scene(synth, n=4, seed=0):
    scene = synth.render(synth.random_poses(n, np.random.default_rng(seed)))
    return scene, prose.Observation(image=scene.image, depth=scene.depth, K=scene.K, masks=scene.ids)


@pytest.fixture(scope="module")
def tiny_vit_path(tmp_path_factory, tiny_models):
    return str(tiny_models.tiny_vit(tmp_path_factory.mktemp("vit") / "vit.onnx", channels=16))


def _fast_config(vit, **kw):
    return prose.ProseConfig(vit_model=vit, n_samples=120, crop_size=56, **kw)


def test_estimate_end_to_end_is_deterministic_and_complete(synth, tiny_vit_path):
    scene, obs = _scene(synth)
    config = _fast_config(tiny_vit_path)
    a, b = prose.estimate(obs, config), prose.estimate(obs, config)
    assert a.anchor == int(np.argmax(obs.visible_pixels()))
    assert [p.instance for p in a.poses] == [i for i in range(4) if i != a.anchor]
    for pa, pb in zip(a.poses, b.poses):
        np.testing.assert_array_equal(pa.T, pb.T)
        assert (pa.inliers, pa.confidence) == (pb.inliers, pb.confidence)
        np.testing.assert_allclose(pa.T[:3, :3] @ pa.T[:3, :3].T, np.eye(3), atol=1e-9)
    assert set(a.timings) == {
        "lift", "sampling", "appearance", "geometry", "fusion", "matching", "sync", "registration", "total"
    }
    d = a.diagnostics
    assert d.instances == (0, 1, 2, 3) and d.samples[0].shape == (120, 3) and d.sample_pixels[0].shape == (120, 2)
    assert d.features[0].shape == (120, 16 + 33) and set(d.coarse) == set(d.refined) == {p.instance for p in a.poses}
    np.testing.assert_array_equal(a.pose(a.anchor), np.eye(4))
    payload = json.loads(json.dumps(a.to_dict(config)))
    assert payload["anchor"] == a.anchor and payload["config"]["alpha"] == 0.2
    assert {"instance", "T", "inliers", "confidence"} == set(payload["poses"][0])


def test_estimate_does_not_depend_on_the_thread_count(synth):
    """The default ViT and FPFH at 1 and 2 onnxruntime threads, and the synchroniser at 1 and 2
    threads: the same feature bits, C* and poses, so the count (``ProseEstimator(threads=)``,
    chosen per run) is no setting of the results."""
    config = prose.ProseConfig(n_samples=120)
    try:
        default_vit(config.vit_block)
    except ModelNotFoundError as err:
        pytest.skip(f"default ViT not installed: {err}")
    _, obs = _scene(synth, n=3)
    estimators = [prose.ProseEstimator(config, threads=t) for t in (1, 2)]
    one, two = (e.frame_features(obs) for e in estimators)
    assert estimators[1].appearance_model()._session.get_session_options().intra_op_num_threads == 2
    assert one.features.keys() == two.features.keys() and set(one.modality_features) == {"appearance", "geometry"}
    for i in one.features:
        assert one.features[i].tobytes() == two.features[i].tobytes(), i
        for name, by_instance in one.modality_features.items():
            assert by_instance[i].tobytes() == two.modality_features[name][i].tobytes(), (name, i)
    a, b = (e.estimate_from_features(one) for e in estimators)  # the default, spectral sync
    np.testing.assert_array_equal(a.diagnostics.sync.U, b.diagnostics.sync.U)
    assert [(p.instance, p.T.tobytes(), p.inliers) for p in a.poses] == [(p.instance, p.T.tobytes(), p.inliers) for p in b.poses]
    sparse = dataclasses.replace(config, sync_solver="sparse")  # MatchALS, V = 360: two row chunks, one per thread
    a, b = (prose.ProseEstimator(sparse, threads=t).estimate_from_features(one) for t in (1, 2))
    assert a.diagnostics.sync.C.nnz > 0
    np.testing.assert_array_equal(a.diagnostics.sync.C.toarray(), b.diagnostics.sync.C.toarray())
    assert [(p.instance, p.T.tobytes(), p.inliers) for p in a.poses] == [(p.instance, p.T.tobytes(), p.inliers) for p in b.poses]


def test_a_prose_method_takes_its_share_of_the_cores(tiny_vit_path):
    method = make_prose(vit_model=tiny_vit_path, n_samples=120, crop_size=56)
    assert method._estimator.threads == INTRA_OP_THREADS
    method.use_threads(2)
    vit = method._estimator.appearance_model()  # the named model opened again, on 2 threads
    assert method._estimator.threads == 2 and vit._session.get_session_options().intra_op_num_threads == 2
    method.use_threads(2)
    assert method._estimator.appearance_model() is vit


def test_given_anchor_and_feature_modes(synth, tiny_vit_path):
    _, obs = _scene(synth)
    obs2 = prose.Observation(image=obs.image, depth=obs.depth, K=obs.K, masks=obs.masks, anchor=2)
    for mode in ("appearance", "geometry"):
        est = prose.estimate(obs2, _fast_config(tiny_vit_path, features=mode, sync=False))
        assert est.anchor == 2 and len(est.poses) == 3
        assert est.diagnostics.sync is None and est.timings["sync"] < 0.01


def test_onnx_geometry_plugin_in_the_pipeline(synth, tiny_vit_path, tiny_models, tmp_path):
    _, obs = _scene(synth, n=3)
    net = str(tiny_models.tiny_point_net(tmp_path / "net.onnx", dim=8))
    est = prose.estimate(obs, _fast_config(tiny_vit_path, geometry_descriptor="onnx", point_model=net))
    assert est.diagnostics.features[0].shape[1] == 16 + 8 and len(est.poses) == 2


def test_instance_without_depth_is_reported_and_the_rest_estimated(synth, tiny_vit_path):
    scene, _ = _scene(synth)
    depth = scene.depth.copy()
    depth[scene.ids == 2] = 0.0  # instance 1 (id 2) loses its depth
    obs = prose.Observation(image=scene.image, depth=depth, K=scene.K, masks=scene.ids)
    est = prose.estimate(obs, _fast_config(tiny_vit_path))
    assert [(f.instance, f.reason) for f in est.failed] == [(1, "too few valid depth points: 0 < min_points=30")]
    assert 1 not in [p.instance for p in est.poses] and len(est.poses) == 2
    with pytest.raises(ValueError, match="anchor instance 1 cannot be used: too few valid depth points"):
        prose.estimate(prose.Observation(scene.image, depth, scene.K, scene.ids, anchor=1), _fast_config(tiny_vit_path))
    depth[scene.ids >= 2] = 0.0
    with pytest.raises(ValueError, match="at least 2 instances with enough depth points are needed; got 1"):
        prose.estimate(prose.Observation(scene.image, depth, scene.K, scene.ids), _fast_config(tiny_vit_path))


def _good_arrays():
    ids = np.zeros((8, 10), np.int32)
    ids[1:4, 1:4], ids[5:7, 5:9] = 1, 2
    return dict(image=np.zeros((8, 10, 3), np.uint8), depth=np.full((8, 10), 0.5, np.float32), K=np.eye(3), masks=ids)


@pytest.mark.parametrize(
    "change, message",
    [
        (dict(K=np.eye(4)), r"K must be a 3x3 camera matrix; got shape \(4, 4\)"),
        (dict(K=[[1, 0], [0, 1]]), r"K must be a 3x3 camera matrix; got shape \(2, 2\)"),
        (dict(depth=np.full((8, 11), 0.5, np.float32)), r"image and depth must have the same H, W; got \(8, 10\) and \(8, 11\)"),
        (dict(masks=np.zeros((8, 11), np.int32)), r"masks must have the depth's shape \(8, 10\); got \(8, 11\)"),
        (dict(masks=[np.zeros((8, 10), bool), np.zeros((7, 10), bool)]), r"masks\[1\] must have the depth's shape"),
        (dict(masks=np.zeros((8, 10), np.float32)), "id map must have an integer dtype"),
        (dict(depth=np.where(np.eye(8, 10, dtype=bool), np.nan, 0.5).astype(np.float32)), "got 8 NaN and 0 inf values"),
        (dict(depth=np.full((8, 10), np.inf, np.float32)), "got 0 NaN and 80 inf values"),
        (dict(depth=np.full((8, 10), 500, np.uint16)), "depth must be float32 metres"),
        (dict(image=np.zeros((8, 10, 4), np.uint8)), r"image must be \(H, W, 3\) RGB or \(H, W\) gray; got shape \(8, 10, 4\)"),
        (dict(image=np.zeros((8, 10, 3), np.float32)), "image must be uint8; got dtype float32"),
        (dict(masks=np.where(np.arange(10) < 5, 1, 0)[None].repeat(8, 0).astype(np.int32)),
         r"between 2 and 200 instances \(prose.limits.MAX_INSTANCES\); got 1"),
        (dict(masks=np.pad([[201]], ((0, 7), (0, 9))).astype(np.int32)),
         r"between 2 and 200 instances \(prose.limits.MAX_INSTANCES\); got 201"),
        (dict(anchor=2), r"anchor must be an instance index in \[0, 1\]; got 2"),
    ],
)
def test_bad_observations_fail_with_clear_messages(change, message):
    with pytest.raises(ValueError, match=message):
        prose.Observation(**{**_good_arrays(), **change})


def test_observation_accepts_bool_mask_lists_and_is_read_only():
    arrays = _good_arrays()
    ids = arrays.pop("masks")
    obs = prose.Observation(masks=[ids == 1, ids == 2], **arrays)
    assert obs.n_instances == 2 and obs.visible_pixels().tolist() == [9, 8]
    with pytest.raises(ValueError):
        obs.depth[0, 0] = 1.0


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(n_samples=2), r"ProseConfig.n_samples must be an integer in \[3, 4096\]; got 2"),
        (dict(appearance_rotations=1_000_000), r"ProseConfig.appearance_rotations must be an integer in \[1, 36\]; got 1000000"),
        (dict(ransac_iterations=10**9), r"ProseConfig.ransac_iterations must be an integer in \[1, 10000000\]"),
        (dict(crop_size=14 * 100), r"ProseConfig.crop_size must be an integer in \[14, 1022\]; got 1400"),
        (dict(alpha=-0.1), "ProseConfig.alpha must be a finite number >= 0; got -0.1"),
        (dict(lambda_=0), "ProseConfig.lambda_ must be a finite number > 0; got 0"),
        (dict(features="rgb"), "ProseConfig.features must be one of"),
        (dict(crop_size=100), "ProseConfig.crop_size must be a multiple of 14; got 100"),
        (dict(ransac_confidence=1.5), r"ProseConfig.ransac_confidence must be in \(0, 1\]; got 1.5"),
        (dict(geometry_descriptor="onnx"), "ProseConfig.point_model must be the path of an ONNX model"),
        (dict(sync="yes"), "ProseConfig.sync must be True or False; got 'yes'"),
        (dict(appearance_weight=0, geometry_weight=0), "must not both be 0"),
        (dict(providers="CPUExecutionProvider"), "ProseConfig.providers must be a list or tuple of provider names"),
        (dict(providers=[1]), "ProseConfig.providers must be a list or tuple of provider names"),
        (dict(fusion="sum"), "ProseConfig.fusion must be one of"),
        (dict(vit_precision="float16"), "ProseConfig.vit_precision must be one of"),
        (dict(appearance_rotations=0), r"ProseConfig.appearance_rotations must be an integer in \[1, 36\]; got 0"),
        (dict(fpfh_voxel=-0.01), "ProseConfig.fpfh_voxel must be a finite number >= 0; got -0.01"),
        (dict(verification="depth"), "ProseConfig.verification must be one of"),
        (dict(match_union=1), "ProseConfig.match_union must be True or False; got 1"),
        (dict(hypothesis_sources="modalities"), "ProseConfig.hypothesis_sources must be one of"),
        (dict(verification_refine_iterations=-1), "verification_refine_iterations"),
        (dict(verification_refine_distance=0.0), "verification_refine_distance"),
        (dict(verification_refine_full_iterations=-1),
         r"ProseConfig.verification_refine_full_iterations must be an integer in \[0, 1000\]; got -1"),
        (dict(verification_refine_size_fraction=-0.05),
         "ProseConfig.verification_refine_size_fraction must be a finite number >= 0; got -0.05"),
        (dict(verification_photometric_weight=-0.5), "verification_photometric_weight"),
        (dict(verification_photometric_sigma_px=0.0), "verification_photometric_sigma_px"),
        (dict(verification_flips=-1), "verification_flips"),
        (dict(hypothesis_sources="all"), "ProseConfig.hypothesis_sources must be one of"),
        (dict(verification_photometric_gate=1.5), r"verification_photometric_gate must be in \[0, 1\]; got 1.5"),
    ],
)
def test_config_validation(kwargs, message):
    with pytest.raises(ValueError, match=message):
        prose.ProseConfig(**kwargs)


def test_providers_given_as_a_list_are_kept_as_a_tuple():
    """YAML has no tuple: a sweep's ``providers: [CPUExecutionProvider]`` arrives as a list."""
    config = prose.ProseConfig(providers=["CPUExecutionProvider"])
    assert config.providers == ("CPUExecutionProvider",) and config.to_dict()["providers"] == ["CPUExecutionProvider"]


def test_config_defaults_are_the_papers_where_not_measured_better():
    c = prose.ProseConfig()
    assert (c.n_samples, c.alpha, c.lambda_, c.sync_iterations) == (400, 0.2, 50.0, 40)
    assert (c.ransac_threshold, c.ransac_iterations, c.features, c.sync, c.icp) == (0.005, 100_000, "fused", True, False)
    paper = prose.ProseConfig.paper()
    assert (paper.fusion, paper.appearance_rotations, paper.vit_block, paper.verification) == ("paper", 1, 4, "inliers")
    assert prose.ProseConfig.paper(n_samples=50).n_samples == 50
    changed = {k for k, v in c.to_dict().items() if paper.to_dict()[k] != v}
    assert changed == {
        "fusion", "appearance_rotations", "match_union", "vit_block", "vit_precision", "verification",
        "verification_refine_iterations", "verification_photometric_weight", "verification_photometric_gate",
        "verification_flips", "hypothesis_sources", "sync_solver",
    } and changed <= set(PAPER_SETTINGS)


def _pairs(corr) -> set:
    """The (source, target) pairs of a Correspondences."""
    return set(zip(corr.source.tolist(), corr.target.tolist()))


@pytest.mark.parametrize("options", [
    dict(appearance_rotations=4),
    dict(sync=False, match_union=False, verification="inliers"),
    dict(fusion="paper", sync_solver="dense"),
    dict(sync=False, verification="view"),
    dict(sync=False, verification_refine_iterations=5, verification_photometric_weight=0.5, verification_flips=4),
    dict(sync=False, verification_refine_iterations=5, verification_refine_size_fraction=0.05),
    dict(sync=False, icp=True),
    dict(hypothesis_sources="input"),
    dict(hypothesis_sources="coarse", match_union=False),
])
def test_options_are_deterministic_and_diagnosed(synth, tiny_vit_path, options):
    _, obs = _scene(synth, n=3, seed=1)
    config = _fast_config(tiny_vit_path, **options)
    a, b = prose.estimate(obs, config), prose.estimate(obs, config)
    assert [p.instance for p in a.poses] == [p.instance for p in b.poses] and len(a.poses) == 2
    for pa, pb in zip(a.poses, b.poses):
        np.testing.assert_array_equal(pa.T, pb.T)
    d = a.diagnostics
    for p in a.poses:
        j = p.instance
        assert set(d.modality_matches[j]) == {"appearance", "geometry"}
        reg, inl = d.registration_input[j], d.registration_inliers[j]
        assert len(inl) == p.inliers and set(zip(inl.source, inl.target)) <= set(zip(reg.source, reg.target))
        if not config.match_union:
            assert _pairs(reg) == _pairs(d.refined[j] if config.sync else d.coarse[j])
        if config.match_union:
            for corr in (d.refined[j] if config.sync else d.coarse[j], *d.modality_matches[j].values()):
                assert _pairs(corr) <= _pairs(reg)
    assert d.crop_angles_rad[a.anchor] == 0.0
    assert set(d.crop_angles_rad.values()) <= {2 * np.pi * r / config.appearance_rotations for r in range(8)}


def _recorded_registrations(monkeypatch) -> list:
    """Replace ``prose.backend._register`` by a recorder; the list fills with (instance, sources, result)
    per call, ``sources`` holding the input's (src, dst) and then each extra source's, as point tuples."""
    calls = []
    register = prose.backend._register

    def recording(src, dst, instance, config, verify=None, extra_sources=(), *args, **kwargs):
        result = register(src, dst, instance, config, verify, extra_sources, *args, **kwargs)
        sources = [_point_pairs(s, d) for s, d in [(src, dst), *extra_sources]]
        calls.append((instance, sources, result))
        return result

    monkeypatch.setattr(prose.backend, "_register", recording)
    return calls


def _point_pairs(src, dst) -> set:
    """The correspondences (m, 3), (m, 3) as a set of (source point, target point) tuples."""
    return {(tuple(a), tuple(b)) for a, b in zip(src.tolist(), dst.tolist())}


@pytest.mark.parametrize("option, reference", [
    (dict(sync=False, hypothesis_sources="coarse"), dict(sync=False)),
    (dict(verification="inliers", hypothesis_sources="coarse"), dict(verification="inliers")),
])
def test_coarse_hypotheses_do_nothing_where_pi0_is_in_the_input_or_unverified(synth, tiny_vit_path, monkeypatch,
                                                                              option, reference):
    _, obs = _scene(synth, n=3, seed=1)
    calls = _recorded_registrations(monkeypatch)
    plain = prose.estimate(obs, _fast_config(tiny_vit_path, **{"hypothesis_sources": "input", **reference}))
    kept = prose.estimate(obs, _fast_config(tiny_vit_path, **{"hypothesis_sources": "input", **option}))
    assert len(plain.poses) == len(kept.poses) == 2 and len(calls) == 4
    assert all(len(sources) == 1 for _, sources, _ in calls)  # no further hypothesis source
    for a, b in zip(plain.poses, kept.poses):
        np.testing.assert_array_equal(a.T, b.T)
        inputs = (e.diagnostics.registration_input[a.instance] for e in (plain, kept))
        assert _pairs(next(inputs)) == _pairs(next(inputs))


def test_coarse_hypothesis_source_adds_ransac_on_pi0_beside_the_synchronised_matches(synth, tiny_vit_path, monkeypatch):
    _, obs = _scene(synth, n=3, seed=1)
    calls = _recorded_registrations(monkeypatch)
    options = dict(match_union=False, verification_flips=0)
    plain = prose.estimate(obs, _fast_config(tiny_vit_path, hypothesis_sources="input", **options))
    plain_calls = list(calls)
    calls.clear()
    pooled = prose.estimate(obs, _fast_config(tiny_vit_path, hypothesis_sources="coarse", **options))
    d = pooled.diagnostics
    assert len(calls) == len(plain_calls) == len(pooled.poses) == 2
    for (j, sources, result), (j0, plain_sources, plain_result) in zip(calls, plain_calls):
        assert j == j0 and len(plain_sources) == 1 and len(sources) == 2
        samples = d.samples
        assert sources[0] == plain_sources[0] == _point_pairs(samples[pooled.anchor][d.refined[j].source],
                                                             samples[j][d.refined[j].target])
        assert sources[1] == _point_pairs(samples[pooled.anchor][d.coarse[j].source], samples[j][d.coarse[j].target])
        # The synchronised input's hypotheses are drawn first, with the same stream: the pooled candidates hold
        # the plain ones, so the chosen pose scores at least as well.
        assert result.score >= plain_result.score - 1e-9
        assert _pairs(d.registration_input[j]) == _pairs(d.refined[j])  # the input itself is unchanged


@pytest.mark.slow
def test_img_focus_end_to_end_on_a_textured_scene(synth):
    """Accuracy smoke test with the real default ViT (slow: ~1 min on 2 cores)."""
    scene, obs = _scene(synth, n=4, seed=3)
    est = prose.estimate(obs, prose.ProseConfig(n_samples=200))
    errors = [synth.pose_error(p.T, scene.poses[est.anchor], scene.poses[p.instance]) for p in est.poses]
    assert len(errors) == 3 and all(np.isfinite(e).all() for e in errors)


@pytest.mark.parametrize("fraction", [0.0, 0.05])
def test_refine_distance_is_metres_or_a_share_of_the_object_size(synth, tiny_vit_path, monkeypatch, fraction):
    """The verification's ICP pairs within verification_refine_distance, or within the fraction x object size."""
    _, obs = _scene(synth, n=3, seed=1)
    config = _fast_config(tiny_vit_path, sync=False, verification_refine_iterations=3,
                          verification_refine_distance=0.02, verification_refine_size_fraction=fraction)
    distances = []

    def recording_icp(*args, max_distance, **kwargs):
        distances.append(max_distance)
        return icp_batch(*args, max_distance=max_distance, **kwargs)

    monkeypatch.setattr(prose.backend, "icp_batch", recording_icp)
    estimator = prose.ProseEstimator(config)
    est = estimator.estimate(obs)
    size_m = object_size(list(est.diagnostics.samples.values()))
    expected_m = 0.02 if fraction == 0 else fraction * size_m
    assert fraction == 0 or abs(expected_m - 0.02) > 1e-3  # the two settings are told apart
    assert distances and all(d == pytest.approx(expected_m, rel=1e-12) for d in distances)
    assert 0.05 < size_m < 0.5


@pytest.mark.parametrize("full, coarse", [(5, 15), (20, 0), (30, 0)])
def test_verification_icp_takes_its_coarse_steps_on_a_quarter_of_the_samples(synth, tiny_vit_path, monkeypatch,
                                                                              full, coarse):
    """All but the last verification_refine_full_iterations ICP steps pair the first W / 4 anchor samples."""
    _, obs = _scene(synth, n=3, seed=1)
    config = _fast_config(tiny_vit_path, sync=False, verification_refine_iterations=20,
                          verification_refine_full_iterations=full)
    calls = []

    def recording_icp(*args, coarse_iterations, coarse_points, **kwargs):
        calls.append((kwargs["iterations"], coarse_iterations, coarse_points))
        return icp_batch(*args, coarse_iterations=coarse_iterations, coarse_points=coarse_points, **kwargs)

    monkeypatch.setattr(prose.backend, "icp_batch", recording_icp)
    prose.ProseEstimator(config).estimate(obs)
    assert calls and set(calls) == {(20, coarse, 120 // 4)}


def test_relative_poses_input_errors():
    pts, feats = {0: np.zeros((5, 3)), 1: np.zeros((5, 3))}, {0: np.zeros((5, 4)), 1: np.zeros((4, 4))}
    with pytest.raises(ValueError, match=r"features\[1\] must have shape \(5, F\); got \(4, 4\)"):
        prose.relative_poses(pts, feats, 0)
    with pytest.raises(ValueError, match=r"anchor must be one of the instance keys \[0, 1\]; got 7"):
        prose.relative_poses(pts, {0: feats[0], 1: feats[0]}, 7)
    with pytest.raises(ValueError, match="same instance keys"):
        prose.relative_poses(pts, {0: feats[0]}, 0)
    with pytest.raises(ValueError, match="clouds must hold the full cloud"):
        prose.relative_poses(pts, {0: feats[0], 1: feats[0]}, 0, prose.ProseConfig(icp=True, verification="inliers"))


def test_icp_option_runs_on_the_full_clouds(synth):
    poses, samples, features = _featured_instances(n_inst=3)
    config = prose.ProseConfig(n_samples=300, sync_rank=240, icp=True, verification="inliers")
    est = prose.relative_poses(samples, features, 0, config, clouds=samples)
    for p in est.poses:
        re, te = synth.pose_error(p.T, poses[0], poses[p.instance])
        assert re < 1.0 and te < 0.001


def test_estimate_from_features_reuses_features_and_refuses_other_feature_settings(synth, tiny_vit_path):
    _, obs = _scene(synth, n=3, seed=2)
    config = _fast_config(tiny_vit_path, sync=False)
    estimator = prose.ProseEstimator(config)
    frame = estimator.frame_features(obs)
    other = _fast_config(tiny_vit_path, sync=False, match_union=False)
    direct = prose.ProseEstimator(other).estimate(obs)
    reused = estimator.estimate_from_features(frame, other)
    for a, b in zip(direct.poses, reused.poses):
        np.testing.assert_array_equal(a.T, b.T)
    with pytest.raises(ValueError, match=r"differs in \['appearance_rotations'\]"):
        estimator.estimate_from_features(frame, _fast_config(tiny_vit_path, appearance_rotations=2))


def test_view_verification_needs_the_frame():
    poses, samples, features = _featured_instances(n_inst=2)
    with pytest.raises(ValueError, match="view must be given when config.verification is 'view'"):
        prose.relative_poses(samples, features, 0, prose.ProseConfig(sync=False, verification="view"))


def test_photometric_verification_needs_the_image(synth):
    poses, samples, features = _featured_instances(n_inst=2)
    scene = synth.render(poses)
    masks = np.stack([scene.ids == i + 1 for i in range(len(poses))])
    bare = prose.FrameView.from_masks(scene.depth, scene.K, masks)
    with pytest.raises(ValueError, match="view must carry the image"):
        prose.relative_poses(samples, features, 0, prose.ProseConfig(sync=False, verification_photometric_weight=0.5),
                             view=bare)
