"""Lighting presets: validation, colour temperatures, per-view sampling, rendering."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from binsim.generation.camera import Camera, look_at
from binsim.generation.scenario import ConfigError, scenario_from_dict
from binsim.generation.lighting import PRESETS, LightingConfig, colour_of_temperature, sample_lighting
from binsim.io.messages import BinsimWarning

CAMERA = Camera(
    K=np.array([[300.0, 0, 79.5], [0, 300.0, 59.5], [0, 0, 1]]), width=160, height=120,
    world_to_cam=look_at(np.array([0.3, -0.4, 0.6]), np.zeros(3)),
)


def _scenario(lighting):
    return scenario_from_dict({"name": "l", "objects": [{"family": "hex_nut"}], "lighting": lighting}, source="l.yaml")


def test_lighting_section_is_validated_with_the_key_named():
    config = _scenario({"presets": ["window"], "intensity": [0.5, 0.7], "colour_temperature_k": [3000, 3500], "shadows": False}).lighting
    assert config == LightingConfig(presets=("window",), intensity=(0.5, 0.7), colour_temperature_k=(3000.0, 3500.0), shadows=False)
    assert _scenario({"presets": "ring_light"}).lighting.presets == ("ring_light",)
    with pytest.raises(ConfigError, match=r"l.yaml: lighting.presets contains 'disco', not a preset; allowed: \['overhead_lamp'"):
        _scenario({"presets": ["disco"]})
    with pytest.raises(ConfigError, match=r"lighting.colour_temperature_k = \[100, 200\] must satisfy 1500.0 <= min"):
        _scenario({"colour_temperature_k": [100, 200]})
    with pytest.raises(ConfigError, match=r"lighting.shadows must be true or false; got 'yes'"):
        _scenario({"shadows": "yes"})
    with pytest.raises(ConfigError, match=r"lighting: unknown key\(s\) \['lights'\]"):
        _scenario({"lights": [1, 3]})


@pytest.mark.parametrize("lighting, expected", [
    ({"intensity": 0}, "l.yaml: lighting.intensity = [0.0, 0.0] turns every lamp off in every view: those images are "
                       "lit by the ambient light alone"),
    ({"intensity": [0, 0], "ambient": 0}, "in every view: those images are black (ambient 0 too)"),
    ({"intensity": [0, 1]}, "lighting.intensity = [0.0, 1.0] turns every lamp off in views drawn near 0"),
])
def test_lamps_at_intensity_zero_are_warned_of(lighting, expected):
    with pytest.warns(BinsimWarning) as caught:
        _scenario(lighting)
    assert len(caught) == 1 and expected in str(caught[0].message)


def test_lamps_above_zero_give_no_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _scenario({"intensity": [0.1, 0.2]})


def test_colour_temperature_runs_from_warm_to_cool():
    warm, daylight, sky = (colour_of_temperature(k) for k in (2700.0, 6500.0, 10000.0))
    assert warm[0] == 1.0 and warm[2] < 0.5  # incandescent: red-orange
    assert np.all(daylight > 0.9)  # about white
    assert sky[2] == 1.0 and sky[0] < 0.85  # blue sky
    with pytest.raises(ValueError, match="colour temperature must be in"):
        colour_of_temperature(500.0)


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_each_preset_samples_deterministic_world_lights(name):
    config = LightingConfig(presets=(name,))
    a = sample_lighting(config, CAMERA, np.zeros(3), rng=np.random.default_rng(4))
    b = sample_lighting(config, CAMERA, np.zeros(3), rng=np.random.default_rng(4))
    assert [(l.direction.tolist(), l.diffuse, l.colour_rgb) for l in a.lights] == [(l.direction.tolist(), l.diffuse, l.colour_rgb) for l in b.lights]
    assert a.lights and 0.0 <= a.ambient <= 1.0
    for light in a.lights:
        assert np.isclose(np.linalg.norm(light.direction), 1.0)
        if light.is_spot:  # spot lights point at the scene (or along the camera axis)
            to_centre = -light.position_m / np.linalg.norm(light.position_m)
            assert light.direction @ to_centre > 0.8


def test_shadows_can_be_switched_off_and_colour_overridden():
    config = LightingConfig(presets=("overhead_lamp",), shadows=False, colour_temperature_k=(6500.0, 6500.0))
    lights = sample_lighting(config, CAMERA, np.zeros(3), rng=np.random.default_rng(0)).lights
    assert not any(l.shadows for l in lights)
    assert all(np.allclose(l.colour_rgb, colour_of_temperature(6500.0)) for l in lights)
    with_shadows = sample_lighting(LightingConfig(presets=("overhead_lamp",)), CAMERA, np.zeros(3), rng=np.random.default_rng(0))
    assert any(l.shadows for l in with_shadows.lights)


@pytest.mark.parametrize("backend", ["mujoco", "pyrender"])
def test_lamps_cast_shadows_on_the_floor(backend, request):
    """A cube lit from one side darkens the floor beside it only when its lamp casts shadows."""
    from binsim.generation.lighting import Light, Lighting
    from binsim.generation.render import open_renderer
    from binsim.generation.scene import Container, InstanceState, SceneState

    nut = request.getfixturevalue("nut_asset")
    pose = np.eye(4)
    pose[2, 3] = 0.03
    scene = SceneState((InstanceState(1, pose),), Container("table", (0.3, 0.3), 0.0, 0.01), 0.0, 1)
    camera = Camera(K=CAMERA.K, width=160, height=120, world_to_cam=look_at(np.array([0.0, -0.01, 0.5]), np.zeros(3)))
    images = []
    for shadows in (False, True):
        light = Light(direction=np.array([1.0, 0.0, -1.0]), diffuse=0.8, shadows=shadows)
        with open_renderer(backend, {1: nut}, scene, width=160, height=120) as renderer:
            frame = renderer.render(camera, Lighting(lights=(light,), ambient=0.1))
        images.append(frame.rgb.astype(float).mean(axis=2))
        floor = frame.instance_ids == 0
    darker = (images[0] - images[1] > 20.0) & floor
    assert darker.sum() > 50, darker.sum()  # the shadow falls on the floor
    cols = np.nonzero(darker)[1]
    assert np.median(cols) > 79.5  # down-light of the part: the light shines towards +x


def test_textured_scene_with_spot_lights_and_shadows_is_byte_identical_per_seed(tmp_path, tiny_scenario, cache_env):
    """Labels, spot lights and shadow maps keep generation deterministic."""
    from binsim.generation.dataset import generate_dataset

    scenario = tiny_scenario(
        objects=[{"family": "soda_can", "params": {"height": 0.09}}], label_richness=1.0, images_per_scene=4, instances=[2, 2],
        placement={"mode": "bin", "inner_size_m": [0.3, 0.24], "wall_height_m": 0.1},
        lighting={"presets": ["overhead_lamp", "window", "ring_light"]},
        camera={"resolution": [160, 120], "fx": 160, "fy": 160, "distance_m": [0.6, 0.65], "elevation_deg": [75, 90]},
    )
    runs = []
    for name in ("a", "b"):
        generate_dataset(scenario, tmp_path / name, scenes=1)
        runs.append({p.relative_to(tmp_path / name): p.read_bytes() for p in sorted((tmp_path / name).rglob("*.png"))})
    assert runs[0] == runs[1] and len(runs[0]) > 4
