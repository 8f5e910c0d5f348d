"""``binsim eval`` run folders: the fingerprint that guards resuming, and per-scene appending."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from collections import Counter

import pytest

from binsim.bop.reader import BopFormatError
from binsim.cli import main as binsim_main
from binsim.runner.records import RECORDS_FILE, read_records, scan_records
from binsim.runner.evaluate import EvalOptions, evaluate_dataset
from binsim.runner.run_folder import FINGERPRINT_FILE, RunMismatchError

#: Runs ``binsim`` with an oracle that sleeps in each call, so that a test can kill it mid-run.
_SLOW_BINSIM = """
import sys, time
import binsim.methods.sanity as sanity

class Slow(sanity.Oracle):
    def estimate(self, problem):
        time.sleep(1.0)
        return super().estimate(problem)

sanity.make_oracle = lambda **options: Slow()
from binsim.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.fixture(scope="module")
def dataset(generated_dataset, tiny_scenario):
    return generated_dataset("run-folder-ds", tiny_scenario(instances=[3, 3]), 4)


def _batches_so_far(path):
    """Complete batches of a records file another process is writing (a line may be half-written)."""
    try:
        return set(scan_records(path).batches)
    except BopFormatError:
        return set()


def _keys(records):
    return Counter((r.method, *r.key) for r in records)


def test_a_rerun_with_other_options_is_refused_and_force_starts_fresh(dataset, tmp_path):
    first = evaluate_dataset(dataset, ["identity"], tmp_path, scenes=[0], options=EvalOptions(vsd=False))
    fingerprint = json.loads((tmp_path / FINGERPRINT_FILE).read_text())
    assert fingerprint["vsd"] is False and set(fingerprint["methods"]) == {"identity"}
    assert fingerprint["dataset"]["name"] == dataset.name and fingerprint["methods"]["identity"]["code_sha256"]
    with pytest.raises(RunMismatchError, match=r"holds records of another run \(vsd: False here, True now\).*--force"):
        evaluate_dataset(dataset, ["identity"], tmp_path, scenes=[0])
    again = evaluate_dataset(dataset, ["identity"], tmp_path, scenes=[0], force=True)
    assert _keys(again) == _keys(first) and all(r.errors.vsd is not None for r in again)
    assert json.loads((tmp_path / FINGERPRINT_FILE).read_text())["vsd"] is True


def test_a_new_method_joins_the_run_and_another_dataset_is_refused(dataset, tmp_path, generated_dataset, tiny_scenario):
    options = EvalOptions(vsd=False)
    evaluate_dataset(dataset, ["identity"], tmp_path, scenes=[0], options=options)
    both = evaluate_dataset(dataset, ["identity", "oracle"], tmp_path, scenes=[0], options=options)
    assert {r.method for r in both} == {"identity", "oracle"}
    assert set(json.loads((tmp_path / FINGERPRINT_FILE).read_text())["methods"]) == {"identity", "oracle"}
    other = generated_dataset("other-ds", tiny_scenario(instances=[3, 3], seed=5), 1)
    with pytest.raises(RunMismatchError, match=r"dataset\.name: .*dataset\.scenario_fingerprint"):
        evaluate_dataset(other, ["identity"], tmp_path, scenes=[0], options=options)


def test_records_without_a_fingerprint_are_refused_by_the_cli(dataset, tmp_path, capsys):
    (tmp_path / RECORDS_FILE).write_text('{"done": true, "scene_id": 0, "method": "identity"}\n')
    assert binsim_main(["eval", str(dataset), "--method", "identity", "--out", str(tmp_path), "--scenes", "0",
                        "--no-vsd"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"has no {FINGERPRINT_FILE}" in err and "Traceback" not in err


def test_a_killed_eval_resumes_with_every_record_once(dataset, tmp_path):
    """Kill -9 a one-worker ``binsim eval`` after its first scene, rerun: the records equal an
    uninterrupted run's, none twice."""
    run = tmp_path / "run"
    command = [sys.executable, "-c", _SLOW_BINSIM, "eval", str(dataset), "--method", "oracle", "--out", str(run),
               "--no-vsd"]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 300
        while not _batches_so_far(run / RECORDS_FILE) and time.monotonic() < deadline and process.poll() is None:
            time.sleep(0.05)
        process.send_signal(signal.SIGKILL)
    finally:
        process.wait()
    done_at_kill = set(scan_records(run / RECORDS_FILE).batches)
    assert 1 <= len(done_at_kill) < 4, process.stderr.read().decode()[-2000:]
    resumed = evaluate_dataset(dataset, ["oracle"], run, options=EvalOptions(vsd=False))
    reference = evaluate_dataset(dataset, ["oracle"], tmp_path / "reference", options=EvalOptions(vsd=False))
    assert max(_keys(read_records(run / RECORDS_FILE)).values()) == 1
    assert _keys(resumed) == _keys(reference) and {r.scene_id for r in resumed} == {0, 1, 2, 3}


def test_a_records_file_of_garbage_names_the_file(dataset, tmp_path, capsys):
    argv = ["eval", str(dataset), "--method", "identity", "--out", str(tmp_path), "--scenes", "0", "--no-vsd"]
    assert binsim_main(argv) == 0
    (tmp_path / RECORDS_FILE).write_bytes(bytes(range(256)) + b"\n")
    capsys.readouterr()
    assert binsim_main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{tmp_path / RECORDS_FILE} line 1: not a JSON record" in err


def test_an_edited_record_is_refused_and_force_evaluates_everything_again(dataset, tmp_path, capsys):
    argv = ["eval", str(dataset), "--method", "oracle", "--out", str(tmp_path), "--scenes", "0", "--no-vsd"]
    assert binsim_main(argv) == 0
    path = tmp_path / RECORDS_FILE
    fresh = path.read_bytes()
    lines = fresh.decode().splitlines()
    edited = json.loads(lines[0])
    edited["errors"]["mssd_m"] = 0.5
    path.write_text("\n".join([json.dumps(edited), *lines[1:]]) + "\n")
    capsys.readouterr()
    assert binsim_main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{path} lines 1-" in err and "does not match its field 'sha256'" in err
    assert binsim_main([*argv, "--force"]) == 0
    assert [r.errors.mssd_m for r in read_records(path)] == [json.loads(line)["errors"]["mssd_m"] for line in lines[:-1]]


def test_a_torn_tail_is_cut_with_a_warning_line(dataset, tmp_path, capsys):
    argv = ["eval", str(dataset), "--method", "identity", "--out", str(tmp_path), "--scenes", "0", "--no-vsd"]
    assert binsim_main(argv) == 0
    path = tmp_path / RECORDS_FILE
    whole = path.read_bytes()
    path.write_bytes(whole + b'{"method": "iden')
    capsys.readouterr()
    assert binsim_main(argv) == 0
    warnings = [line for line in capsys.readouterr().err.splitlines() if line.startswith("binsim: warning:")]
    torn = len(whole.splitlines()) + 1
    assert warnings == [f"binsim: warning: {path} line {torn}: a torn last line (an interrupted write), cut"]
    assert path.read_bytes() == whole
