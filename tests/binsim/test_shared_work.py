"""Methods that share work (``binsim.methods.groups``): grouped by key, run once, records of separate runs."""

from __future__ import annotations

import json
import time
from collections import Counter

import numpy as np
import pytest

import prose.plugin
from binsim.bop.results_csv import format_results_csv
from binsim.methods.base import MethodInput
from binsim.methods.groups import run_group, work_groups
from binsim.methods.registry import get_method
from binsim.runner.evaluate import EvalOptions, evaluate_dataset
from binsim.runner.records import RECORDS_FILE, bop_estimates

#: Fields of a pair record that are wall-clock timings.
TIMINGS = ("time_s", "timings_s")
#: PROSE at the tiny sweep's small settings (scenarios/sweep_tiny.yaml); prose-paper's feature settings differ.
SMALL = {"n_samples": 64, "crop_size": 112, "ransac_iterations": 4000}
METHODS = {"prose-coarse": SMALL, "prose": {**SMALL, "sync_rank": 16}, "prose-paper": SMALL}
SHARED_S, OWN_S = 0.05, 0.01


class Summing:
    """Shares the depth sum of a problem with the methods of its key; its pose moves by that sum plus ``offset``."""

    def __init__(self, key, offset, log, refuse=False):
        self.key, self.offset, self.log, self.refuse = key, offset, log, refuse

    def shared_work_key(self):
        return self.key

    def shared_work(self, problem):
        self.log.append(self.offset)
        time.sleep(SHARED_S)
        if self.refuse:
            raise ValueError("no depth to share")
        return float(problem.depth_m.sum())

    def estimate_with(self, problem, shared):
        time.sleep(OWN_S)
        pose = np.eye(4)
        pose[0, 3] = shared + self.offset
        return {"poses": {1: pose}, "timings_s": {"own": OWN_S}}

    def estimate(self, problem):
        return self.estimate_with(problem, self.shared_work(problem))


class Plain:
    """A method without shared work."""

    def estimate(self, problem):
        return {"poses": {1: np.eye(4)}}


def _problem():
    return MethodInput(image=np.zeros((4, 4), np.uint8), depth_m=np.full((4, 4), 0.5, np.float32), K=np.eye(3),
                       masks=np.ones((2, 4, 4), bool), anchor=0)


def test_methods_are_grouped_by_equal_keys_in_the_order_given():
    log = []
    methods = {"a": Summing("k", 0, log), "plain": Plain(), "b": Summing("k", 1, log), "c": Summing("j", 2, log),
               "d": Summing(None, 3, log), "e": Summing(None, 4, log)}
    assert work_groups(methods) == [("a", "b"), ("plain",), ("c",), ("d",), ("e",)]


def test_a_group_runs_the_shared_work_once_and_gives_each_member_its_separate_output_and_time():
    log = []
    group = {"a": Summing("k", 0.0, log), "b": Summing("k", 0.1, log)}
    together = run_group(group, _problem())
    assert log == [0.0]
    for name, method in group.items():
        (alone, _), = run_group({name: method}, _problem()).values()
        output, seconds = together[name]
        np.testing.assert_array_equal(output.poses[1], alone.poses[1])
        assert output.timings_s == alone.timings_s
        assert seconds >= SHARED_S + OWN_S  # the shared seconds count in every member's time
    assert together["b"][0].poses[1][0, 3] == pytest.approx(8.1)


def test_refused_shared_work_fails_every_member_with_its_message():
    group = {"a": Summing("k", 0, [], refuse=True), "b": Summing("k", 1, [], refuse=True)}
    for output, _ in run_group(group, _problem()).values():
        assert output.poses == {} and output.failed == {1: "ValueError: no depth to share"}


def test_prose_variants_share_when_their_feature_settings_agree():
    names = ("prose", "prose-paper", "prose-coarse", "prose-paper-coarse", "prose-appearance", "fpfh-ransac")
    groups = work_groups({name: get_method(name) for name in names})
    assert groups == [("prose", "prose-coarse"), ("prose-paper", "prose-paper-coarse"), ("prose-appearance",),
                      ("fpfh-ransac",)]


@pytest.fixture(scope="module")
def dataset(tiny_dataset):
    return tiny_dataset(2, instances=[3, 4])


def _untimed(line: str) -> dict:
    """A records line without its timings (and a batch end without its sha256, which covers them)."""
    return {k: v for k, v in json.loads(line).items() if k not in (*TIMINGS, "sha256")}


def _method_lines(path, method) -> list[dict]:
    """The record and batch-end lines of one method in a records file, timings left out."""
    return [entry for entry in map(_untimed, path.read_text().splitlines()) if entry["method"] == method]


def _untimed_csv(records, method) -> list[list[str]]:
    """A method's BOP results CSV rows without the time column."""
    return [row.split(",")[:-1] for row in format_results_csv(bop_estimates(records, method)).splitlines()]


def test_grouped_evaluation_writes_the_records_and_results_of_separate_runs(dataset, tmp_path, monkeypatch):
    options = EvalOptions(vsd=False, method_options=METHODS)
    separate = {m: evaluate_dataset(dataset, [m], tmp_path / "separate" / m, options=options) for m in METHODS}
    calls = []
    shared_work = prose.plugin.ProseMethod.shared_work
    monkeypatch.setattr(prose.plugin.ProseMethod, "shared_work",
                        lambda self, problem: calls.append(self.name) or shared_work(self, problem))
    one_folder = evaluate_dataset(dataset, list(METHODS), tmp_path / "eval", options=options)  # binsim eval
    folders = {m: tmp_path / "stress" / m for m in METHODS}
    evaluate_dataset(dataset, list(METHODS), folders, options=options)  # binsim stress: a folder per method
    problems = len({r.call for r in one_folder})
    # prose-coarse and prose (equal feature settings) share, prose-paper runs alone: two front ends per problem and run
    assert Counter(calls) == {"prose-coarse": 2 * problems, "prose-paper": 2 * problems}
    for m in METHODS:
        alone = tmp_path / "separate" / m
        assert any(r.pose_abs is not None for r in separate[m])
        assert _method_lines(tmp_path / "eval" / RECORDS_FILE, m) == _method_lines(alone / RECORDS_FILE, m)
        assert _method_lines(folders[m] / RECORDS_FILE, m) == _method_lines(alone / RECORDS_FILE, m)
        assert (folders[m] / "fingerprint.json").read_bytes() == (alone / "fingerprint.json").read_bytes()
        assert _untimed_csv(one_folder, m) == _untimed_csv(separate[m], m)
        # every method records the time of every stage it ran, the shared ones included
        timed = {r.call: list(r.timings_s) for r in one_folder if r.method == m}
        assert timed == {r.call: list(r.timings_s) for r in separate[m]}
