"""PRENCH annotation of one image: anchor instance, overlaps and difficulty bins.

An image shows N instances of one object. The *anchor* is the instance with
the highest visible fraction. For every other instance j the *overlap* is the
IoU of the sets of model surface samples that the anchor and j observe, and
its difficulty is "easy" (overlap > 0.6), "medium" (0.3 <= overlap <= 0.6) or
"hard" (overlap < 0.3).

Two overlaps (``PRENCH_OVERLAPS``):

- ``"symmetric"`` (the default): the largest IoU over the model's symmetry
  transforms S, discretised as for MSSD (:func:`binsim.eval.symmetry.symmetry_transforms`,
  identity included), of the anchor's observed set and j's observed set
  carried through S (:func:`symmetric_overlap_iou`).
- ``"plain"``: the IoU of the two observed sets under the GT poses as given.

Why symmetric by default: the paper measures "IoU between the object 3D model
and the partial instance observed". The partial instance observed is a set of
surface points, and the object's own symmetry cannot tell it from its image
under S; the GT pose of a symmetric object is only defined up to S (BOP stores
an arbitrary representative), and a method is scored up to S (MSSD, MSPD,
ADD-S). The plain IoU depends on that arbitrary choice: two cups showing the
same side, one turned about its axis, would count as hard. For an object
without symmetries the two are identical.

Conventions chosen here (the paper gives no details):

- Surface samples: drawn once per model, uniformly by area
  (:func:`sample_surface`, a few thousand points), shared by all instances.
- Observed: a sample placed by instance k's GT pose is observed by k when it
  is in front of the camera, its nearest pixel centre (integer coordinates are
  pixel centres, ``round(fx X/Z + cx)``) lies in the image and in k's visible
  mask, and the depth image there agrees with the sample's camera z within
  ``max(5 mm, 1% of the diameter)`` (:func:`depth_tolerance`). The depth test
  removes the far side of the object, which projects into the same mask.
  Samples within half a pixel of a mask border may round to a pixel outside
  the mask; hidden surface closer than the tolerance to the visible one counts
  as observed.
- Missing depth (0) at a sample's pixel means *not observed*: without a
  measurement the near and far sides cannot be told apart.
- Anchor ties: the highest visible fraction wins; on an exact tie, the
  instance with more visible pixels; then the lowest instance index.
- Overlap of two empty sets is 0 (hard).
- Symmetric overlap: a symmetry S is applied to the samples by nearest-sample
  lookup (:func:`symmetry_sample_maps`), exact for the identity and within the
  sample spacing otherwise.
"""

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from binsim.eval._checks import (
    as_array, as_intrinsics, as_pose, as_poses, as_positive, as_symmetries, read_only,
)
from binsim.eval.geometry import project_points, transform_points
from binsim.eval.params import (
    PRENCH_DEPTH_TOL_DIAMETER_FRACTION,
    PRENCH_DEPTH_TOL_MIN_M,
    PRENCH_EASY_ABOVE,
    PRENCH_HARD_BELOW,
)


def sample_surface(vertices_m, faces, n_samples, *, rng):
    """Points drawn uniformly by area on a triangle mesh.

    Parameters
    ----------
    vertices_m : (n, 3) float
        Mesh vertices in metres.
    faces : (m, 3) int
        Triangle vertex indices.
    n_samples : int
        Number of points to draw (a few thousand for PRENCH).
    rng : {numpy.random.Generator, int}
        Random generator or seed.

    Returns
    -------
    (n_samples, 3) float64
        Surface points in model coordinates, metres.
    """
    rng = np.random.default_rng(rng)
    vertices = as_array(vertices_m, "vertices_m", (None, 3))
    faces = as_array(faces, "faces", (None, 3), dtype=np.int64)
    if len(faces) == 0 or faces.min() < 0 or faces.max() >= len(vertices):
        raise ValueError(f"`faces` must be non-empty and index `vertices_m` (0 .. {len(vertices) - 1})")
    if int(n_samples) != n_samples or n_samples < 1:
        raise ValueError(f"`n_samples` must be a positive integer; got {n_samples!r}")
    tri = vertices[faces]
    areas = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    if not areas.sum() > 0:
        raise ValueError("`faces` must span a surface of positive area; got only degenerate triangles")
    chosen = rng.choice(len(faces), size=int(n_samples), p=areas / areas.sum())
    r1, r2 = rng.random((2, int(n_samples)))
    s = np.sqrt(r1)[:, None]
    a, b, c = tri[chosen, 0], tri[chosen, 1], tri[chosen, 2]
    return (1.0 - s) * a + s * (1.0 - r2[:, None]) * b + s * r2[:, None] * c


def masks_from_instance_ids(instance_ids, n_instances):
    """Per-instance visible masks from an instance-id image.

    Parameters
    ----------
    instance_ids : (H, W) int
        0 = background, k = instance k (1-based).
    n_instances : int
        Number of instances N.

    Returns
    -------
    (N, H, W) bool
        ``masks[k] = instance_ids == k + 1``.
    """
    ids = as_array(instance_ids, "instance_ids", (None, None), dtype=np.int64)
    return ids[None] == np.arange(1, int(n_instances) + 1)[:, None, None]


