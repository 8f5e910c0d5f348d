"""Method factories for evaluation harnesses that discover methods by entry point.

binsim registers these under its ``binsim.methods`` group (see pyproject.toml). A method here
is duck-typed: ``estimate(problem)`` reads ``problem.image``, ``.depth_m``, ``.K``, ``.masks``
((N, H, W) bool) and ``.anchor``, and returns a plain mapping (``poses``, ``confidence``,
``failed``, ``timings_s``, ``samples``, ``matches``) so that prose never imports the harness.
``use_threads(count)`` takes the harness's share of the cores for the ONNX models, the
synchroniser and the registration (the results do not depend on it).
Variants with the same feature settings share work (``shared_work_key``, ``shared_work``,
``estimate_with``): a harness that runs them together computes a problem's features and its
matches before sync once. Nothing after that is shared: with sync, registration runs on the
synchronised matches (and, by default, on Pi^0 as a further source drawn after them on the same
random stream), so prose's registration is not prose-coarse's.
``samples`` are the farthest-point samples per instance (metres, camera frame); ``matches``
gives, per instance, the anchor -> instance correspondences of each stage in pipeline order
(:func:`stage_matches`) as (M, 2) rows (anchor sample, instance sample).

Variants (the paper's ablations plus a classic baseline):

- ``prose``: the measured defaults (fused features, synchronisation, RANSAC, plus the
  improvements of :data:`prose.config.PAPER_SETTINGS`);
- ``prose-paper`` / ``prose-paper-coarse``: the paper-faithful configuration, with and
  without synchronisation;
- ``prose-coarse``: no synchronisation (coarse nearest-neighbour correspondences, Pi^0);
- ``prose-appearance`` / ``prose-geometry``: one feature modality only (with synchronisation);
- ``fpfh-ransac``: the classic geometric pipeline — FPFH on a denser sample (1500 points per
  instance), nearest-neighbour matching, RANSAC, no synchronisation and no appearance.
"""

from __future__ import annotations

import inspect
from dataclasses import MISSING, fields
from typing import Any

import numpy as np

from prose.config import PAPER_SETTINGS, ProseConfig
from prose.observation import Observation
from prose.onnx_session import INTRA_OP_THREADS
from prose.pipeline import ProseEstimator, frame_matches
from prose.results import FrameFeatures, PresyncMatches

#: Points per instance of the classic FPFH + RANSAC baseline.
FPFH_BASELINE_SAMPLES = 1500


def observation_of(problem: Any) -> Observation:
    """The :class:`prose.observation.Observation` of a harness problem's method input (its
    ``image``, ``depth_m``, ``K``, ``masks`` and ``anchor``)."""
    return Observation(
        image=problem.image, depth=problem.depth_m, K=problem.K, masks=list(problem.masks), anchor=problem.anchor
    )


