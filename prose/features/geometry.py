"""Geometric point descriptors: FPFH (Open3D's, compiled here) and an ONNX point-descriptor plug-in.

Stand-ins for the paper's dGeDi (G = 64), whose weights are not published: FPFH needs
no model; any GeDi/dGeDi-type network exported to ONNX can be plugged in by path.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from .._threads import map_on_threads
from ..onnx_session import INTRA_OP_THREADS, make_session
from ._fpfh_kernels import fpfh_at


def object_size(clouds: Sequence[np.ndarray]) -> float:
    """Size estimate of the object shared by all instances, in metres.

    The largest, over instances, of the diagonal of the 2nd-98th percentile box of the
    observed points: all instances show the same object, so the most complete view gives
    the best (still lower-bound) size, and the percentiles ignore stray depth pixels.

    Parameters
    ----------
    clouds : sequence of (n_i, 3) float64
        Instance points in metres (empty clouds are skipped).

    Returns
    -------
    float
        Size in metres (0 if every cloud is empty).
    """
    sizes = [
        float(np.linalg.norm(np.percentile(c, 98, axis=0) - np.percentile(c, 2, axis=0))) for c in clouds if len(c)
    ]
    return max(sizes, default=0.0)


@dataclass(frozen=True)
class FpfhParams:
    """FPFH radii and sampling density as fractions of the object size (see :func:`object_size`).

    Rule: the cloud is first voxel-downsampled with a voxel of ``voxel`` x size, then normals
    use the neighbours within ``normal_radius`` x size and FPFH those within
    ``feature_radius`` x size (defaults 0.02, 0.1 and 0.25: for a 60 mm part 1.2 mm voxels,
    6 mm and 15 mm). One size for all instances, so the same physical neighbourhood is
    described on every instance, and the voxel grid makes the neighbour counts independent
    of the camera distance and resolution. The neighbour caps only guard memory: at the
    default density a planar patch holds about (0.25 / 0.02)^2 pi ~ 490 points within the
    feature radius, below the default cap, so the radii are the real ones. (A cap below the
    count silently shrinks the radius: with caps 30 / 100 on a 10 k-point cloud the
    effective radii were 2-7 times smaller than the nominal ones.)

    Attributes
    ----------
    normal_radius : float
        Normal-estimation radius / object size.
    feature_radius : float
        FPFH radius / object size.
    normal_max_nn, feature_max_nn : int
        Neighbour caps of Open3D's hybrid search.
    voxel : float
        Voxel side / object size of the downsampling before FPFH; 0 = use every point.
    """

    normal_radius: float = 0.1
    feature_radius: float = 0.25
    normal_max_nn: int = 400
    feature_max_nn: int = 2000
    voxel: float = 0.02


def fpfh(
    points: np.ndarray, *, size: float, params: FpfhParams = FpfhParams(), at: np.ndarray | None = None
) -> np.ndarray:
    """FPFH descriptors of the points ``at``, normals oriented towards the camera.

    With ``params.voxel > 0`` the descriptors are computed on the voxel-downsampled cloud
    and every input point takes the descriptor of its nearest downsampled point. Only the
    downsampled points some point of ``at`` takes its descriptor from are described (the
    histograms, SPFH, of their neighbours are computed, not the descriptors of the others).
    The downsampling and the normals are Open3D's; the descriptors are Open3D's
    ``compute_fpfh_feature``, the same bits, from :func:`prose.features._fpfh_kernels.fpfh_at`
    (a third of its time on one thread, and it releases the GIL: :func:`fpfh_clouds`).

    Parameters
    ----------
    points : (n, 3) float64
        Instance points in the camera frame, metres.
    size : float
        Object size in metres (:func:`object_size`), scales the radii and the voxel.
    params : FpfhParams, optional
        Radius rule, density and neighbour caps.
    at : (m,) int64, optional
        Indices into ``points`` whose descriptors are returned; default every point (m = n).

    Returns
    -------
    (m, 33) float32
        Row k describes ``points[at[k]]``.
    """
    return fpfh_clouds([points], size=size, params=params, at=[at])[0]


def fpfh_clouds(
    clouds: Sequence[np.ndarray], *, size: float, params: FpfhParams = FpfhParams(),
    at: Sequence[np.ndarray | None], threads: int = 1,
) -> list[np.ndarray]:
    """:func:`fpfh` of several clouds, the descriptors of ``threads`` clouds at a time.

    Parameters
    ----------
    clouds : sequence of (n_i, 3) float64
        Instance points, metres.
    size, params
        As :func:`fpfh`, shared by all clouds.
    at : sequence of (m_i,) int64 or None
        Per cloud, the indices to describe (None: every point).
    threads : int, optional
        Clouds described side by side (the same bits at any count).

    Returns
    -------
    list of (m_i, 33) float32
    """
    prepared = [_with_normals(points, size, params, wanted) for points, wanted in zip(clouds, at)]
    radius_m = params.feature_radius * size

    def describe(job: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]) -> np.ndarray:
        down, normals, described, rows = job
        return fpfh_at(down, normals, radius_m, params.feature_max_nn, described).astype(np.float32)[rows]

    return map_on_threads(describe, prepared, threads)


def _with_normals(
    points: np.ndarray, size: float, params: FpfhParams, at: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The cloud FPFH describes (voxel-downsampled, (d, 3) float64), its normals towards the camera
    ((d, 3) float64, Open3D), the sorted distinct points to describe ((k,) int64) and, per wanted
    point, the row of its descriptor among them ((m,) int64)."""
    import open3d as o3d
    from scipy.spatial import cKDTree

    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    if params.voxel > 0:
        cloud = cloud.voxel_down_sample(params.voxel * size)
    cloud.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(params.normal_radius * size, params.normal_max_nn))
    cloud.orient_normals_towards_camera_location(np.zeros(3))
    down = np.asarray(cloud.points)
    wanted = np.arange(len(points)) if at is None else np.asarray(at, dtype=np.int64)
    nearest = cKDTree(down).query(points[wanted])[1] if params.voxel > 0 else wanted
    described, rows = np.unique(nearest, return_inverse=True)
    return down, np.asarray(cloud.normals), described.astype(np.int64), rows


