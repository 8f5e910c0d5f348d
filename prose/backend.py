"""The back end of PROSE (paper Sec. 3.2-3.4): matching -> synchronisation -> registration -> verification.

:func:`relative_poses` takes sampled, described instances and returns the anchor -> instance
poses; each step is a small function of what it needs. It is :func:`presync_matches` (the matches
of the features alone, which variants with and without sync share) then
:func:`poses_from_matches` (the rest, per configuration). Random numbers: the synchroniser's
initial factor comes from ``default_rng([seed, 0])``, the registration of instance j from
``default_rng([seed, 1, j])`` (every RANSAC run of that pair in turn).

Threads: the feature products of the matching (:func:`prose.matching.nearest_neighbours`, for
Pi^0 and for the similarity matrix S) run BLAS on one thread, as the synchroniser does. OpenBLAS
splits a product differently at another thread count, which moved S by up to 1.4e-6 and the
synchroniser, which amplifies such bits, moved C* by up to 0.012 (1 vs 2 threads,
docs/reproducibility.md). The caller's ``threads`` share the instances' rows of S (each product on
one BLAS thread), the synchroniser's fixed row chunks (:mod:`prose.sync._chunks`) and the
registration's pairs, which gives the same bits at any count.
"""

from __future__ import annotations

import functools
import time
from contextlib import contextmanager
from typing import Callable, Iterator, Mapping

import numpy as np
from threadpoolctl import threadpool_limits

from ._threads import map_on_threads
from .config import ProseConfig
from .features.geometry import object_size
from .icp import MIN_ICP_PAIRS, icp, icp_batch
from .matching import Correspondences, block_offsets, nearest_neighbours, row_argmax, sparse_similarity, union
from .registration import RansacResult, ransac
from .results import Diagnostics, Estimate, Failure, PresyncMatches, RelativePose
from .sync import SyncResult, synchronise
from .verification import FrameView, pair_score, principal_flips, verified_ransac


def relative_poses(
    samples: Mapping[int, np.ndarray],
    features: Mapping[int, np.ndarray],
    anchor: int,
    config: ProseConfig = ProseConfig(),
    *,
    clouds: Mapping[int, np.ndarray] | None = None,
    modality_features: Mapping[str, Mapping[int, np.ndarray]] | None = None,
    view: FrameView | None = None,
    threads: int = 1,
) -> Estimate:
    """Correspondences, synchronisation, registration and verification for sampled, described instances.

    :func:`presync_matches`, then :func:`poses_from_matches`.

    Parameters
    ----------
    samples : dict of int -> (W_i, 3) float64
        Sampled points per instance (metres), W_i >= 3.
    features : dict of int -> (W_i, F) float32
        Row-normalised features of those points.
    anchor : int
        Key of the anchor instance.
    config : ProseConfig, optional
        Uses sync, alpha, lambda_, sync_*, match_union, ransac_*, verification*,
        hypothesis_sources, icp*, seed.
    clouds : dict of int -> (n_i, 3) float64, optional
        Full instance clouds for ICP (required when ``config.icp``).
    modality_features : dict of str -> dict of int -> (W_i, D) float32, optional
        Single-modality features (e.g. "appearance", "geometry"): their matches for the
        diagnostics and, with ``match_union``, for registration.
    view : FrameView, optional
        The frame, required when ``config.verification == "view"`` (instance indices = the
        keys of ``samples``); built with the image when ``config.verification_photometric_weight > 0``.
    threads : int, optional
        Threads of the synchroniser and of the registration (pairs side by side); the result is
        the same bits at any count (not a setting).

    Returns
    -------
    Estimate
        ``timings`` holds matching, sync, registration.
    """
    matches = presync_matches(samples, features, anchor, modality_features=modality_features)
    return poses_from_matches(samples, features, matches, config, clouds=clouds, view=view, threads=threads)


