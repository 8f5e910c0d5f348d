"""Golden output of PROSE's paper configuration on a shipped tiny input, and its independence of thread counts.

The input is :mod:`prose.testing.frames`' textured box, three instances (``random_poses(3, rng=3)``),
estimated by ``ProseConfig.paper()`` with the default ViT. ``golden/prose_paper_frames.json``
holds what it gave when recorded: the inlier count of every pose (compared exactly) and the
poses (compared within :data:`POSE_TOLERANCE_M` / :data:`POSE_TOLERANCE_RAD`, the tolerance that
holds across CPUs when no match changes; docs/reproducibility.md). To record it again after an
intended change: ``python tests/prose/test_prose_golden.py --record``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

import prose
from prose.features.appearance import ViTExtractor
from prose.features.vit_model import ModelNotFoundError, default_vit
from prose.onnx_session import INTRA_OP_THREADS, make_session
from prose.testing import frames

GOLDEN = Path(__file__).with_name("golden") / "prose_paper_frames.json"
#: Translation tolerance, metres.
POSE_TOLERANCE_M = 1e-6
#: Rotation tolerance (angle of R_golden^T R), radians.
POSE_TOLERANCE_RAD = 1e-6


def _observation():
    return frames.render(frames.random_poses(3, rng=3)).observation()


def _estimate_dict(est) -> dict:
    return {"anchor": est.anchor,
            "poses": {str(p.instance): {"inliers": p.inliers, "T": p.T.tolist()} for p in est.poses}}


@pytest.fixture(scope="module")
def paper_estimator():
    try:
        default_vit(4)
    except ModelNotFoundError as err:
        pytest.skip(f"default ViT not installed: {err}")
    return prose.ProseEstimator(prose.ProseConfig.paper())


@pytest.fixture(scope="module")
def paper_features(paper_estimator):
    return paper_estimator.frame_features(_observation())


def test_paper_configuration_reproduces_its_golden_output(paper_estimator, paper_features):
    golden = json.loads(GOLDEN.read_text())
    got = _estimate_dict(paper_estimator.estimate_from_features(paper_features))
    assert got["anchor"] == golden["anchor"]
    assert sorted(got["poses"]) == sorted(golden["poses"])
    for j, want in golden["poses"].items():
        T, T0 = np.array(got["poses"][j]["T"]), np.array(want["T"])
        assert got["poses"][j]["inliers"] == want["inliers"], j
        assert np.abs(T[:3, 3] - T0[:3, 3]).max() <= POSE_TOLERANCE_M, (j, T[:3, 3] - T0[:3, 3])
        cos = np.clip((np.trace(T0[:3, :3].T @ T[:3, :3]) - 1) / 2, -1, 1)
        assert np.arccos(cos) <= POSE_TOLERANCE_RAD, j


def test_appearance_features_do_not_depend_on_the_thread_count(paper_estimator):
    """onnxruntime at 1 and 2 intra-op threads: bit-identical tokens (measured up to 16 threads)."""
    obs = _observation()
    path = paper_estimator.appearance_model().path
    masks = list(obs.masks)
    grids = [ViTExtractor(path, threads=t).crop_grids(obs.image, masks)[0] for t in (1, 2)]
    assert grids[0].tobytes() == grids[1].tobytes()


def test_sessions_use_a_constant_thread_count_and_deterministic_compute(tiny_models, tmp_path):
    """Not onnxruntime's default of one thread per core: INTRA_OP_THREADS unless asked otherwise."""
    path = tiny_models.tiny_vit(tmp_path / "vit.onnx")
    session = make_session(path, providers=["CPUExecutionProvider"], what="appearance model")
    options = session.get_session_options()
    assert options.intra_op_num_threads == INTRA_OP_THREADS == 1 and options.use_deterministic_compute
    assert make_session(path, providers=None, what="x", threads=3).get_session_options().intra_op_num_threads == 3
    with pytest.raises(ValueError, match="threads must be an integer >= 1; got 0"):
        make_session(path, providers=None, what="x", threads=0)


def test_estimate_does_not_depend_on_the_blas_thread_count(paper_estimator, paper_features):
    """Matching, synchronisation and registration at 1 and 2 BLAS threads: the same bits at every stage.

    Before the matching pinned BLAS to one thread, S moved by 1.4e-6 at 2 threads and C* by 0.012."""
    runs = []
    for threads in (1, 2):
        with threadpool_limits(limits=threads, user_api="blas"):
            est = paper_estimator.estimate_from_features(paper_features)
        d = est.diagnostics
        stages = {f"sync_{j}": d.sync.block(d.instances.index(est.anchor), d.instances.index(j)).tobytes() for j in d.refined}
        stages.update({f"coarse_{j}": c.target.tobytes() for j, c in d.coarse.items()})
        stages.update({f"refined_{j}": c.target.tobytes() for j, c in d.refined.items()})
        runs.append((_estimate_dict(est), stages))
    assert runs[0][1] == runs[1][1]
    assert runs[0][0] == runs[1][0]


if __name__ == "__main__" and sys.argv[1:] == ["--record"]:
    estimator = prose.ProseEstimator(prose.ProseConfig.paper())
    GOLDEN.write_text(json.dumps(_estimate_dict(estimator.estimate(_observation())), indent=1) + "\n")
    print(f"wrote {GOLDEN}")
