"""Drop-and-settle: piles end inside the bin, at rest, reproducibly; broken piles are refused."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from binsim.generation.physics import pile_checks
from binsim.generation.scenario import PhysicsConfig
from binsim.generation.physics.model import PileError, build_physics_model
from binsim.generation.physics.settle import settle_pile
from binsim.inspection.physics_bar import bar_asset, bar_cases, run_case
from binsim.inspection.pile_audit import audit_pile
from binsim.generation.physics.release_plan import make_release_plan, place
from binsim.generation.scene import Container

BIN = Container("bin", (0.34, 0.26), 0.12, 0.01)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("asset_name", ["nut_asset", "can_asset"])
def test_pile_settles_inside_the_bin(asset_name, seed, request):
    asset = request.getfixturevalue(asset_name)
    n = 8
    scene, wall_s = settle_pile(
        {1: asset}, [1] * n, [True] * n, BIN, config=PhysicsConfig(), seed_sequence=np.random.SeedSequence(seed)
    )
    assert len(scene.instances) == n and wall_s > 0
    xyz = np.array([inst.pose_world[:3, 3] for inst in scene.instances])
    assert np.all(np.abs(xyz[:, 0]) < 0.17 + 0.01) and np.all(np.abs(xyz[:, 1]) < 0.13 + 0.01)
    assert np.all(xyz[:, 2] > 0.0) and np.all(xyz[:, 2] < 0.12 + asset.diameter_m)
    for inst in scene.instances:
        rot = inst.pose_world[:3, :3]
        np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=1e-9)
    assert 0 < scene.settle_time_s < PhysicsConfig().max_time_s


def test_same_seed_same_pile(nut_asset):
    run = lambda: settle_pile(
        {1: nut_asset}, [1] * 5, [True] * 5, BIN, config=PhysicsConfig(), seed_sequence=np.random.SeedSequence(4)
    )[0]
    a, b = run(), run()
    for x, y in zip(a.instances, b.instances):
        np.testing.assert_array_equal(x.pose_world, y.pose_world)


def test_object_too_large_for_the_bin(can_asset):
    small = Container("bin", (0.08, 0.08), 0.05, 0.01)
    with pytest.raises(PileError, match=r"diameter 0\.13\d m does not fit the container of inner size 0\.080 x 0\.080 m"):
        settle_pile({1: can_asset}, [1], [True], small, config=PhysicsConfig(), seed_sequence=np.random.SeedSequence(0))


def test_zero_instances_is_an_error(nut_asset):
    with pytest.raises(PileError, match="at least one instance"):
        settle_pile({1: nut_asset}, [], [], BIN, config=PhysicsConfig(), seed_sequence=np.random.SeedSequence(0))


def test_a_pile_that_cannot_settle_is_refused_after_retries(nut_asset):
    # speeds that no pile reaches for a window longer than the time allowed
    config = PhysicsConfig(max_time_s=0.2, settle_linear_mps=1e-5, settle_window_s=10.0, max_attempts=2)
    message = r"no valid pile after 2 attempts: attempt 1: the pile did not come to rest within"
    with pytest.raises(PileError, match=message):
        settle_pile({1: nut_asset}, [1] * 4, [True] * 4, BIN, config=config, seed_sequence=np.random.SeedSequence(0))


def test_physics_walls_are_the_rendered_walls(nut_asset):
    physics = build_physics_model({1: nut_asset}, [1], BIN, config=PhysicsConfig())
    rendered = BIN.wall_boxes()[1:]  # what the renderers draw, floor excluded
    assert len(physics.wall_geoms) == len(rendered) == 4
    for geom, (centre, half) in zip(physics.wall_geoms, rendered):
        np.testing.assert_allclose(physics.model.geom_pos[geom], centre)
        np.testing.assert_allclose(physics.model.geom_size[geom], half)
    floor = physics.model.geom("container_floor")
    assert floor.pos[2] + floor.size[2] == pytest.approx(0.0)  # the floor's top is the rendered floor's


@pytest.mark.parametrize(
    "family, count, container",
    [
        ("l_bracket", 14, BIN),
        ("juice_carton", 8, Container("bin", (0.34, 0.26), 0.1, 0.01)),  # a low rim: the guards matter
        ("coffee_cup", 6, BIN),
    ],
)
def test_small_piles_are_at_rest_shallow_inside_and_off_the_rim(family, count, container):
    asset = bar_asset(family)
    scene, _ = settle_pile({1: asset}, [1] * count, [True] * count, container, config=PhysicsConfig(),
                           seed_sequence=np.random.SeedSequence(3))
    audit = audit_pile({1: asset}, scene, config=PhysicsConfig())
    assert (audit.escaped, audit.on_rim, audit.moving) == (0, 0, 0), audit
    assert audit.penetration_m < pile_checks.MAX_PENETRATION_M


def test_release_spots_clear_the_pile_and_each_other():
    radii = np.full(12, 0.03)
    plan = make_release_plan(radii, BIN, rng=np.random.default_rng(0))
    pile = np.array([[0.0, 0.0, 0.03], [0.07, 0.02, 0.03]])
    members = np.arange(12)
    poses = place(plan, members, radii, BIN, pile, np.full(2, 0.03))
    centres = np.vstack([pile, poses[:, :3, 3]])
    gaps = np.linalg.norm(centres[:, None] - centres[None], axis=2) + np.eye(len(centres))
    assert gaps.min() >= 0.06  # no two bounding spheres overlap
    assert np.all(poses[:, 2, 3] >= 0.03)  # nor the floor
    assert np.all(np.abs(poses[:, 0, 3]) <= 0.17 - 0.03) and np.all(np.abs(poses[:, 1, 3]) <= 0.13 - 0.03)
    again = place(make_release_plan(radii, BIN, rng=np.random.default_rng(0)), members, radii, BIN, pile,
                  np.full(2, 0.03))
    np.testing.assert_array_equal(poses, again)


def test_motion_measures_displacement_and_turn():
    before = np.stack([np.eye(4)] * 2)
    after = before.copy()
    after[0, :3, 3] = [0.003, 0.004, 0.0]
    after[1, :3, :3] = [[np.cos(0.1), -np.sin(0.1), 0], [np.sin(0.1), np.cos(0.1), 0], [0, 0, 1]]
    move, turn = pile_checks.motion(before, after)
    np.testing.assert_allclose(move, [0.005, 0.0])
    np.testing.assert_allclose(turn, [0.0, 0.1], atol=1e-9)
    assert not pile_checks.still(before, after)


def test_an_instance_on_the_rim_is_found(nut_asset):
    physics = build_physics_model({1: nut_asset}, [1], BIN, config=PhysicsConfig())
    data = mujoco.MjData(physics.model)
    data.qpos[:3] = [0.17 + 0.005, 0.0, 0.12 + 0.009]  # on the +x wall's top face (the nut is ~24 mm thick)
    mujoco.mj_forward(physics.model, data)
    assert pile_checks.on_rim(physics.model, data, physics.wall_geoms, BIN).tolist() == [0]
    data.qpos[:3] = [0.0, 0.0, 0.012]
    mujoco.mj_forward(physics.model, data)
    assert pile_checks.on_rim(physics.model, data, physics.wall_geoms, BIN).tolist() == []


def test_an_instance_reaching_over_the_rim_without_touching_it_is_found(nut_asset):
    """Held up by its neighbours, a part can hang over the wall without a contact on the rim."""
    physics = build_physics_model({1: nut_asset, 2: nut_asset}, [1, 2], BIN, config=PhysicsConfig())
    data = mujoco.MjData(physics.model)
    data.qpos[:3] = [0.17 - 0.005, 0.0, 0.12 + 0.05]  # 5 cm above the +x wall, its outer half beyond the wall
    data.qpos[7:10] = [0.17 - 0.03, 0.0, 0.012]  # near the same wall, on the floor: inside
    mujoco.mj_forward(physics.model, data)
    assert pile_checks.over_rim(physics.model, data, BIN).tolist() == [0]
    assert pile_checks.on_rim(physics.model, data, physics.wall_geoms, BIN).tolist() == [0]
    assert len(pile_checks.escaped(pile_checks.body_poses(data, 2), BIN)) == 0  # its origin is inside
    data.qpos[:3] = [0.0, 0.0, 0.12 + 0.05]
    mujoco.mj_forward(physics.model, data)
    assert pile_checks.over_rim(physics.model, data, BIN).tolist() == []


def test_a_pile_that_keeps_reaching_over_the_rim_fails_naming_it(nut_asset, monkeypatch):
    from binsim.generation.physics import settle

    calls = []
    monkeypatch.setattr(pile_checks, "over_rim", lambda model, data, container: calls.append(1) or np.array([0]))
    with pytest.raises(PileError, match=r"no valid pile after 2 attempts: attempt 1: instances \[0\] rest on the "
                                         r"rim of the container; attempt 2: instances \[0\]"):
        settle_pile({1: nut_asset}, [1] * 3, [True] * 3, BIN, config=PhysicsConfig(max_attempts=2),
                    seed_sequence=np.random.SeedSequence(0))
    assert len(calls) >= 2 * (settle.REDROPS + 2)  # each attempt dropped it in again REDROPS times, then failed


@pytest.mark.slow
def test_physics_bar_every_realistic_pile_is_valid_on_its_own_seed():
    """Issue 15's bar: 60 piles of six families in a 600 x 400 x 200 mm tote (benchmarks/bench_physics.py)."""
    assets = {}
    for case in bar_cases(10):
        asset = assets.setdefault(case.family, bar_asset(case.family))
        result = run_case(case, asset)
        assert not result.failure, (case, result.failure)
        audit = result.audit
        assert (audit.escaped, audit.on_rim, audit.moving) == (0, 0, 0), (case, audit)
        assert audit.penetration_m < pile_checks.MAX_PENETRATION_M, (case, audit)
