"""Support planes: the floor is one, the top of a box standing on it is not."""

from __future__ import annotations

import numpy as np
import pytest

from binsim.masks.planes import support_planes
from binsim.masks.segmenter import lift, point_normals

K = np.array([[200.0, 0.0, 80.0], [0.0, 200.0, 60.0], [0.0, 0.0, 1.0]])


def _supports(depth):
    points = lift(depth, K)
    return support_planes(points, point_normals(points), depth > 0, tol_m=0.004, normal_deg=25.0,
                          max_behind_fraction=0.5, rounds=8, min_area_px=150, reach_px=5,
                          rng=np.random.default_rng(0))


@pytest.mark.parametrize("box", [(slice(30, 90), slice(40, 120)), (slice(10, 110), slice(10, 150))])
def test_the_floor_is_a_support_and_a_box_top_with_the_floor_behind_it_is_not(box):
    """Whether the box top (10 cm above the floor) is smaller or larger than the floor left in view."""
    depth = np.full((120, 160), 0.8)
    depth[box] = 0.7
    supports = _supports(depth)
    assert supports[depth == 0.8].mean() > 0.95 and not supports[depth == 0.7].any()


def test_a_box_top_alone_in_view_is_a_support():
    """With nothing behind it a plane is what things rest on: the rule is about what lies behind."""
    assert _supports(np.full((120, 160), 0.7)).all()