def depth_tolerance(diameter_m):
    """Depth agreement tolerance in metres: ``max(5 mm, 1% of the diameter)``."""
    diameter_m = as_positive(diameter_m, "diameter_m")
    return max(PRENCH_DEPTH_TOL_MIN_M, PRENCH_DEPTH_TOL_DIAMETER_FRACTION * diameter_m)


def observed_samples(samples_m, pose, K, visible_mask, depth_m, *, depth_tol_m):
    """Which model samples one instance observes.

    Parameters
    ----------
    samples_m : (n, 3) float64
        Model surface samples in metres.
    pose : (4, 4) float64
        GT model->camera pose of the instance.
    K : (3, 3) float64
        Intrinsic matrix.
    visible_mask : (H, W) bool
        Visible mask of the instance.
    depth_m : (H, W) float
        Depth image in metres (ideal or measured), 0 = missing.
    depth_tol_m : float
        Largest accepted ``|depth - z|`` in metres.

    Returns
    -------
    (n,) bool
        True for samples observed by the instance (see the module notes).
    """
    depth_m = as_array(depth_m, "depth_m", (None, None))
    visible_mask = as_array(visible_mask, "visible_mask", depth_m.shape, dtype=bool)
    K = as_intrinsics(K)
    depth_tol_m = as_positive(depth_tol_m, "depth_tol_m")
    cam = transform_points(as_array(samples_m, "samples_m", (None, 3)), as_pose(pose, "pose"))
    height, width = visible_mask.shape
    observed = np.zeros(len(cam), dtype=bool)
    front = cam[:, 2] > 0
    uv = np.floor(project_points(cam[front], K) + 0.5)
    inside = (uv[:, 0] >= 0) & (uv[:, 0] < width) & (uv[:, 1] >= 0) & (uv[:, 1] < height)
    idx = np.flatnonzero(front)[inside]
    cols, rows = uv[inside, 0].astype(np.int64), uv[inside, 1].astype(np.int64)
    depth = depth_m[rows, cols]
    agrees = visible_mask[rows, cols] & (depth > 0) & (np.abs(depth - cam[idx, 2]) <= depth_tol_m)
    observed[idx[agrees]] = True
    return observed


def select_anchor(visib_fract, visible_px):
    """Index of the anchor instance.

    Parameters
    ----------
    visib_fract : (N,) float
        Visible fraction of each instance (``scene_gt_info`` ``visib_fract``).
    visible_px : (N,) int
        Visible pixel count of each instance.

    Returns
    -------
    int
        Highest visible fraction; exact ties go to more visible pixels, then
        to the lowest index.
    """
    visib = as_array(visib_fract, "visib_fract", (None,))
    pixels = as_array(visible_px, "visible_px", visib.shape)
    if len(visib) == 0:
        raise ValueError("`visib_fract` must hold at least one instance; got shape (0,)")
    return int(np.lexsort((np.arange(len(visib)), -pixels, -visib))[0])


def overlap_iou(observed_a, observed_b):
    """IoU of two observed-sample sets ``(n,) bool``; 0 when both are empty."""
    union = np.count_nonzero(observed_a | observed_b)
    return np.count_nonzero(observed_a & observed_b) / union if union else 0.0


def symmetry_sample_maps(samples_m, symmetries):
    """Where each symmetry transform carries each surface sample, as sample indices.

    Parameters
    ----------
    samples_m : (n, 3) float64
        Model surface samples in metres.
    symmetries : (k, 4, 4) float64
        Model->model symmetry transforms (translation in metres), identity included
        (:func:`binsim.eval.symmetry.symmetry_transforms`).

    Returns
    -------
    (k, n) int64
        ``maps[s, i]``: index of the sample nearest to ``S_s x_i`` (read-only). The identity
        maps every sample to itself.
    """
    samples = as_array(samples_m, "samples_m", (None, 3))
    symmetries = as_symmetries(symmetries)
    moved = np.einsum("kij,nj->kni", symmetries[:, :3, :3], samples) + symmetries[:, None, :3, 3]
    _, maps = cKDTree(samples).query(moved.reshape(-1, 3))
    maps = maps.reshape(len(symmetries), len(samples)).astype(np.int64)
    identity = np.all(np.isclose(symmetries, np.eye(4), rtol=0.0, atol=1e-12), axis=(1, 2))
    maps[identity] = np.arange(len(samples))
    return read_only(maps)