def presync_matches(
    samples: Mapping[int, np.ndarray],
    features: Mapping[int, np.ndarray],
    anchor: int,
    *,
    modality_features: Mapping[str, Mapping[int, np.ndarray]] | None = None,
) -> PresyncMatches:
    """Sec. 3.2: the nearest neighbours in feature space from the anchor to every other instance, Pi^0,
    and in each single modality; they depend on the features alone, so PROSE's variants with and
    without sync share them.

    Parameters
    ----------
    samples, features, anchor, modality_features
        As :func:`relative_poses` (``samples`` only checked against ``features``).

    Returns
    -------
    PresyncMatches
    """
    _check_inputs(samples, features, anchor)
    t0 = time.perf_counter()
    others = [j for j in sorted(samples) if j != anchor]
    with threadpool_limits(limits=1, user_api="blas"):  # the same bits at any thread count (module docstring)
        coarse = {j: nearest_neighbours(features[anchor], features[j]) for j in others}
        modality = {j: _modality_matches(modality_features or {}, anchor, j) for j in others}
    return PresyncMatches(anchor=anchor, coarse=coarse, modality=modality, seconds=time.perf_counter() - t0)


def poses_from_matches(
    samples: Mapping[int, np.ndarray],
    features: Mapping[int, np.ndarray],
    matches: PresyncMatches,
    config: ProseConfig = ProseConfig(),
    *,
    clouds: Mapping[int, np.ndarray] | None = None,
    view: FrameView | None = None,
    threads: int = 1,
) -> Estimate:
    """Synchronisation, registration and verification from the matches of :func:`presync_matches`.

    Parameters
    ----------
    samples, features, config, clouds, view, threads
        As :func:`relative_poses`.
    matches : PresyncMatches
        :func:`presync_matches` of ``samples`` and ``features``.

    Returns
    -------
    Estimate
        ``timings``: matching (``matches.seconds``, plus the similarity matrix S of the sync),
        sync, registration.
    """
    if config.icp and (clouds is None or not set(samples) <= set(clouds)):
        raise ValueError("clouds must hold the full cloud of every instance when config.icp is True")
    view = _scoring_view(view, config)
    instances = tuple(sorted(samples))
    anchor, coarse, modality_matches = matches.anchor, matches.coarse, matches.modality
    others = [j for j in instances if j != anchor]
    timings: dict[str, float] = {}

    with _timed(timings, "matching"):  # Sec. 3.2 as well: the similarities of all instance pairs for the sync
        with threadpool_limits(limits=1, user_api="blas"):  # the same bits at any thread count (module docstring)
            S = sparse_similarity([features[i] for i in instances], threads) if config.sync else None
    timings["matching"] += matches.seconds

    with _timed(timings, "sync"):  # Sec. 3.3: the cycle-consistent C*, read out by the row argmax, Pi
        sync_result = _synchronise(S, [len(samples[i]) for i in instances], config, threads) if config.sync else None
        refined = _read_out(sync_result, instances, anchor, others) if config.sync else {}

    with _timed(timings, "registration"):  # Sec. 3.4: RANSAC per pair, the pose checked against the frame
        refine_distance_m = _refine_distance_m(samples, config)

        def register(j: int) -> tuple[Correspondences, RansacResult | None, np.ndarray | None]:
            corr = _registration_input(coarse[j], refined.get(j), modality_matches[j], config)
            if len(corr) < 3:
                return corr, None, None
            result = _register_pair(samples, anchor, j, corr, coarse[j], config, view, refine_distance_m)
            T = result.T
            if config.icp:
                T = icp(clouds[anchor], clouds[j], T, max_distance=config.icp_max_distance,
                        max_iterations=config.icp_iterations)
            return corr, result, T

        poses, failed, iterations, inputs, inliers = [], [], {}, {}, {}
        for j, (corr, result, T) in zip(others, map_on_threads(register, others, threads)):
            inputs[j] = corr
            if result is None:
                failed.append(Failure(j, f"too few correspondences with the anchor for RANSAC: {len(corr)} < 3"))
                continue
            iterations[j] = result.iterations
            inliers[j] = corr.subset(result.inliers)
            poses.append(RelativePose(j, T, result.n_inliers, len(corr), result.inlier_ratio))

    diagnostics = Diagnostics(
        instances=instances,
        samples=dict(samples),
        features=dict(features),
        coarse=coarse,
        refined=refined,
        sync=sync_result,
        ransac_iterations=iterations,
        modality_matches=modality_matches,
        registration_input=inputs,
        registration_inliers=inliers,
    )
    return Estimate(anchor=anchor, poses=tuple(poses), failed=tuple(failed), timings=timings, diagnostics=diagnostics)


