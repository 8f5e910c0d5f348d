"""SIFT descriptors at given pixels: a local, well-localised appearance cue beside the ViT's.

ViT tokens are 14 crop pixels apart and carry context; on small, busy prints (a juice carton
100 px long) they localise a point to about one token. A SIFT descriptor (OpenCV) at a
fixed support scaled to the instance's image size looks only at the point's own
neighbourhood. Each non-anchor instance is described under R keypoint orientations and the
one that best matches the anchor is kept (as the ViT crops are, ``best_rotation``).
"""

from __future__ import annotations

from typing import Sequence

import cv2
import numpy as np

from .fuse import l2_normalise

#: Descriptor support (OpenCV keypoint size) as a fraction of the square root of the
#: instance's mask area in pixels (chosen on the tuning scenes: 0.04-0.08 alike, 0.12 and
#: 0.25 worse).
SIFT_SIZE_FRACTION = 0.06


def sift_descriptors(
    gray: np.ndarray, pixels: np.ndarray, size_px: float, angles_deg: Sequence[float] = (0.0,)
) -> np.ndarray:
    """Unit SIFT descriptors at every pixel, under every keypoint orientation.

    Parameters
    ----------
    gray : (H, W) uint8
        Gray image.
    pixels : (n, 2) float64
        Pixels (u, v).
    size_px : float
        Keypoint size (descriptor support) in pixels.
    angles_deg : sequence of float, optional
        Keypoint orientations, degrees (OpenCV's convention).

    Returns
    -------
    (R, n, 128) float32
        Unit rows; R = ``len(angles_deg)``.
    """
    sift = cv2.SIFT_create()
    out = []
    for angle in angles_deg:
        keypoints = [cv2.KeyPoint(float(u), float(v), float(size_px), float(angle)) for u, v in pixels]
        described, descriptors = sift.compute(gray, keypoints)
        if len(described) != len(keypoints):
            raise ValueError(f"SIFT dropped {len(keypoints) - len(described)} of {len(keypoints)} keypoints")
        out.append(l2_normalise(descriptors.astype(np.float32)))
    return np.stack(out)


def to_gray(image: np.ndarray) -> np.ndarray:
    """(H, W, 3) RGB or (H, W) gray uint8 -> (H, W) uint8."""
    return image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