def symmetric_overlap_iou(observed_a, observed_b, sample_maps):
    """Largest IoU of ``observed_a`` and ``observed_b`` carried through each symmetry.

    Parameters
    ----------
    observed_a, observed_b : (n,) bool
        Samples observed by the anchor and by the other instance.
    sample_maps : (k, n) int
        :func:`symmetry_sample_maps` of the model: under the symmetric GT pose ``T_b S_s``
        sample i of instance b lies where sample ``maps[s, i]`` lies under ``T_b``.

    Returns
    -------
    float
        ``max_s IoU(observed_a, observed_b[maps[s]])``; 0 when every union is empty. Equal
        to :func:`overlap_iou` when the maps hold the identity only.
    """
    carried = np.asarray(observed_b, dtype=bool)[np.asarray(sample_maps)]
    observed_a = np.asarray(observed_a, dtype=bool)
    inter = np.count_nonzero(carried & observed_a, axis=1)
    union = np.count_nonzero(carried | observed_a, axis=1)
    return float(np.max(np.where(union > 0, inter / np.maximum(union, 1), 0.0)))


def difficulty_bin(overlap):
    """PRENCH bin of an overlap: "easy" (> 0.6), "medium" (0.3 to 0.6 inclusive), "hard" (< 0.3)."""
    overlap = float(overlap)
    if not 0.0 <= overlap <= 1.0:
        raise ValueError(f"`overlap` must be in [0, 1]; got {overlap!r}")
    if overlap > PRENCH_EASY_ABOVE:
        return "easy"
    return "medium" if overlap >= PRENCH_HARD_BELOW else "hard"


def _checked_maps(sample_maps, n_samples):
    maps = as_array(sample_maps, "sample_maps", (None, n_samples), dtype=np.int64)
    if len(maps) == 0 or maps.min() < 0 or maps.max() >= n_samples:
        raise ValueError(f"`sample_maps` must be non-empty and index `samples_m` (0 .. {n_samples - 1}); "
                         f"got shape {maps.shape}")
    return maps


@dataclass(frozen=True)
class PrenchAnnotation:
    """PRENCH annotation of one image.

    Attributes
    ----------
    anchor : int
        Index of the anchor instance.
    overlaps : (N,) float64
        IoU of observed samples with the anchor (read-only); NaN at the anchor.
    difficulty : tuple of (str or None)
        "easy", "medium" or "hard" per instance; None at the anchor.
    n_observed : (N,) int64
        Number of samples each instance observes (read-only).
    """

    anchor: int
    overlaps: np.ndarray
    difficulty: tuple
    n_observed: np.ndarray


def annotate(samples_m, poses, K, visible_masks, depth_m, visib_fract, *, diameter_m, depth_tol_m=None,
             sample_maps=None, anchor=None):
    """Anchor, per-instance overlap with the anchor and difficulty of one image.

    Parameters
    ----------
    samples_m : (n, 3) float64
        Surface samples of the (shared) object model, metres
        (:func:`sample_surface`).
    poses : (N, 4, 4) float64
        GT model->camera pose of each instance.
    K : (3, 3) float64
        Intrinsic matrix.
    visible_masks : (N, H, W) bool
        Visible mask of each instance (:func:`masks_from_instance_ids` for an
        instance-id image).
    depth_m : (H, W) float
        Depth image in metres (ideal or measured), 0 = missing.
    visib_fract : (N,) float
        Visible fraction of each instance.
    diameter_m : float
        Object diameter in metres.
    depth_tol_m : float, optional
        Depth agreement tolerance; default :func:`depth_tolerance`.
    sample_maps : (k, n) int, optional
        :func:`symmetry_sample_maps` of the model: the overlap is then the symmetric one
        (:func:`symmetric_overlap_iou`); None gives the plain one (:func:`overlap_iou`).
    anchor : int, optional
        The anchor's index, when another rule chose it (an anchor picked from predicted
        masks); default :func:`select_anchor`.

    Returns
    -------
    PrenchAnnotation
    """
    samples = as_array(samples_m, "samples_m", (None, 3))
    poses = as_poses(poses, "poses")
    n = len(poses)
    K = as_intrinsics(K)
    depth = as_array(depth_m, "depth_m", (None, None))
    masks = as_array(visible_masks, "visible_masks", (n, *depth.shape), dtype=bool)
    visib = as_array(visib_fract, "visib_fract", (n,))
    tol = depth_tolerance(diameter_m) if depth_tol_m is None else as_positive(depth_tol_m, "depth_tol_m")

    observed = np.stack(
        [observed_samples(samples, p, K, m, depth, depth_tol_m=tol) for p, m in zip(poses, masks)]
    )
    if anchor is None:
        anchor = select_anchor(visib, masks.reshape(n, -1).sum(axis=1))
    elif isinstance(anchor, bool) or int(anchor) != anchor or not 0 <= anchor < n:
        raise ValueError(f"`anchor` must be an instance index in [0, {n}); got {anchor!r}")
    anchor = int(anchor)
    maps = None if sample_maps is None else _checked_maps(sample_maps, len(samples))
    overlaps = np.array([
        np.nan if k == anchor
        else overlap_iou(observed[anchor], observed[k]) if maps is None
        else symmetric_overlap_iou(observed[anchor], observed[k], maps)
        for k in range(n)
    ])
    difficulty = tuple(None if k == anchor else difficulty_bin(overlaps[k]) for k in range(n))
    return PrenchAnnotation(
        anchor=anchor,
        overlaps=read_only(overlaps),
        difficulty=difficulty,
        n_observed=read_only(observed.sum(axis=1)),
    )
