"""Label textures: layouts, richness, determinism, print marks and their sources."""

from __future__ import annotations

import numpy as np
import pytest

import assets_procedural as ap
from assets_procedural import print_marks, print_sources
from assets_procedural.texture import PANEL_PX, PLAIN_ROWS, box_label, wrap_label, wrap_uv

CARTON = (0.08, 0.058, 0.14)


def edge_density(image: np.ndarray) -> float:
    """Fraction of horizontally adjacent pixel pairs whose gray value jumps by more than 24 levels."""
    gray = image.astype(np.float64) @ np.array([0.299, 0.587, 0.114])
    return float(np.mean(np.abs(np.diff(gray, axis=1)) > 24.0))


@pytest.mark.parametrize(
    "make",
    [
        lambda rng, r: wrap_label(rng, richness=r, aspect=2.4, height_px=512),
        lambda rng, r: box_label(rng, richness=r, extent_m=CARTON, cell_px=384),
    ],
)
def test_label_is_deterministic_and_plain_at_zero(make):
    a = make(np.random.default_rng(3), 1.0)
    np.testing.assert_array_equal(a, make(np.random.default_rng(3), 1.0))
    assert not np.array_equal(a, make(np.random.default_rng(4), 1.0))
    plain = make(np.random.default_rng(3), 0.0)
    assert plain.reshape(-1, 3).std(axis=0).max() == 0.0


def test_structure_rises_with_richness():
    levels = (0.0, 0.2, 0.5, 1.0)
    wrap = [np.mean([edge_density(wrap_label(np.random.default_rng(s), richness=r, aspect=2.0, height_px=512)) for s in range(3)]) for r in levels]
    box = [np.mean([edge_density(box_label(np.random.default_rng(s), richness=r, extent_m=CARTON, cell_px=384)) for s in range(2)]) for r in levels]
    assert wrap[0] == box[0] == 0.0
    assert all(lo < hi for lo, hi in zip(wrap, wrap[1:])), wrap
    assert all(lo < hi for lo, hi in zip(box, box[1:])), box


def test_sizes_follow_the_label_geometry():
    assert wrap_label(np.random.default_rng(0), richness=0.5, aspect=2.5).shape == (PANEL_PX + PLAIN_ROWS, int(2.5 * PANEL_PX), 3)
    assert wrap_label(np.random.default_rng(0), richness=0.5, aspect=0.3).shape == (PANEL_PX + PLAIN_ROWS, PANEL_PX, 3)
    assert wrap_label(np.random.default_rng(0), richness=0.5, aspect=9.0).shape[1] == 4096
    assert box_label(np.random.default_rng(0), richness=0.5, extent_m=CARTON).shape == (2 * PANEL_PX, 3 * PANEL_PX, 3)


def test_box_panels_all_differ():
    atlas = box_label(np.random.default_rng(1), richness=0.6, extent_m=CARTON, cell_px=256)
    cells = [atlas[r * 256 : (r + 1) * 256, c * 256 : (c + 1) * 256].astype(int) for r in range(2) for c in range(3)]
    for i in range(6):
        for j in range(i + 1, 6):
            assert np.abs(cells[i] - cells[j]).mean() > 5.0, (i, j)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: wrap_label(np.random.default_rng(0), richness=2, aspect=1.0), r"richness must be in \[0, 1\]; got 2"),
        (lambda: wrap_label(np.random.default_rng(0), richness=0.5, aspect=0.0), r"aspect must be > 0"),
        (lambda: box_label(np.random.default_rng(0), richness=0.5, extent_m=(0.1, 0.0, 0.1)), r"extent_m must be 3 positive sizes"),
        (lambda: box_label(np.random.default_rng(0), richness=-0.1, extent_m=CARTON), r"richness must be in \[0, 1\]; got -0.1"),
    ],
)
def test_bad_label_arguments_are_named(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_ean13_encoding():
    assert print_marks.ean13_check_digit("400638133393") == 1
    bars = print_marks.ean13_modules("4006381333931")
    assert bars.shape == (95,)
    as_text = "".join("1" if b else "0" for b in bars)
    assert as_text.startswith("101") and as_text.endswith("101") and as_text[45:50] == "01010"
    # first digit 4 -> parity LGLLGG; second digit 0 in L code is 0001101, third digit 0 in G code 0100111
    assert as_text[3:10] == "0001101" and as_text[10:17] == "0100111"
    # right half: R codes (complements of the L codes); digit 7 is 3: L 0111101 -> R 1000010
    assert as_text[50:57] == "1000010"
    with pytest.raises(ValueError, match="wrong check digit"):
        print_marks.ean13_modules("4006381333932")
    code = print_marks.random_ean13(np.random.default_rng(5))
    assert print_marks.ean13_check_digit(code[:12]) == int(code[12])


def test_qr_like_block_has_three_finders():
    grid = print_marks.qr_like_modules(np.random.default_rng(0), size=25)
    finder = np.ones((7, 7), bool)
    finder[1:6, 1:6] = False
    finder[2:5, 2:5] = True
    for r0, c0 in ((0, 0), (0, 18), (18, 0)):
        np.testing.assert_array_equal(grid[r0 : r0 + 7, c0 : c0 + 7], finder)
    assert not np.array_equal(grid[18:25, 18:25], finder)
    with pytest.raises(ValueError, match="at least 21 modules"):
        print_marks.qr_like_modules(np.random.default_rng(0), size=11)


def test_print_sources_are_installed_with_a_licence():
    for index, source in enumerate(print_sources.PHOTOS):
        image = print_sources.photo(index)
        assert image.ndim == 3 and image.shape[2] == 3 and min(image.shape[:2]) >= 256, source.name
        assert not image.flags.writeable and source.licence
    for index, source in enumerate(print_sources.FONTS):
        assert print_sources.font(index, 20).getlength("Abc") > 10 and source.licence
    missing = print_sources.PackageFile("x", "skimage", "data/no_such_file.png", "none")
    with pytest.raises(FileNotFoundError, match="needs data/no_such_file.png from the package 'skimage'"):
        missing.location()


@pytest.mark.parametrize("family", ["coffee_cup", "juice_carton", "shampoo_bottle", "milk_carton", "soda_can", "cereal_box"])
def test_textured_families_carry_a_full_resolution_label(family):
    _, visual, _ = ap.recipe(family).visual({"label_richness": 0.8}, np.random.default_rng(0))
    assert min(visual.texture_rgb.shape[:2]) >= PANEL_PX
    assert edge_density(visual.texture_rgb) > 0.01


def test_caps_and_insides_of_wrapped_objects_stay_plain():
    """A cup's inside, its floor and a can's lid sample the plain strip under the label."""
    _, cup, _ = ap.recipe("coffee_cup").visual({"label_richness": 1.0}, np.random.default_rng(0))
    texture = cup.texture_rgb
    (v_label, _), plain_v = wrap_uv(texture)
    strip = texture[-PLAIN_ROWS:]
    assert (strip == strip[0, 0]).all()
    tri = cup.vertices_m[cup.faces]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    centre = tri.mean(axis=1)
    inward = np.einsum("fi,fi->f", normal[:, :2], centre[:, :2]) < 0.0
    assert inward.sum() > 50
    np.testing.assert_allclose(cup.uv_corners[inward][:, :, 1], plain_v, atol=1e-6)
    outward_side = ~inward & (np.abs(normal[:, 2]) < 0.1 * np.linalg.norm(normal, axis=1))
    assert (cup.uv_corners[outward_side][:, :, 1] >= v_label - 1e-6).all()
