"""Bad input to the asset library fails with messages that name what is wrong."""

from __future__ import annotations

import numpy as np
import pytest

import assets_procedural as ap


def test_unknown_family_lists_the_known_ones():
    with pytest.raises(ap.UnknownFamilyError, match="unknown object family 'teapot'.*hex_nut"):
        ap.recipe("teapot")


def test_out_of_range_parameter_names_family_parameter_and_range():
    with pytest.raises(ap.ParamError, match=r"'hex_nut'.*'across_flats' = 0.5.*\[0.02, 0.06\] m"):
        ap.recipe("hex_nut").visual({"across_flats": 0.5}, np.random.default_rng(0))


def test_unknown_parameter_lists_allowed():
    with pytest.raises(ap.ParamError, match=r"unknown parameter\(s\) \['colour'\]; allowed: \["):
        ap.recipe("soda_can").visual({"colour": 1}, np.random.default_rng(0))


def test_non_numeric_parameter():
    with pytest.raises(ap.ParamError, match="'radius' must be a number; got 'big'"):
        ap.recipe("soda_can").visual({"radius": "big"}, np.random.default_rng(0))


def test_visual_model_arrays_are_read_only():
    _, visual, _ = ap.recipe("soda_can").visual(None, np.random.default_rng(0))
    with pytest.raises(ValueError):
        visual.vertices_m[0, 0] = 1.0
