"""Appearance features: ViT /14 patch tokens (ONNX) sampled at each point's pixel.

Per instance: a square crop around the instance mask (bounding box enlarged by a
padding fraction on every side), resized to ``crop_size`` x ``crop_size`` (a multiple of
14), ImageNet-normalised (gray images replicated to 3 channels), run through the ViT; the
patch-token grid is then sampled bilinearly at every requested pixel.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import cv2
import numpy as np
from threadpoolctl import threadpool_limits

from ..onnx_session import INTRA_OP_THREADS, make_session

PATCH = 14
IMAGENET_MEAN = np.array([0.485, 0.456, 0.406], dtype=np.float32)
IMAGENET_STD = np.array([0.229, 0.224, 0.225], dtype=np.float32)


def square_box(mask: np.ndarray, padding: float) -> tuple[float, float, float]:
    """Square crop box around a mask, in continuous pixel coordinates.

    Pixel (u, v) has its centre at (u, v) and covers [u - 0.5, u + 0.5].

    Parameters
    ----------
    mask : (H, W) bool
        Instance mask, at least one pixel set.
    padding : float
        Added on every side, as a fraction of the longer bounding-box side.

    Returns
    -------
    (x0, y0, side) : tuple of float
        Left, top edge and side length of the box (may extend beyond the image).
    """
    rows, cols = np.nonzero(mask)
    left, right = cols.min() - 0.5, cols.max() + 0.5
    top, bottom = rows.min() - 0.5, rows.max() + 0.5
    side = max(right - left, bottom - top) * (1.0 + 2.0 * padding)
    return (left + right - side) / 2.0, (top + bottom - side) / 2.0, side


def crop_transform(box: tuple[float, float, float], size: int, angle_rad: float = 0.0) -> np.ndarray:
    """Affine map from image pixels to pixels of the resized (and rotated) crop.

    Parameters
    ----------
    box : (x0, y0, side)
        From :func:`square_box`.
    size : int
        Crop side in pixels.
    angle_rad : float, optional
        In-plane rotation of the crop content about the crop centre, radians (positive =
        counter-clockwise as displayed, image y pointing down).

    Returns
    -------
    (2, 3) float64
        ``[x_crop, y_crop] = M @ [u, v, 1]`` with pixel centres at integer coordinates.
    """
    x0, y0, side = box
    s = size / side
    scale = np.array([[s, 0.0, -x0 * s - 0.5], [0.0, s, -y0 * s - 0.5]])
    if angle_rad == 0.0:
        return scale
    centre = (size - 1) / 2.0
    c, n = np.cos(angle_rad), np.sin(angle_rad)
    rot = np.array([[c, n, centre - c * centre - n * centre], [-n, c, centre + n * centre - c * centre]])
    return rot[:, :2] @ scale + np.column_stack([np.zeros(2), np.zeros(2), rot[:, 2]])


def crop_resize(image: np.ndarray, box: tuple[float, float, float], size: int, angle_rad: float = 0.0) -> np.ndarray:
    """Cut ``box`` out of ``image``, resize it to ``size`` x ``size`` and rotate it (bilinear, black outside).

    Parameters
    ----------
    image : (H, W, 3) uint8
        RGB image.
    box : (x0, y0, side)
        From :func:`square_box`.
    size : int
        Output side in pixels.
    angle_rad : float, optional
        In-plane rotation (see :func:`crop_transform`).

    Returns
    -------
    (size, size, 3) uint8
    """
    M = crop_transform(box, size, angle_rad)
    return cv2.warpAffine(image, M, (size, size), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)


def to_crop_coordinates(pixels: np.ndarray, box: tuple[float, float, float], size: int, angle_rad: float = 0.0) -> np.ndarray:
    """Map image pixels (u, v) to pixel coordinates of the resized crop, (n, 2) float64."""
    M = crop_transform(box, size, angle_rad)
    return pixels @ M[:, :2].T + M[:, 2]


def best_rotation(reference: np.ndarray, candidates: np.ndarray) -> int:
    """Index of the candidate feature set that best matches the reference set.

    The score of a candidate is the mean, over the reference rows, of the highest cosine
    similarity to any candidate row (how well every reference point finds a partner).

    Parameters
    ----------
    reference : (n, C) float32
        Features of the reference instance (e.g. the anchor at angle 0).
    candidates : (R, m, C) float32
        Features of another instance under R crop rotations.

    Returns
    -------
    int
        In [0, R); ties go to the lowest index.
    """
    ref = reference / np.maximum(np.linalg.norm(reference, axis=1, keepdims=True), 1e-12)
    cand = candidates / np.maximum(np.linalg.norm(candidates, axis=2, keepdims=True), 1e-12)
    with threadpool_limits(limits=1, user_api="blas"):  # the same bits at any thread count
        similarity = np.matmul(ref, cand.transpose(0, 2, 1))  # (R, n, m), one GEMM per rotation
    scores = similarity.max(axis=2).mean(axis=1)
    return int(np.argmax(scores))


def sample_grid(grid: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Bilinear sampling of a token grid, clamped at the border.

    Parameters
    ----------
    grid : (h, w, C) float32
        Token grid; token (i, j) covers crop pixels [14 j, 14 (j + 1)) x [14 i, 14 (i + 1)),
        its centre at pixel (14 j + 6.5, 14 i + 6.5).
    xy : (n, 2) float64
        Crop pixel coordinates (x, y).

    Returns
    -------
    (n, C) float32
    """
    h, w = grid.shape[:2]
    gx = np.clip((xy[:, 0] - (PATCH - 1) / 2.0) / PATCH, 0.0, w - 1.0)
    gy = np.clip((xy[:, 1] - (PATCH - 1) / 2.0) / PATCH, 0.0, h - 1.0)
    x0 = np.minimum(np.floor(gx).astype(np.int64), max(w - 2, 0))
    y0 = np.minimum(np.floor(gy).astype(np.int64), max(h - 2, 0))
    x1, y1 = np.minimum(x0 + 1, w - 1), np.minimum(y0 + 1, h - 1)
    fx = (gx - x0)[:, None].astype(np.float32)
    fy = (gy - y0)[:, None].astype(np.float32)
    top = grid[y0, x0] * (1 - fx) + grid[y0, x1] * fx
    bottom = grid[y1, x0] * (1 - fx) + grid[y1, x1] * fx
    return top * (1 - fy) + bottom * fy