@contextmanager
def _timed(timings: dict[str, float], stage: str) -> Iterator[None]:
    """Record the seconds the block takes as ``timings[stage]``."""
    t0 = time.perf_counter()
    yield
    timings[stage] = time.perf_counter() - t0


def _modality_matches(modality_features: Mapping[str, Mapping[int, np.ndarray]], i: int, j: int) -> dict:
    """Nearest neighbours from instance i to instance j in each single modality, name -> Correspondences."""
    return {name: nearest_neighbours(f[i], f[j]) for name, f in modality_features.items()}


def _synchronise(S, sizes: list[int], config: ProseConfig, threads: int) -> SyncResult:
    """The configured synchroniser on the similarity matrix S of instances with ``sizes`` samples (:func:`prose.sync.synchronise`)."""
    return synchronise(
        S,
        block_offsets(sizes),
        solver=config.sync_solver,
        alpha=config.alpha,
        lambda_=config.lambda_,
        max_iterations=config.sync_iterations,
        tol=config.sync_tol,
        mu=config.sync_mu,
        rank=config.sync_rank,
        threads=threads,
        rng=np.random.default_rng([config.seed, 0]),
    )


def _read_out(sync_result: SyncResult, instances: tuple[int, ...], anchor: int, others: list[int]) -> dict:
    """Pi from the anchor to every other instance: the row argmax of each block C*_aj."""
    a = instances.index(anchor)
    return {j: row_argmax(sync_result.block(a, instances.index(j))) for j in others}


def _registration_input(
    coarse: Correspondences, refined: Correspondences | None, single: Mapping[str, Correspondences], config: ProseConfig
) -> Correspondences:
    """What registration receives for one pair: Pi (Pi^0 without sync), with ``match_union`` joined by
    the single-modality matches (a pair keeps the score of the first set holding it)."""
    corr = refined if config.sync else coarse
    if config.match_union and single:
        corr = union(corr, *single.values())
    return corr


def _refine_distance_m(samples: Mapping[int, np.ndarray], config: ProseConfig) -> float | None:
    """Pairing distance of the verification's ICP, metres (:meth:`ProseConfig.refine_distance_m` of the
    instances' object size); None when no candidate is refined."""
    if config.verification != "view" or config.verification_refine_iterations == 0:
        return None
    return config.refine_distance_m(object_size([samples[i] for i in sorted(samples)]))


def _register_pair(
    samples: Mapping[int, np.ndarray], i: int, j: int, corr: Correspondences, coarse: Correspondences,
    config: ProseConfig, view: FrameView | None, refine_distance_m: float | None,
) -> RansacResult:
    """Register instance i onto instance j from ``corr``; with view verification, the candidates are
    scored against the frame, and with ``hypothesis_sources = "coarse"`` and sync the coarse matches
    Pi^0 of the pair are a further source of hypotheses."""
    src, dst = samples[i], samples[j]
    if config.verification != "view":
        return _register(src[corr.source], dst[corr.target], j, config)
    verify, refine, expand = _view_checks(src, dst, i, j, config, view, refine_distance_m)
    extra = [(src[coarse.source], dst[coarse.target])] if config.sync and config.hypothesis_sources == "coarse" else []
    return _register(src[corr.source], dst[corr.target], j, config, verify, extra, refine, expand)


#: The coarse steps of the verification's ICP (all but its last ``verification_refine_full_iterations``)
#: pair the first 1 / COARSE_SHARE of the anchor's samples (farthest-point order: an even subset).
COARSE_SHARE = 4


