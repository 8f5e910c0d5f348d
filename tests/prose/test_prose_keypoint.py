import cv2
import numpy as np

from prose.features.appearance import best_rotation
from prose.features.keypoint import sift_descriptors, to_gray
from prose.matching import nearest_neighbours


def _print_image(rng, size=160):
    """A busy print: smoothed noise (gray, uint8)."""
    noise = rng.uniform(0, 255, (size, size)).astype(np.float32)
    return cv2.GaussianBlur(noise, (0, 0), 1.5).clip(0, 255).astype(np.uint8)


def test_sift_matches_a_quarter_turned_image_under_its_best_orientation():
    rng = np.random.default_rng(0)
    image = _print_image(rng)
    turned = cv2.rotate(image, cv2.ROTATE_90_CLOCKWISE)  # (u, v) -> (size - 1 - v, u)
    pixels = rng.uniform(30, 130, (150, 2))
    moved = np.column_stack([image.shape[0] - 1 - pixels[:, 1], pixels[:, 0]])
    reference = sift_descriptors(image, pixels, 12.0)[0]
    candidates = sift_descriptors(turned, moved, 12.0, [45.0 * r for r in range(8)])
    best = best_rotation(reference, candidates)
    precision = [np.mean(nearest_neighbours(reference, c).target == np.arange(len(pixels))) for c in candidates]
    assert best in (2, 6) and precision[best] > 0.8 and precision[0] < 0.3, precision


def test_to_gray_keeps_gray_and_converts_rgb():
    gray = np.arange(12, dtype=np.uint8).reshape(3, 4)
    assert to_gray(gray) is gray
    assert to_gray(np.repeat(gray[:, :, None], 3, axis=2)).tolist() == gray.tolist()
