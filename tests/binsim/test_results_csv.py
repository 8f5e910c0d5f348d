"""``binsim.bop.results_csv``: the BOP19 results CSV round trip and its millimetres."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from binsim.bop.reader import BopFormatError
from binsim.bop.results_csv import Estimate, duplicate_warnings, format_results_csv, read_results_csv

HEADER = "scene_id,im_id,obj_id,score,R,t,time\n"
ROW = "0,0,1,1.0,1 0 0 0 1 0 0 0 1,0 0 500,0.1\n"


def test_round_trip_keeps_poses_and_writes_millimetres(tmp_path):
    rng = np.random.default_rng(3)
    estimates = []
    for k in range(3):
        pose = np.eye(4)
        pose[:3, :3] = Rotation.random(random_state=rng).as_matrix()
        pose[:3, 3] = rng.uniform(-0.2, 0.6, 3)
        estimates.append(Estimate(0, k, 2, 0.5 + 0.1 * k, pose, 1.25))
    text = format_results_csv(estimates)
    header, first = text.splitlines()[:2]
    assert header == "scene_id,im_id,obj_id,score,R,t,time"
    t_mm = [float(v) for v in first.split(",")[5].split()]
    assert t_mm == pytest.approx(estimates[0].pose[:3, 3] * 1000.0, abs=1e-4)
    path = tmp_path / "m_ds-test.csv"
    path.write_text(text)
    back = read_results_csv(path)
    assert [(e.scene_id, e.im_id, e.obj_id) for e in back] == [(0, k, 2) for k in range(3)]
    for original, read in zip(estimates, back):
        assert read.pose == pytest.approx(original.pose, abs=1e-7)
        assert read.score == pytest.approx(original.score) and read.time_s == pytest.approx(1.25)


def test_unreadable_file_is_named(tmp_path):
    from binsim.bop.reader import BopFormatError

    with pytest.raises(BopFormatError, match="cannot read results file .*nope.csv"):
        read_results_csv(tmp_path / "nope.csv")


@pytest.mark.parametrize(
    "text, message",
    [
        ("scene_id,im_id,obj_id,score,R,t\n" + ROW, r"header lacks column\(s\) \['time'\]"),
        ("im_id,scene_id,obj_id,score,R,t,time\n" + ROW, r"header is 'im_id,scene_id,.*'; expected scene_id,im_id"),
        (HEADER, r"no estimates after the header .*Empty results"),
        (HEADER + "0,0,1,1.0,1 0 0 0 1 0 0 0,0 0 500,0.1\n", r"line 2: field R has 8 numbers; expected 9"),
        (HEADER + "0,0,1,1.0,1 0 0 0 1 0 0 0 1,0 500,0.1\n", r"line 2: field t has 2 numbers; expected 3"),
        (HEADER + "0,0,1,1.0,1 0 0 0 1 0 0 0 1,0 0 500\n", r"line 2: expected 7 comma-separated fields"),
        (HEADER + "0,0,1,1.0,1 0 0 0 1 0 0 0 1,0 0 500,0.1,9\n", r"line 2: expected 7 comma-separated fields"),
        (HEADER + ROW + "0,x,1,1.0,1 0 0 0 1 0 0 0 1,0 0 500,0.1\n", r"line 3: field im_id 'x' is not an integer"),
        (HEADER + "0,0,1,nan,1 0 0 0 1 0 0 0 1,0 0 500,0.1\n", r"line 2: field score 'nan' holds NaN or inf"),
        (HEADER + "0,0,1,1.0,1 0 0 0 1 0 0 0 1,0 inf 500,0.1\n", r"line 2: field t '0 inf 500' holds NaN or inf"),
        (HEADER + "0,0,1,1.0,1 0 0 0 1 0 0 0 1,0 0 500,-inf\n", r"line 2: field time '-inf' holds NaN or inf"),
        (HEADER + "0,0,1,1.0,2 0 0 0 1 0 0 0 1,0 0 500,0.1\n", r"line 2: field R is not a rotation matrix within 0.01"),
        (HEADER + "0,0,1,1.0,-1 0 0 0 1 0 0 0 1,0 0 500,0.1\n", r"line 2: field R is not a rotation .*det -1"),
        (HEADER + ROW + "0,0,2,1.0,1 0 0 0 1 0 0 0 1,0 0 500,0.2\n",
         r"line 3: field time 0.2 differs from line 2's 0.1 for scene 0 image 0"),
        (bytes(range(256)) * 8, r"bad.csv line 2: not UTF-8 text \(byte 128\); expected a BOP19 results CSV"),
        (HEADER + ROW.replace("0 0 500", "0 0 500" + " 1" * 70_000),
         r"bad.csv line 2: not a BOP19 results row \(field larger than field limit \(131072\)\)"),
        (HEADER.encode() + ROW.encode() + b"0,0,1,1.0,\xff\n", r"bad.csv line 3: not UTF-8 text \(byte \d+\)"),
    ],
)
def test_bad_results_csv_names_file_line_and_field(tmp_path, text, message):
    path = tmp_path / "bad.csv"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    with pytest.raises(BopFormatError, match=message):
        read_results_csv(path)


@pytest.mark.parametrize("name, dataset, split, warned", [
    ("oracle_lmo-test.csv", "ds", "test", "the name says dataset-split 'lmo-test'"),
    ("oracle_lmo-test.csv", "lmo", "test", None),
    ("oracle_xyzibd-test.csv", "xyz_ibd", "test", None),
    ("oracle_lmo-val.csv", "lmo", "test", "the name says dataset-split 'lmo-val'"),
    ("results.csv", "lmo", "test", None),
])
def test_a_file_named_for_another_dataset_is_warned_of(name, dataset, split, warned):
    from binsim.bop.results_csv import filename_warning

    message = filename_warning(Path(name), dataset, split)
    assert (message is None) if warned is None else (warned in message and f"against {dataset!r}" in message)


def test_rotations_rounded_to_three_decimals_are_accepted_as_the_nearest_rotation(tmp_path):
    rotation = Rotation.from_euler("xyz", [0.3, -1.1, 2.0]).as_matrix()
    text = " ".join(f"{x:.3f}" for x in rotation.reshape(-1))
    path = tmp_path / "m_ds-test.csv"
    # times within bop_toolkit's 1 ms agree; a negative time means "not given" and is not compared
    path.write_text(HEADER + f"0,0,1,0.5,{text},1 2 300,0.1\n" + f"0,0,2,0.5,{text},1 2 300,0.1004\n"
                    + f"0,0,3,0.5,{text},1 2 300,-1\n")
    first = read_results_csv(path)[0]
    R = first.pose[:3, :3]
    assert R @ R.T == pytest.approx(np.eye(3), abs=1e-12) and np.linalg.det(R) == pytest.approx(1.0)
    assert R == pytest.approx(rotation, abs=2e-3) and first.line == 2


def test_duplicated_rows_are_reported_with_their_lines(tmp_path):
    path = tmp_path / "m_ds-test.csv"
    path.write_text(HEADER + ROW + ROW.replace(",1,1.0,", ",2,1.0,") + ROW)
    assert duplicate_warnings(read_results_csv(path), path) == [f"{path} line 4: duplicates line 2 (same ids and pose); both are scored"]


def _parse_like_bop_toolkit(name):
    """bop_toolkit's inout.parse_result_filename, from its documented format."""
    stem = name.split(".")[0]
    parts = stem.split("_")
    dataset_info = parts[1].split("-")
    return parts[0], dataset_info[0], dataset_info[1]


@pytest.mark.parametrize(
    "method, dataset, split, expected",
    [
        ("prose", "xyzibd", "test", ("prose", "xyzibd", "test")),
        ("prose-paper-coarse", "icbin", "test", ("prose-paper-coarse", "icbin", "test")),
        ("my_method.v2", "xyz_ibd-like", "test", ("my-method-v2", "xyzibdlike", "test")),
        ("oracle", "eval-ds0", "val_1", ("oracle", "evalds0", "val1")),
    ],
)
def test_results_file_names_parse_back_as_bop_toolkit_reads_them(method, dataset, split, expected):
    from binsim.bop.results_csv import bop_results_filename

    name = bop_results_filename(method, dataset, split)
    assert name.endswith(".csv") and _parse_like_bop_toolkit(name) == expected


def test_two_methods_with_one_bop_file_name_are_refused():
    from binsim.report.bop_files import method_files

    assert method_files(["prose", "oracle"], "ds", "test") == {"prose": "prose_ds-test.csv", "oracle": "oracle_ds-test.csv"}
    with pytest.raises(BopFormatError, match=r"methods \['a-b', 'a_b'\] share the BOP results file name 'a-b_ds-test.csv'"):
        method_files(["a_b", "a-b"], "ds", "test")