def normalise(crops: np.ndarray) -> np.ndarray:
    """(b, S, S, 3) uint8 RGB -> (b, 3, S, S) float32 ImageNet-normalised."""
    x = (crops.astype(np.float32) / 255.0 - IMAGENET_MEAN) / IMAGENET_STD
    return np.ascontiguousarray(x.transpose(0, 3, 1, 2))


class ViTExtractor:
    """Patch-token features from an ONNX ViT with 14 px patches.

    Model contract: first input NCHW float32 (ImageNet-normalised RGB; H, W dynamic or
    equal to ``crop_size``); first output either tokens (batch, prefix + h*w, C), where
    the ``prefix`` leading tokens (CLS, registers) are dropped, or a map (batch, C, h, w),
    with h = H / 14, w = W / 14.

    Parameters
    ----------
    path : str or pathlib.Path
        ONNX file (e.g. :func:`prose.features.vit_model.default_vit`).
    crop_size : int, optional
        Side of the square crop in pixels, a multiple of 14 (224 -> 16 x 16 tokens).
    padding : float, optional
        Crop padding as a fraction of the mask's longer bounding-box side.
    batch_size : int, optional
        Crops per inference call (1 if the model's batch axis is fixed to 1).
    providers : sequence of str, optional
        onnxruntime providers; default CUDA when available, then CPU.
    threads : int, optional
        onnxruntime intra-op threads; default :data:`prose.onnx_session.INTRA_OP_THREADS`.
    """

    def __init__(
        self,
        path,
        *,
        crop_size: int = 224,
        padding: float = 0.1,
        batch_size: int = 8,
        providers: Sequence[str] | None = None,
        threads: int = INTRA_OP_THREADS,
    ):
        if crop_size <= 0 or crop_size % PATCH:
            raise ValueError(f"crop_size must be a positive multiple of {PATCH}; got {crop_size}")
        self.path = Path(path)
        self.crop_size = crop_size
        self.padding = padding
        self._session = make_session(self.path, providers=providers, what="appearance model", threads=threads)
        first = self._session.get_inputs()[0]
        if len(first.shape) != 4:
            raise ValueError(f"appearance model {self.path} must take an NCHW image; got input shape {first.shape}")
        self._input = first.name
        self.batch_size = 1 if first.shape[0] == 1 else batch_size

    def tokens(self, crops: np.ndarray) -> np.ndarray:
        """Token grids of a stack of crops.

        Parameters
        ----------
        crops : (b, S, S, 3) uint8
            RGB crops, S = ``crop_size``.

        Returns
        -------
        (b, S/14, S/14, C) float32
        """
        side = self.crop_size // PATCH
        grids = []
        for start in range(0, len(crops), self.batch_size):
            out = np.asarray(self._session.run(None, {self._input: normalise(crops[start : start + self.batch_size])})[0])
            if out.ndim == 3 and out.shape[1] >= side * side:
                grid = out[:, out.shape[1] - side * side :].reshape(out.shape[0], side, side, -1)
            elif out.ndim == 4 and out.shape[2:] == (side, side):
                grid = out.transpose(0, 2, 3, 1)
            else:
                raise ValueError(
                    f"appearance model {self.path} must output (batch, prefix + {side * side}, C) tokens or a "
                    f"(batch, C, {side}, {side}) map for {self.crop_size} px crops; got shape {out.shape}"
                )
            grids.append(grid.astype(np.float32))
        return np.concatenate(grids, axis=0)

    def __call__(
        self,
        image: np.ndarray,
        masks: Sequence[np.ndarray],
        pixels: Sequence[np.ndarray],
        angles_rad: Sequence[float] = (0.0,),
    ) -> list[np.ndarray]:
        """Appearance features at the given pixels of every instance, for every crop rotation.

        :meth:`crop_grids` then :meth:`sample`.

        Parameters
        ----------
        image : (H, W, 3) or (H, W) uint8
            RGB or gray image.
        masks : sequence of (H, W) bool
            Instance masks (crop boxes), none empty.
        pixels : sequence of (n_i, 2) float64
            Pixels (u, v) at which to sample each instance's tokens.
        angles_rad : sequence of float, optional
            In-plane rotations of the crop (:func:`crop_transform`); each instance is run
            once per angle.

        Returns
        -------
        list of (R, n_i, C) float32
            R = ``len(angles_rad)``; entry r holds the features under rotation r.
        """
        grids, boxes = self.crop_grids(image, masks, angles_rad)
        return self.sample(grids, boxes, pixels, angles_rad)

    def crop_grids(
        self,
        image: np.ndarray,
        masks: Sequence[np.ndarray],
        angles_rad: Sequence[float] = (0.0,),
    ) -> tuple[np.ndarray, list[tuple[float, float, float]]]:
        """Token grids of every instance's crop under every rotation (arguments as :meth:`__call__`).

        Returns
        -------
        grids : (n, R, S/14, S/14, C) float32
        boxes : list of (x0, y0, side)
            The crop box of each instance (:func:`square_box`).
        """
        rgb = np.repeat(image[:, :, None], 3, axis=2) if image.ndim == 2 else image
        boxes = [square_box(m, self.padding) for m in masks]
        crops = np.stack([crop_resize(rgb, box, self.crop_size, a) for box in boxes for a in angles_rad])
        grids = self.tokens(crops)
        return grids.reshape(len(boxes), len(angles_rad), *grids.shape[1:]), boxes

    def sample(
        self,
        grids: np.ndarray,
        boxes: Sequence[tuple[float, float, float]],
        pixels: Sequence[np.ndarray],
        angles_rad: Sequence[float] = (0.0,),
    ) -> list[np.ndarray]:
        """Sample the grids of :meth:`crop_grids` at each instance's pixels, list of (R, n_i, C) float32."""
        return [
            np.stack([
                sample_grid(grid, to_crop_coordinates(px, box, self.crop_size, a))
                for grid, a in zip(instance_grids, angles_rad)
            ])
            for instance_grids, box, px in zip(grids, boxes, pixels)
        ]