class ProseMethod:
    """PROSE with a fixed configuration and its models loaded once."""

    def __init__(self, name: str, config: ProseConfig):
        self.name = name
        self.config = config
        self._estimator = self._opened_estimator(INTRA_OP_THREADS)

    def _opened_estimator(self, threads: int) -> ProseEstimator:
        """A :class:`ProseEstimator` of this configuration on ``threads`` onnxruntime threads, with
        any model file named explicitly opened now, so that a bad one fails at construction
        (naming the file) instead of every estimate failing."""
        c = self.config
        estimator = ProseEstimator(c, threads=threads)
        if c.vit_model is not None and c.features != "geometry":
            estimator.appearance_model()
        if c.point_model is not None and c.geometry_descriptor == "onnx" and c.features != "appearance":
            estimator.point_model()
        return estimator

    def use_threads(self, count: int) -> None:
        """Run the models, the synchroniser and the registration on ``count`` threads from now on (the
        harness's share of the cores per worker); the results are the same bits at any count."""
        if count != self._estimator.threads:
            self._estimator = self._opened_estimator(count)

    def shared_work_key(self) -> tuple:
        """Equal for the variants with the same feature settings (:data:`prose.config.FEATURE_FIELDS`):
        they share a problem's features and its matches before sync (:meth:`shared_work`)."""
        return ("prose", tuple(self.config.feature_settings().items()))

    def shared_work(self, problem: Any) -> tuple[FrameFeatures, PresyncMatches]:
        """Lift, samples and features of the problem's frame, and their matches before sync."""
        frame = self._estimator.frame_features(observation_of(problem))
        return frame, frame_matches(frame)

    def estimate_with(self, problem: Any, shared: tuple[FrameFeatures, PresyncMatches]) -> dict[str, Any]:
        """This variant's result from :meth:`shared_work` of ``problem`` (by any variant of equal
        :meth:`shared_work_key`); its timings hold the shared stages' seconds as measured there."""
        frame, matches = shared
        est = self._estimator.estimate_from_features(frame, matches=matches)
        return {
            "poses": {p.instance: p.T for p in est.poses},
            "confidence": {p.instance: p.confidence for p in est.poses},
            "failed": {f.instance: f.reason for f in est.failed},
            "timings_s": dict(est.timings),
            "samples": dict(est.diagnostics.samples),
            "matches": stage_matches(est.diagnostics),
        }

    def estimate(self, problem: Any) -> dict[str, Any]:
        """:meth:`estimate_with` on this variant's own :meth:`shared_work`."""
        return self.estimate_with(problem, self.shared_work(problem))


def stage_matches(diagnostics: Any) -> dict[int, dict[str, np.ndarray]]:
    """Instance -> stage -> (M, 2) int64 (anchor sample, instance sample) of a prose ``Diagnostics``.

    Stages in pipeline order, each present only when the configuration ran it: ``appearance``
    and ``geometry`` (single-modality nearest neighbours, fused mode), ``coarse`` (Pi^0),
    ``sync`` (Pi), ``registration_input`` (what registration received: Pi or Pi^0, with late
    fusion joined by the single-modality matches), ``ransac_inliers`` (inliers of the final pose).
    """
    found: list[tuple[str, dict]] = [
        (modality, {j: by[modality] for j, by in diagnostics.modality_matches.items() if modality in by})
        for modality in ("appearance", "geometry")
    ]
    found += [("coarse", diagnostics.coarse), ("sync", diagnostics.refined),
              ("registration_input", diagnostics.registration_input),
              ("ransac_inliers", diagnostics.registration_inliers)]
    out: dict[int, dict[str, np.ndarray]] = {}
    for stage, by_instance in found:
        for j, corr in by_instance.items():
            out.setdefault(int(j), {})[stage] = np.stack([corr.source, corr.target], axis=1).astype(np.int64)
    return out


def _factory(name: str, **preset: Any):
    def make(**options: Any) -> ProseMethod:
        return ProseMethod(name, ProseConfig(**{**preset, **options}))

    make.__doc__ = f"The ``{name}`` method; keyword options override ProseConfig fields ({preset or 'paper defaults'})."
    # declare the options (the ProseConfig fields) so that harnesses can check them before use
    make.__signature__ = inspect.Signature([
        inspect.Parameter(f.name, inspect.Parameter.KEYWORD_ONLY, default=preset.get(f.name, inspect.Parameter.empty if f.default is MISSING else f.default))
        for f in fields(ProseConfig)
    ])
    return make


make_prose = _factory("prose")
make_prose_coarse = _factory("prose-coarse", sync=False)
make_prose_paper = _factory("prose-paper", **PAPER_SETTINGS)
make_prose_paper_coarse = _factory("prose-paper-coarse", **PAPER_SETTINGS, sync=False)
make_prose_appearance = _factory("prose-appearance", features="appearance")
make_prose_geometry = _factory("prose-geometry", features="geometry")
make_fpfh_ransac = _factory("fpfh-ransac", features="geometry", sync=False, n_samples=FPFH_BASELINE_SAMPLES)
