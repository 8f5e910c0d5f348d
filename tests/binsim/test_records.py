"""``binsim.runner.records``: the typed pair record, its JSON form and the JSONL batches."""

from __future__ import annotations

import json

import numpy as np
import pytest

from binsim.bop.reader import BopFormatError
from binsim.eval.target_errors import PoseErrors
from binsim.runner.records import PairRecord, append_batches, complete_batches, drop_torn_tail, read_records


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


def test_batches_torn_tail_and_incomplete_batch(tmp_path):
    path = tmp_path / "records.jsonl"
    append_batches(path, {"m": [_record(0), _record(0)]}, scene_id=0)
    # a kill while scene 1 was written: its records without the done line, then a torn line
    with open(path, "a") as handle:
        handle.write(json.dumps(_record(1).to_json()) + "\n" + '{"meth')
    assert [r.scene_id for r in read_records(path)] == [0, 0]
    assert complete_batches(path) == {(0, "m")}
    drop_torn_tail(path)
    assert path.read_text().endswith("\n") and len(path.read_text().splitlines()) == 4
    path.write_text(path.read_text() + "not json\n" + json.dumps({"done": True, "scene_id": 0, "method": "m"}) + "\n")
    with pytest.raises(BopFormatError, match="line 5: not a JSON record"):
        read_records(path)
