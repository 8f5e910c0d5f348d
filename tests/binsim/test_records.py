"""``binsim.runner.records``: the typed pair record, its JSON form and the JSONL batches."""

from __future__ import annotations

import hashlib
import json
import re

import numpy as np
import pytest

from binsim.bop.reader import BopFormatError
from binsim.eval.target_errors import PoseErrors
from binsim.runner.records import PairRecord, append_batches, read_records, repair_records, scan_records


def _record(scene_id=0, method="m", estimated=True):
    errors = PoseErrors(0.01, 2.0, 0.02, 0.01, 5.0, 0.003, vsd=np.array([0.1, np.inf])) if estimated else \
        PoseErrors.missing(n_taus=2)
    pose = np.eye(4)
    pose[:3, 3] = [0.1, 0.0, 0.5]
    return PairRecord(
        method=method, scene_id=scene_id, im_id=3, obj_id=1, anchor=0, gt_id=2, difficulty="hard", overlap=0.2,
        inst_count=4, im_width_px=160, diameter_m=0.05, symmetric=True, visib_fract=0.7, errors=errors,
        pose_abs=pose if estimated else None, confidence=0.9 if estimated else None,
        failed=None if estimated else "no inliers", time_s=0.5, timings_s={"ransac": 0.2},
    )


@pytest.mark.parametrize("estimated", [True, False])
def test_json_round_trip(estimated):
    record = _record(estimated=estimated)
    back = PairRecord.from_json(json.loads(json.dumps(record.to_json())))
    assert back.to_json() == record.to_json()
    assert back.key == (0, 3, 1, 0, 2) and back.image == (0, 3)
    target = back.target()
    assert target.difficulty == "hard" and target.inst_count == 4 and target.errors.estimated is estimated
    assert np.isinf(back.errors.vsd[1]) and (back.pose_abs is None) is (not estimated)


def test_records_written_before_the_relative_rotation_read_without_it():
    data = _record().to_json()
    assert data.pop("relative_rotation_deg") is None
    assert PairRecord.from_json(data).relative_rotation_deg is None
    turned = PairRecord.from_json({**_record().to_json(), "relative_rotation_deg": 135.5})
    assert turned.relative_rotation_deg == 135.5 and turned.to_json()["relative_rotation_deg"] == 135.5


def test_a_bad_field_is_named():
    data = _record().to_json()
    del data["visib_fract"]
    with pytest.raises(BopFormatError, match="line 7: missing field 'visib_fract'"):
        PairRecord.from_json(data, where="records.jsonl line 7")


def _lines(path):
    return path.read_text().splitlines()


def test_a_batch_ends_with_its_id_count_and_checksum(tmp_path):
    path = tmp_path / "records.jsonl"
    append_batches(path, {"m": [_record(0), _record(0)]}, scene_id=0)
    end = json.loads(_lines(path)[-1])
    body = "".join(line + "\n" for line in _lines(path)[:2]).encode()
    assert end == {"done": True, "batch": "0:m", "scene_id": 0, "method": "m", "records": 2,
                   "sha256": hashlib.sha256(body).hexdigest()}
    assert set(scan_records(path).batches) == {(0, "m")} and len(read_records(path)) == 2


def test_a_torn_tail_and_a_batch_cut_short_are_dropped_and_not_counted_after_a_resume(tmp_path):
    """The issue's case: a kill tore the last batch, the resume appended it whole: 2 pairs, not 3."""
    path = tmp_path / "records.jsonl"
    append_batches(path, {"m": [_record(0)]}, scene_id=0)
    with open(path, "a") as handle:  # a kill while scene 1 was written: one record whole, one torn
        handle.write(json.dumps(_record(1).to_json()) + "\n" + '{"meth')
    assert [r.scene_id for r in read_records(path)] == [0]
    scan = repair_records(path)
    assert [m.split(": ")[1] for m in scan.dropped] == [
        "a torn last line (an interrupted write), cut",
        "records without their batch's end line (an interrupted run), dropped; they are evaluated again"]
    assert "line 4" in scan.dropped[0] and "line 3:" in scan.dropped[1]
    assert len(_lines(path)) == 2 and path.read_text().endswith("\n")
    append_batches(path, {"m": [_record(1)]}, scene_id=1)
    assert [r.scene_id for r in read_records(path)] == [0, 1]
    assert repair_records(path).dropped == ()


def test_the_batches_of_one_task_are_written_together_each_with_its_end_line(tmp_path):
    path = tmp_path / "records.jsonl"
    append_batches(path, {"m": [_record(0, "m")], "n": [_record(0, "n"), _record(0, "n")]}, scene_id=0)
    ends = [json.loads(line) for line in _lines(path) if '"done"' in line]
    assert [(e["batch"], e["records"]) for e in ends] == [("0:m", 1), ("0:n", 2)]
    assert set(scan_records(path).batches) == {(0, "m"), (0, "n")} and len(read_records(path)) == 3


def test_a_repeated_batch_is_dropped_naming_both(tmp_path):
    path = tmp_path / "records.jsonl"
    append_batches(path, {"m": [_record(0), _record(0)]}, scene_id=0)
    append_batches(path, {"m": [_record(1)]}, scene_id=1)
    path.write_text(path.read_text() + "".join(line + "\n" for line in _lines(path)[:3]))
    scan = repair_records(path)
    assert scan.dropped == (f"{path} lines 6-8: batch 0:m repeats the one ending at line 3, dropped",)
    assert [r.scene_id for r in read_records(path)] == [0, 0, 1] and len(_lines(path)) == 5


@pytest.mark.parametrize("edit, message", [
    (lambda lines: [lines[0].replace('"scene_id": 0', '"scene_id": "zero"'), *lines[1:]],
     r"line 1, field 'scene_id': expected an integer; got 'zero'"),
    (lambda lines: [lines[0].replace('"im_id": 3', '"im_id": 3.5'), *lines[1:]],
     r"line 1, field 'im_id': expected an integer; got 3.5"),
    (lambda lines: [lines[0].replace('"mssd_m": 0.01', '"mssd_m": "x"'), *lines[1:]],
     r"line 1, field 'errors.mssd_m': expected a number or null; got 'x'"),
    (lambda lines: [lines[0].replace('"im_id": 3', '"im_id": 4'), *lines[1:]],
     r"lines 1-3: batch 0:m does not match its field 'sha256' \(edited after it was written\); pass --force"),
    (lambda lines: [lines[0], lines[2]],
     r"line 2, field 'records': batch 0:m counts 2 records, but line 1 before it hold 1"),
    (lambda lines: [lines[0], lines[1], lines[2].replace('"batch": "0:m"', '"batch": "7:m"')],
     r"line 3 \(batch end\), field 'batch': expected '0:m'; got '7:m'"),
    (lambda lines: [lines[0].replace('"scene_id": 0', '"scene_id": 1'), *lines[1:]],
     r"line 1, fields 'scene_id' and 'method': a record of scene 1, method 'm' in batch 0:m"),
    (lambda lines: ["[1, 2]", *lines], r"line 1: expected a JSON object; got \[1, 2\]"),
    (lambda lines: ["not json", *lines], r"line 1: not a JSON record"),
])
def test_an_edited_line_is_refused_naming_file_line_and_field(tmp_path, edit, message):
    path = tmp_path / "records.jsonl"
    append_batches(path, {"m": [_record(0), _record(0)]}, scene_id=0)
    path.write_text("".join(line + "\n" for line in edit(_lines(path))))
    with pytest.raises(BopFormatError, match=f"^{re.escape(str(path))} {message}"):
        read_records(path)