class OnnxPointDescriptor:
    """A point-descriptor network in ONNX (GeDi/dGeDi type): points in, descriptors out.

    Model contract: one float32 input of shape (1, n, 3) or (n, 3) — the instance's points
    in metres, centred at their centroid (camera axes) — and a first output of shape
    (1, n, D) or (n, D): one D-dim descriptor per input point, in input order. n is a
    dynamic axis.

    Parameters
    ----------
    path : str or pathlib.Path
        ONNX file.
    providers : sequence of str, optional
        onnxruntime execution providers; default: CUDA when available, then CPU.
    threads : int, optional
        onnxruntime intra-op threads; default :data:`prose.onnx_session.INTRA_OP_THREADS`.
    """

    def __init__(self, path, *, providers: Sequence[str] | None = None, threads: int = INTRA_OP_THREADS):
        self.path = Path(path)
        self._session = make_session(self.path, providers=providers, what="point-descriptor model", threads=threads)
        inputs = self._session.get_inputs()
        if len(inputs) != 1 or len(inputs[0].shape) not in (2, 3):
            shapes = [i.shape for i in inputs]
            raise ValueError(
                f"point-descriptor model {self.path} must have one input of shape (1, n, 3) or (n, 3); got {shapes}"
            )
        self._input = inputs[0].name
        self._batched = len(inputs[0].shape) == 3

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """Descriptors of ``points`` ((n, 3) float64, metres) -> (n, D) float32."""
        x = (points - points.mean(axis=0)).astype(np.float32)
        out = self._session.run(None, {self._input: x[None] if self._batched else x})[0]
        out = np.asarray(out, dtype=np.float32)
        out = out[0] if out.ndim == 3 else out
        if out.ndim != 2 or out.shape[0] != points.shape[0]:
            raise ValueError(
                f"point-descriptor model {self.path} must return (1, n, D) or (n, D) with n = {points.shape[0]}; "
                f"got shape {out.shape}"
            )
        return out
