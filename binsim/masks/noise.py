"""A seeded model of a segmenter's errors, applied to the GT visible masks of one image.

The components, applied in this order, each drawing from its own child stream of ``rng``
(so changing one parameter never reshuffles another component's draws):

1. **misses** (``miss_visib``): an instance with visible fraction v is dropped with probability
   ``max(0, 1 - v / miss_visib)`` (slivers are missed most; 0 = never);
2. **merges** (``merge_prob``): each pair of touching instances (8-neighbour pixels in the GT
   id map) is joined with this probability; joined pairs chain into one predicted instance,
   labelled with the object of its lowest GT index;
3. **splits** (``split_prob``): each (merged) instance is split with this probability: into its
   8-connected parts when an occluder cuts it into several, otherwise along a straight line of
   uniform angle through its centroid;
4. **boundary** (``erosion_px``, ``dilation_px``, ``jitter_px``, ``jitter_scale_px``): the mask's
   signed distance to its boundary (pixels, positive inside; the boundary lies half a pixel
   beyond the outermost pixel centres, so a dilation by d adds the pixels within d + 0.5 of
   the mask, an erosion by e removes those within e + 0.5 of the background) is shifted by ``dilation_px - erosion_px`` plus a
   smooth random field (Gaussian noise low-passed with sigma ``jitter_scale_px``, scaled to
   standard deviation ``jitter_px``), and thresholded at 0; instances that vanish are dropped;
5. **false positives** (``false_positives``): a Poisson number per image of disk-shaped blobs,
   of 0.5-1 times the median GT instance radius, centred on a random pixel off every instance of
   the object they are labelled with (the bin, the table, a distractor), clipped to such pixels.

With every parameter at 0 the output is the GT visible masks (non-empty ones, GT order) exactly.
All predicted instances get score 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Mapping

import numpy as np
from scipy import ndimage

from binsim.io.config_reader import KeyReader, read_settings, setting
from binsim.masks.predicted import PredictedMasks

_EIGHT = np.ones((3, 3), dtype=bool)
#: Child streams of ``rng``, one per component.
_MISS, _MERGE, _SPLIT, _BOUNDARY, _FALSE = range(5)


@dataclass(frozen=True)
class MaskNoise:
    """Parameters of the mask-noise model (module docstring); all 0 = the GT masks.

    Attributes
    ----------
    jitter_px : float
        Standard deviation of the random boundary displacement, pixels.
    jitter_scale_px : float
        Correlation length (Gaussian sigma) of the displacement along the boundary, pixels.
    erosion_px, dilation_px : float
        Inward / outward shift of every boundary, pixels (they add: the net shift is
        ``dilation_px - erosion_px``).
    merge_prob : float in [0, 1]
        Probability that two touching instances are merged.
    split_prob : float in [0, 1]
        Probability that an instance is split (occluder parts, else a straight cut).
    miss_visib : float in [0, 1]
        Visible fraction below which instances may be missed (probability ``1 - v / miss_visib``).
    false_positives : float
        Mean number of false-positive blobs per image.
    """

    jitter_px: float = setting(0.0, low=0.0, high=50.0, unit="px")
    jitter_scale_px: float = setting(8.0, low=1.0, high=200.0, unit="px")
    erosion_px: float = setting(0.0, low=0.0, high=50.0, unit="px")
    dilation_px: float = setting(0.0, low=0.0, high=50.0, unit="px")
    merge_prob: float = setting(0.0, low=0.0, high=1.0)
    split_prob: float = setting(0.0, low=0.0, high=1.0)
    miss_visib: float = setting(0.0, low=0.0, high=1.0)
    false_positives: float = setting(0.0, low=0.0, high=50.0, unit="per image")

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            low, high = f.metadata["range"]
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not low <= value <= high:
                raise ValueError(f"MaskNoise.{f.name} must be a number in [{low}, {high}] "
                                 f"{f.metadata['unit']}; got {value!r}".rstrip())

    def as_dict(self) -> dict[str, float]:
        """Field name -> value (what a mask folder records)."""
        return {f.name: float(getattr(self, f.name)) for f in fields(self)}


def noise_from_mapping(data: Mapping[str, Any], source: str) -> MaskNoise:
    """:class:`MaskNoise` from a parsed YAML mapping; a bad key or value raises
    :class:`binsim.io.config_reader.ConfigError` naming ``source`` and the key."""
    reader = KeyReader(data, source, "", tuple(f.name for f in fields(MaskNoise)))
    return MaskNoise(**read_settings(reader, MaskNoise))


def noisy_masks(
    masks_visib: np.ndarray, visib_fract: np.ndarray, obj_ids: np.ndarray, noise: MaskNoise, *,
    rng: np.random.Generator,
) -> PredictedMasks:
    """Predicted masks of one image: its GT visible masks through the noise model.

    Parameters
    ----------
    masks_visib : (N, H, W) bool
        GT visible masks (they do not overlap).
    visib_fract : (N,) float
        Visible fraction of each GT instance.
    obj_ids : (N,) int
        Object id of each GT instance.
    noise : MaskNoise
    rng : numpy.random.Generator

    Returns
    -------
    PredictedMasks, labelled with object ids, scores 1.
    """
    masks = np.asarray(masks_visib, dtype=bool)
    if masks.ndim != 3:
        raise ValueError(f"`masks_visib` must be (N, H, W) bool; got shape {masks.shape}")
    visib = np.asarray(visib_fract, dtype=np.float64).reshape(-1)
    obj_ids = np.asarray(obj_ids, dtype=np.int64).reshape(-1)
    if len(visib) != len(masks) or len(obj_ids) != len(masks):
        raise ValueError(f"`visib_fract` ({len(visib)}) and `obj_ids` ({len(obj_ids)}) need one entry per mask "
                         f"({len(masks)})")
    streams = rng.spawn(5)
    kept = _kept(masks, visib, noise.miss_visib, rng=streams[_MISS])
    groups = _merged_groups(masks, kept, noise.merge_prob, rng=streams[_MERGE])
    pieces = [(obj_ids[group[0]], np.any(masks[group], axis=0)) for group in groups]
    pieces = [(o, part) for o, m in pieces for part in _split(m, noise.split_prob, rng=streams[_SPLIT])]
    shift = noise.dilation_px - noise.erosion_px
    pieces = [(o, _moved_boundary(m, shift, noise.jitter_px, noise.jitter_scale_px, rng=streams[_BOUNDARY]))
              for o, m in pieces]
    pieces += _false_positives(masks, obj_ids, noise.false_positives, rng=streams[_FALSE])
    pieces = [(o, m) for o, m in pieces if m.any()]
    if not pieces:
        return PredictedMasks.empty(masks.shape[1:])
    return PredictedMasks(np.stack([m for _, m in pieces]), tuple(int(o) for o, _ in pieces), np.ones(len(pieces)))


def _kept(masks: np.ndarray, visib: np.ndarray, miss_visib: float, *, rng: np.random.Generator) -> np.ndarray:
    """(K,) indices of the non-empty instances that are not missed."""
    draws = rng.random(len(masks))
    p_miss = np.clip(1.0 - visib / miss_visib, 0.0, 1.0) if miss_visib > 0 else np.zeros(len(masks))
    return np.flatnonzero(masks.any(axis=(1, 2)) & (draws >= p_miss))


def touching_pairs(masks: np.ndarray) -> list[tuple[int, int]]:
    """Sorted (i, j), i < j, of instances with 8-neighbouring pixels, from (N, H, W) bool
    non-overlapping masks."""
    ids = np.zeros(masks.shape[1:], dtype=np.int64)
    for k, mask in enumerate(masks):
        ids[mask & (ids == 0)] = k + 1
    pairs = set()
    for a, b in ((ids[:, :-1], ids[:, 1:]), (ids[:-1, :], ids[1:, :]), (ids[:-1, :-1], ids[1:, 1:]),
                 (ids[:-1, 1:], ids[1:, :-1])):
        both = (a > 0) & (b > 0) & (a != b)
        for i, j in zip(a[both], b[both]):
            pairs.add((min(i, j) - 1, max(i, j) - 1))
    return sorted(pairs)


def _merged_groups(masks: np.ndarray, kept: np.ndarray, merge_prob: float, *,
                   rng: np.random.Generator) -> list[list[int]]:
    """Groups of kept GT indices, each sorted, in order of their lowest index."""
    parent = {int(k): int(k) for k in kept}

    def root(k: int) -> int:
        while parent[k] != k:
            k = parent[k]
        return k

    pairs = [(i, j) for i, j in touching_pairs(masks) if i in parent and j in parent]
    for (i, j), draw in zip(pairs, rng.random(len(pairs))):
        if draw < merge_prob:
            a, b = sorted((root(i), root(j)))
            parent[b] = a
    groups: dict[int, list[int]] = {}
    for k in sorted(parent):
        groups.setdefault(root(k), []).append(k)
    return [groups[r] for r in sorted(groups)]


def _split(mask: np.ndarray, split_prob: float, *, rng: np.random.Generator) -> list[np.ndarray]:
    """The mask itself, or with probability ``split_prob`` its parts (module docstring)."""
    draw, angle = rng.random(), rng.uniform(0.0, math.pi)
    if draw >= split_prob:
        return [mask]
    labels, n = ndimage.label(mask, structure=_EIGHT)
    if n >= 2:
        return [labels == k for k in range(1, n + 1)]
    rows, cols = np.nonzero(mask)
    side = (cols - cols.mean()) * math.cos(angle) + (rows - rows.mean()) * math.sin(angle) >= 0
    parts = []
    for keep in (side, ~side):
        part = np.zeros_like(mask)
        part[rows[keep], cols[keep]] = True
        parts.append(part)
    return [p for p in parts if p.any()]


def _moved_boundary(mask: np.ndarray, shift_px: float, jitter_px: float, scale_px: float, *,
                    rng: np.random.Generator) -> np.ndarray:
    """The mask with its boundary moved outward by ``shift_px`` plus the random field."""
    if shift_px == 0 and jitter_px == 0:
        return mask
    rows, cols = np.nonzero(mask)
    margin = int(math.ceil(max(shift_px, 0.0) + 4.0 * jitter_px)) + 2
    r0, c0 = max(rows.min() - margin, 0), max(cols.min() - margin, 0)
    r1, c1 = min(rows.max() + margin + 1, mask.shape[0]), min(cols.max() + margin + 1, mask.shape[1])
    crop = mask[r0:r1, c0:c1]
    inside = np.pad(crop, 1, constant_values=False)  # background all round: the distances inside are exact
    # distance to the boundary (half a pixel beyond the last pixel centre), positive inside
    inner, outer = ndimage.distance_transform_edt(inside), ndimage.distance_transform_edt(~inside)
    signed = np.where(inside, inner - 0.5, 0.5 - outer)[1:-1, 1:-1]
    field = np.zeros(crop.shape)
    if jitter_px > 0:
        smooth = ndimage.gaussian_filter(rng.standard_normal(crop.shape), scale_px, mode="reflect")
        field = smooth * (jitter_px / max(float(smooth.std()), 1e-12))
    out = np.zeros_like(mask)
    out[r0:r1, c0:c1] = signed + shift_px + field > 0
    return out


def _false_positives(masks: np.ndarray, obj_ids: np.ndarray, mean_count: float, *,
                     rng: np.random.Generator) -> list[tuple[int, np.ndarray]]:
    """(obj_id, mask) of each false-positive blob (module docstring)."""
    count = int(rng.poisson(mean_count))
    areas = masks.sum(axis=(1, 2))
    if count == 0 or not areas.any():
        return []
    radius = float(np.sqrt(np.median(areas[areas > 0]) / math.pi))
    height, width = masks.shape[1:]
    rows, cols = np.mgrid[:height, :width]
    blobs = []
    for _ in range(count):
        label = int(obj_ids[rng.integers(len(obj_ids))])
        allowed = ~np.any(masks[obj_ids == label], axis=0)
        free = np.flatnonzero(allowed)
        r = radius * rng.uniform(0.5, 1.0)
        if len(free) == 0:
            continue
        centre = free[rng.integers(len(free))]
        cy, cx = divmod(int(centre), width)
        blobs.append((label, allowed & ((rows - cy) ** 2 + (cols - cx) ** 2 <= r * r)))
    return blobs
