"""PRENCH metadata choices of a scenario: the overlap definition, a difficulty mix to reach, an
instance-count distribution."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from binsim.bop.prench_entries import annotate_image, overlap_kind
from binsim.generation.dataset import generate_and_write_scene, generate_dataset, prepare_dataset
from binsim.generation.limits import HELD_BYTES_PER_PX, MASK_BYTES_PER_PX, scene_memory_bytes
from binsim.generation.pipeline import GenerateOptions, balanced_target, compose_scene
from binsim.generation.prench_mix import choose_candidate, format_mix, mix_distance, mix_summary, pair_counts
from binsim.generation.scenario import ConfigError, scenario_from_dict
from binsim.runner.problems import checked_entries

TARGET = {"easy": 0.2, "medium": 0.3, "hard": 0.5}


def _pairs(*difficulties):
    return [{"pairs": [{"difficulty": d} for d in difficulties]}]


def test_pair_counts_and_distance():
    assert pair_counts(_pairs("easy", "hard", "hard")).tolist() == [1, 0, 2]
    assert mix_distance([1, 0, 2], [1 / 3, 0.0, 2 / 3]) == pytest.approx(0.0)
    assert mix_distance([2, 0, 0], [0.0, 0.0, 1.0]) == pytest.approx(2.0)
    assert mix_distance([0, 0, 0], [0.2, 0.3, 0.5]) == 2.0  # no pairs: the farthest


def test_the_candidate_closest_to_the_target_wins_and_ties_go_to_the_first():
    target = [0.2, 0.3, 0.5]
    assert choose_candidate([[6, 1, 2], [0, 3, 6], [1, 2, 3]], target) == 2
    assert choose_candidate([[0, 0, 0], [1, 1, 1], [2, 2, 2]], target) == 1  # a scene without pairs is last
    assert choose_candidate([[0, 0, 0], [0, 0, 0]], target) == 0


def test_mix_summary_reports_target_acceptance_and_achieved():
    summary = mix_summary([0.2, 0.3, 0.5], 4, scenes=3, views=6, counts=[2, 3, 5])
    assert summary["achieved"] == {"easy": 0.2, "medium": 0.3, "hard": 0.5} and summary["distance"] == 0.0
    assert (summary["scenes_built"], summary["views_rendered"], summary["acceptance_rate"]) == (12, 24, 0.25)
    assert "20.0 / 30.0 / 50.0 over 10 pairs (target 20.0 / 30.0 / 50.0" in format_mix(summary)
    plain = mix_summary(None, 1, scenes=1, views=1, counts=[0, 0, 0])
    assert plain["achieved"] is None and plain["acceptance_rate"] == 1.0
    assert format_mix(plain) == "PRENCH mix easy / medium / hard %: - over 0 pairs"


@pytest.fixture(scope="module")
def mixed(tmp_path_factory, tiny_scenario):
    """Six tiny scenes of two views, each the best of three candidates for a hard-heavy mix."""
    os.environ.setdefault("XDG_CACHE_HOME", str(tmp_path_factory.getbasetemp() / "xdg-cache"))
    scenario = tiny_scenario(images_per_scene=2, prench={"mix": TARGET, "candidates": 3})
    root = tmp_path_factory.mktemp("mixed")
    return scenario, root, generate_dataset(scenario, root, scenes=6)


def test_a_mix_target_moves_the_written_pairs_to_it_and_is_reported(mixed):
    scenario, root, manifest = mixed
    report = manifest["prench_mix"]
    written = np.zeros(3, dtype=np.int64)
    natural = np.zeros(3, dtype=np.int64)  # candidate 0 of each scene: what binsim writes without a mix
    for name, marker in manifest["scenes"].items():
        table = json.loads((root / "test" / name / "prench.json").read_text())
        counts = pair_counts(e for entries in table.values() for e in entries)
        assert counts.tolist() == marker["prench_mix"]["candidate_pairs"][marker["prench_mix"]["chosen"]]
        written += counts
        natural += marker["prench_mix"]["candidate_pairs"][0]
    assert report["pairs"] == dict(zip(("easy", "medium", "hard"), written.tolist()))
    assert report["target"] == TARGET and report["candidates"] == 3 and report["acceptance_rate"] == 0.3333
    assert (report["scenes_built"], report["scenes_written"], report["views_written"]) == (18, 6, 12)
    target = list(TARGET.values())
    # the stated tolerance on this small set (about 30 pairs): L1 <= 0.3, and closer than without a mix
    assert report["distance"] == pytest.approx(mix_distance(written, target), abs=1e-4)
    assert report["distance"] <= 0.3 < mix_distance(natural, target)


def test_a_mixed_scene_is_the_same_built_alone_in_another_process_order(mixed, tmp_path):
    scenario, root, _ = mixed
    prepare_dataset(scenario, tmp_path)
    scenario_json = json.dumps(scenario.to_dict(), sort_keys=True)
    generate_and_write_scene(scenario_json, scenario.source, str(tmp_path), 4, GenerateOptions())
    alone, together = tmp_path / "test" / "000004", root / "test" / "000004"
    files = sorted(p.relative_to(together) for p in together.rglob("*") if p.is_file())
    assert files == sorted(p.relative_to(alone) for p in alone.rglob("*") if p.is_file())
    for name in files:
        assert (alone / name).read_bytes() == (together / name).read_bytes(), name


def test_prench_config_round_trips_and_defaults_to_the_symmetric_overlap(tiny_scenario):
    default = tiny_scenario()
    assert default.prench.overlap == "symmetric" and default.prench.mix is None
    assert default.to_dict()["prench"] == {"overlap": "symmetric"}
    mixed = tiny_scenario(prench={"overlap": "plain", "mix": {"easy": 0.396, "medium": 0.441, "hard": 0.159}})
    assert mixed.prench.mix == pytest.approx((0.39759, 0.44277, 0.15964), abs=1e-5)  # normalised (sum 0.996)
    assert mixed.to_dict()["prench"]["candidates"] == 4
    assert scenario_from_dict(mixed.to_dict(), source="x.yaml") == mixed


def test_prench_entries_record_their_overlap_and_old_ones_read_as_plain(mixed, tiny_scenario):
    _, root, _ = mixed
    entries = json.loads((root / "test" / "000000" / "prench.json").read_text())["0"]
    assert entries and all(overlap_kind(e) == "symmetric" for e in entries)
    old = [{k: v for k, v in e.items() if k != "overlap_kind"} for e in entries]
    checked_entries(old, "old.json", 10)  # accepted without the field
    assert all(overlap_kind(e) == "plain" for e in old)


def test_an_unknown_overlap_is_refused_by_name():
    with pytest.raises(ValueError, match=r"`overlap` must be one of \['symmetric', 'plain'\]; got 'mirror'"):
        annotate_image([1, 1], np.tile(np.eye(4), (2, 1, 1)), np.eye(3), np.zeros((2, 4, 4), bool), np.zeros((4, 4)),
                       [1.0, 1.0], {}, overlap="mirror")


def test_an_instance_distribution_is_drawn_from_and_the_range_form_draws_as_before(tiny_scenario):
    scenario = tiny_scenario(instances={"values": [3, 7], "weights": [1, 3]})
    assert scenario.instances == (3, 7) and scenario.instance_distribution == ((3, 0.25), (7, 0.75))
    assert scenario.to_dict()["instances"] == {"values": [3, 7], "weights": [0.25, 0.75]}
    assert scenario_from_dict(scenario.to_dict(), source="x.yaml") == scenario
    counts = [len(compose_scene(scenario, rng=np.random.default_rng(i), scene_index=i)[0]) for i in range(400)]
    assert set(counts) == {3, 7} and counts.count(7) / 400 == pytest.approx(0.75, abs=0.06)
    assert counts == [len(compose_scene(scenario, rng=np.random.default_rng(i), scene_index=i)[0]) for i in range(400)]
    plain = tiny_scenario(instances=[3, 6])
    assert "instance_distribution" not in plain.to_dict() and plain.to_dict()["instances"] == [3, 6]
    for seed in range(20):  # the [min, max] form makes exactly today's draws
        rng, expected = np.random.default_rng(seed), np.random.default_rng(seed)
        n_targets = int(expected.integers(1, 2))
        expected.choice(1, size=n_targets, replace=False)
        assert len(compose_scene(plain, rng=rng, scene_index=seed)[0]) == int(expected.integers(3, 7))


def test_an_object_with_its_own_instances_draws_them_and_the_others_draw_the_scenarios(tiny_scenario):
    objects = [{"family": "hex_nut", "instances": {"values": [20, 30], "weights": [1, 1]}},
               {"family": "spur_gear", "instances": [2, 3]}, {"family": "hex_bolt"}]
    scenario = tiny_scenario(objects=objects, instances=[5, 6])
    assert scenario.counts_of(1).distribution == ((20, 0.5), (30, 0.5)) and scenario.counts_of(2).span == (2, 3)
    assert scenario.counts_of(3).span == (5, 6) and scenario.max_instances_per_target == 30
    assert scenario_from_dict(scenario.to_dict(), source="x.yaml") == scenario
    assert "instances" not in scenario.to_dict()["objects"][2]  # no own counts: the entry is as before
    allowed = {1: {20, 30}, 2: {2, 3}, 3: {5, 6}}
    for seed in range(30):
        obj_ids, _ = compose_scene(scenario, rng=np.random.default_rng(seed), scene_index=seed)
        assert len(set(obj_ids)) == 1 and len(obj_ids) in allowed[obj_ids[0]]


def test_balanced_draws_take_every_object_once_per_block_and_random_draws_as_before(tiny_scenario):
    families = ["hex_nut", "spur_gear", "hex_bolt", "l_bracket"]
    scenario = tiny_scenario(objects=[{"family": f} for f in families], object_draw="balanced")
    drawn = [compose_scene(scenario, rng=np.random.default_rng(i), scene_index=i)[0][0] for i in range(12)]
    assert all(sorted(drawn[b:b + 4]) == [1, 2, 3, 4] for b in (0, 4, 8))
    assert len({tuple(drawn[b:b + 4]) for b in (0, 4, 8)}) > 1  # each block draws its own order
    assert drawn == [balanced_target(0, i, 4) for i in range(12)]  # the scene index and seed alone fix it
    assert scenario.to_dict()["object_draw"] == "balanced" and scenario_from_dict(scenario.to_dict()) == scenario
    plain = tiny_scenario(objects=[{"family": f} for f in families])
    assert "object_draw" not in plain.to_dict()  # the default leaves existing fingerprints as they were
    with pytest.raises(ConfigError, match=r"tiny.yaml: object_draw = balanced needs targets_per_scene: 1; got \[1, 2\]"):
        tiny_scenario(objects=[{"family": f} for f in families], object_draw="balanced", targets_per_scene=[1, 2])


def test_an_objects_bad_instances_are_refused_by_key(tiny_scenario):
    with pytest.raises(ConfigError, match=r"tiny.yaml: objects\[0\].instances must be an integer or a \[min, max\]"):
        tiny_scenario(objects=[{"family": "hex_nut", "instances": "many"}])
    with pytest.raises(ConfigError, match=r"objects\[0\].instances.values must be a non-empty list of distinct"):
        tiny_scenario(objects=[{"family": "hex_nut", "instances": {"values": [0], "weights": [1]}}])


def test_a_mix_target_counts_two_held_scenes_in_the_memory_estimate(tiny_scenario):
    plain = tiny_scenario(images_per_scene=2)
    mixed = tiny_scenario(images_per_scene=2, prench={"mix": TARGET})
    held_per_px = 2 * (HELD_BYTES_PER_PX + MASK_BYTES_PER_PX * 4)  # two views, up to 4 instances
    assert scene_memory_bytes(mixed) - scene_memory_bytes(plain) == 160 * 120 * held_per_px