def _view_checks(
    src: np.ndarray, dst: np.ndarray, i: int, j: int, config: ProseConfig, view: FrameView,
    refine_distance_m: float | None,
) -> tuple[Callable, Callable | None, Callable | None]:
    """verify, refine and expand of the view verification of poses from instance i (samples ``src``)
    onto instance j (samples ``dst``); refine and expand are None when off."""
    verify = functools.partial(
        pair_score, source_points=src, target_points=dst, source=i, target=j, view=view,
        tolerance_m=config.verification_tolerance, photometric_weight=config.verification_photometric_weight,
        photometric_gate=config.verification_photometric_gate, best_only=True,
    )
    expand = functools.partial(principal_flips, target_points=dst) if config.verification_flips > 0 else None
    refine = None
    if config.verification_refine_iterations > 0:
        iterations = config.verification_refine_iterations
        refine = functools.partial(icp_batch, source=src, target=dst, max_distance=refine_distance_m,
                                   iterations=iterations,
                                   coarse_iterations=max(iterations - config.verification_refine_full_iterations, 0),
                                   coarse_points=max(len(src) // COARSE_SHARE, MIN_ICP_PAIRS))
    return verify, refine, expand


def _register(
    src: np.ndarray, dst: np.ndarray, instance: int, config: ProseConfig, verify=None, extra_sources=(), refine=None,
    expand=None,
) -> RansacResult:
    """RANSAC, with the view verification when ``verify`` is given, seeded per (seed, instance).

    ``verify`` (hypotheses (b, 4, 4) -> scores (b,)) picks the pose among RANSAC's result
    and its pool of distinct hypotheses (ties: the RANSAC result), with those of
    ``extra_sources`` and, from the ``config.verification_flips`` most supported, ``expand``,
    each first moved by ``refine`` when given (:func:`prose.verification.verified_ransac`).
    """
    options = dict(
        threshold=config.ransac_threshold, max_iterations=config.ransac_iterations, confidence=config.ransac_confidence,
        batch_size=config.ransac_batch_size,
    )
    rng = np.random.default_rng([config.seed, 1, instance])
    if verify is None:
        return ransac(src, dst, rng=rng, **options)
    return verified_ransac(
        src, dst, verify, hypotheses=config.verification_hypotheses, extra_sources=extra_sources, refine=refine,
        expand=expand, expand_count=config.verification_flips, rng=rng, **options,
    )


def _check_inputs(samples, features, anchor) -> None:
    """Validate the instances given to :func:`presync_matches` (messages name the field)."""
    if set(samples) != set(features):
        raise ValueError(f"samples and features must have the same instance keys; got {sorted(samples)} and {sorted(features)}")
    if len(samples) < 2:
        raise ValueError(f"samples must hold at least 2 instances; got {len(samples)}")
    if anchor not in samples:
        raise ValueError(f"anchor must be one of the instance keys {sorted(samples)}; got {anchor!r}")
    for i in samples:
        pts, feats = np.asarray(samples[i]), np.asarray(features[i])
        if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] < 3:
            raise ValueError(f"samples[{i}] must have shape (W_i >= 3, 3); got {pts.shape}")
        if feats.ndim != 2 or feats.shape[0] != pts.shape[0]:
            raise ValueError(f"features[{i}] must have shape ({pts.shape[0]}, F); got {feats.shape}")


def _scoring_view(view: FrameView | None, config: ProseConfig) -> FrameView | None:
    """The view the verification scores against: ``view``, its image blurred when the photometric term is on."""
    if config.verification != "view":
        return view
    if view is None:
        raise ValueError(
            "view must be given when config.verification is 'view' (the default): pass "
            "view=prose.FrameView.from_masks(depth, K, masks, image=image), or config verification='inliers'"
        )
    if config.verification_photometric_weight == 0:
        return view
    if view.gray is None:
        raise ValueError(
            "view must carry the image when config.verification_photometric_weight > 0 (the default is 0.5): "
            "pass view=prose.FrameView.from_masks(depth, K, masks, image=image), or config "
            "verification_photometric_weight=0 to choose by the depth alone"
        )
    return view.smoothed(config.verification_photometric_sigma_px)
