"""End-to-end PROSE: the front end (:mod:`prose.frontend`: lift -> sample -> features) and the
back end (:mod:`prose.backend`: matching -> sync -> registration -> verification), with the
models loaded once (:class:`ProseEstimator`). The features and the matches before sync
(:func:`frame_matches`) can be handed to :meth:`ProseEstimator.estimate_from_features` of
another variant with the same feature settings.

The result types are in :mod:`prose.results`.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from .backend import poses_from_matches, presync_matches
from .config import ProseConfig
from .features.appearance import ViTExtractor
from .features.geometry import OnnxPointDescriptor
from .features.vit_model import default_vit, quantised_vit
from .frontend import frame_features
from .observation import Observation
from .onnx_session import INTRA_OP_THREADS
from .results import Estimate, FrameFeatures, PresyncMatches


class ProseEstimator:
    """PROSE with its models loaded once; call :meth:`estimate` per frame.

    Parameters
    ----------
    config : ProseConfig, optional
        Settings (default: the measured defaults; ``ProseConfig.paper()`` for the paper's).
    threads : int, optional
        onnxruntime intra-op threads of its models, and the threads of the synchroniser and of
        the registration (default
        :data:`prose.onnx_session.INTRA_OP_THREADS`). Not a setting of the results: the features
        and C* are the same bits at any count (tests/prose/test_prose_pipeline.py,
        tests/prose/test_prose_sync_sparse.py), so it is not in ``config``; ``prose estimate``
        gives every usable core.
    """

    def __init__(self, config: ProseConfig = ProseConfig(), *, threads: int = INTRA_OP_THREADS):
        self.config = config
        self.threads = threads
        self._vit: ViTExtractor | None = None
        self._point_model: OnnxPointDescriptor | None = None

    def appearance_model(self) -> ViTExtractor:
        """The ViT extractor (opened on first use; the default model is cut, and quantised to int8 unless
        ``vit_precision`` is float32, and cached then)."""
        if self._vit is None:
            c = self.config
            cache_dir = Path(c.cache_dir) if c.cache_dir else None
            path = Path(c.vit_model) if c.vit_model is not None else default_vit(c.vit_block, cache_dir=cache_dir)
            if c.vit_precision == "int8":
                path = quantised_vit(path, cache_dir=cache_dir)
            self._vit = ViTExtractor(
                path, crop_size=c.crop_size, padding=c.crop_padding, batch_size=c.vit_batch_size, providers=c.providers,
                threads=self.threads,
            )
        return self._vit

    def point_model(self) -> OnnxPointDescriptor:
        """The ONNX point-descriptor plug-in (opened on first use)."""
        if self._point_model is None:
            self._point_model = OnnxPointDescriptor(
                self.config.point_model, providers=self.config.providers, threads=self.threads
            )
        return self._point_model

    def estimate(self, obs: Observation) -> Estimate:
        """Relative poses of all instances with respect to the anchor.

        Parameters
        ----------
        obs : Observation
            The frame (validated on construction).

        Returns
        -------
        Estimate
            Instances with fewer than ``min_points`` valid depth points are listed in
            ``failed`` and the rest estimated.

        Raises
        ------
        ValueError
            When fewer than two instances have enough points, or the given anchor has too few.
        """
        return self.estimate_from_features(self.frame_features(obs))

    def frame_features(self, obs: Observation) -> FrameFeatures:
        """Lift, sample and describe every instance of a frame (:func:`prose.frontend.frame_features`
        with this estimator's models).

        Parameters
        ----------
        obs : Observation

        Returns
        -------
        FrameFeatures

        Raises
        ------
        ValueError
            As :meth:`estimate`.
        """
        c = self.config
        vit = self.appearance_model() if c.features != "geometry" else None
        points = self.point_model() if c.features != "appearance" and c.geometry_descriptor == "onnx" else None
        return frame_features(obs, c, vit=vit, point_model=points, threads=self.threads)

    def estimate_from_features(
        self, frame: FrameFeatures, config: ProseConfig | None = None, *, matches: PresyncMatches | None = None
    ) -> Estimate:
        """Matching, synchronisation and registration on the features of :meth:`frame_features`.

        Parameters
        ----------
        frame : FrameFeatures
        config : ProseConfig, optional
            Settings of the stages after the features (default: this estimator's); lets a
            study compare matching and registration options on the same features.
        matches : PresyncMatches, optional
            :func:`frame_matches` of ``frame``, when already made (by a variant with the same
            features); made here otherwise.

        Returns
        -------
        Estimate

        Raises
        ------
        ValueError
            When ``config`` differs from this estimator's in a feature setting
            (:data:`prose.config.FEATURE_FIELDS`): the features would not be the ones it describes.
        """
        config = config or self.config
        mine, theirs = self.config.feature_settings(), config.feature_settings()
        differing = sorted(k for k in mine if mine[k] != theirs[k])
        if differing:
            raise ValueError(
                f"config must share the feature settings the frame was computed with; differs in {differing}"
            )
        matches = frame_matches(frame) if matches is None else matches
        result = poses_from_matches(frame.samples, frame.features, matches, config, clouds=frame.clouds,
                                    view=frame.view, threads=self.threads)
        timings = {**frame.timings, **result.timings}
        timings["total"] = timings.pop("features_total") + sum(result.timings.values())
        diagnostics = dataclasses.replace(
            result.diagnostics, sample_pixels=dict(frame.sample_pixels), crop_angles_rad=dict(frame.crop_angles_rad)
        )
        return dataclasses.replace(
            result,
            failed=tuple(sorted(list(frame.failed) + list(result.failed), key=lambda f: f.instance)),
            timings=timings,
            diagnostics=diagnostics,
        )


def frame_matches(frame: FrameFeatures) -> PresyncMatches:
    """The matches of a frame's features before synchronisation (:func:`prose.backend.presync_matches`)."""
    return presync_matches(frame.samples, frame.features, frame.anchor, modality_features=frame.modality_features)


def estimate(obs: Observation, config: ProseConfig = ProseConfig()) -> Estimate:
    """Relative 6D poses of all instances of one object in one frame (PROSE).

    Shorthand for ``ProseEstimator(config).estimate(obs)``; use :class:`ProseEstimator`
    to keep the models loaded across frames.

    Parameters
    ----------
    obs : Observation
        Image, depth (metres), K and instance masks (N >= 2).
    config : ProseConfig, optional
        Settings (default: the measured defaults; ``ProseConfig.paper()`` for the paper's).

    Returns
    -------
    Estimate
        Anchor, anchor -> instance poses, per-pair inliers and confidence, failures,
        per-stage timings and diagnostics.
    """
    return ProseEstimator(config).estimate(obs)
