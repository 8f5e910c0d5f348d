"""Fusion of appearance and geometry features: F = [a A | g G], row-wise L2-normalised."""

from __future__ import annotations

import numpy as np

MODES = ("fused", "appearance", "geometry")


def l2_normalise(features: np.ndarray) -> np.ndarray:
    """Row-wise L2 normalisation; all-zero rows stay zero. (n, D) -> (n, D) float32."""
    norms = np.linalg.norm(features, axis=1, keepdims=True)
    return (features / np.where(norms > 0, norms, 1.0)).astype(np.float32)


def fuse(
    appearance: np.ndarray | None,
    geometry: np.ndarray | None,
    *,
    mode: str = "fused",
    appearance_weight: float = 1.0,
    geometry_weight: float = 1.0,
) -> np.ndarray:
    """Fuse per-point features of one instance (paper Sec. 3.3).

    Each modality is first L2-normalised per row, then scaled by its weight,
    concatenated and L2-normalised again. The paper states concatenation followed by
    row-wise L2 normalisation; the first normalisation (not in the paper) makes the
    weights meaningful whatever the descriptors' scales (DINOv2 token norms are in the
    tens, FPFH rows sum to 300): with weights a, g the fused cosine similarity is
    ``(a^2 cos_A + g^2 cos_G) / (a^2 + g^2)``.

    Parameters
    ----------
    appearance : (n, A) float32 or None
        Appearance features (needed unless ``mode == "geometry"``).
    geometry : (n, G) float32 or None
        Geometry features (needed unless ``mode == "appearance"``).
    mode : {"fused", "appearance", "geometry"}, optional
        Which modalities to use.
    appearance_weight, geometry_weight : float, optional
        Modality weights (>= 0) in ``"fused"`` mode.

    Returns
    -------
    (n, F) float32
        Unit rows; F = A + G, A or G.
    """
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}; got {mode!r}")
    parts = []
    if mode in ("fused", "appearance"):
        if appearance is None:
            raise ValueError(f"appearance features are required in mode {mode!r}; got None")
        parts.append(l2_normalise(appearance) * np.float32(appearance_weight if mode == "fused" else 1.0))
    if mode in ("fused", "geometry"):
        if geometry is None:
            raise ValueError(f"geometry features are required in mode {mode!r}; got None")
        parts.append(l2_normalise(geometry) * np.float32(geometry_weight if mode == "fused" else 1.0))
    if len(parts) == 2 and parts[0].shape[0] != parts[1].shape[0]:
        raise ValueError(
            f"appearance and geometry must have the same number of rows; got {parts[0].shape[0]} and {parts[1].shape[0]}"
        )
    return l2_normalise(np.concatenate(parts, axis=1))


FUSIONS = ("paper", "centred")


def centre_modality(features: dict) -> dict:
    """Subtract the frame's mean descriptor from one modality and re-normalise the rows.

    Nearest-neighbour cosines of raw descriptors sit in very different ranges per
    modality (FPFH histograms are all non-negative: 0.92-0.99; ViT tokens: 0.6-0.7), so
    in a plain concatenation the modality with the wider spread decides every match.
    Removing the component shared by every point of the frame (the mean over all samples
    of all instances, label-free) leaves each modality's cosines spread around 0, so both
    vote with comparable weight.

    Parameters
    ----------
    features : dict of int -> (n_i, D) float32
        One modality's descriptors per instance (one shared D).

    Returns
    -------
    dict of int -> (n_i, D) float32
        Centred, row-normalised descriptors (same keys).
    """
    unit = {i: l2_normalise(f) for i, f in features.items()}
    mean = np.concatenate(list(unit.values()), axis=0).mean(axis=0, dtype=np.float64).astype(np.float32)
    return {i: l2_normalise(f - mean) for i, f in unit.items()}


def fuse_frame(
    appearance: dict | None,
    geometry: dict | None,
    *,
    mode: str = "fused",
    fusion: str = "centred",
    appearance_weight: float = 1.0,
    geometry_weight: float = 1.0,
) -> dict:
    """Fuse the features of every instance of one frame.

    Parameters
    ----------
    appearance, geometry : dict of int -> (n_i, D) float32, or None
        Per-instance descriptors of each modality (same keys; None when the mode does not
        use the modality).
    mode : {"fused", "appearance", "geometry"}, optional
    fusion : {"paper", "centred"}, optional
        "paper": :func:`fuse` per instance (per-modality L2, weights, concatenation, L2);
        "centred": each modality first centred over the frame (:func:`centre_modality`).
    appearance_weight, geometry_weight : float, optional

    Returns
    -------
    dict of int -> (n_i, F) float32
        Unit rows.
    """
    if fusion not in FUSIONS:
        raise ValueError(f"fusion must be one of {FUSIONS}; got {fusion!r}")
    if fusion == "centred":
        appearance = centre_modality(appearance) if appearance is not None and mode != "geometry" else appearance
        geometry = centre_modality(geometry) if geometry is not None and mode != "appearance" else geometry
    keys = appearance.keys() if appearance is not None else geometry.keys()
    return {
        i: fuse(
            None if appearance is None else appearance[i],
            None if geometry is None else geometry[i],
            mode=mode,
            appearance_weight=appearance_weight,
            geometry_weight=geometry_weight,
        )
        for i in keys
    }
