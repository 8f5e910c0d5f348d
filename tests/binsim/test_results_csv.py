"""``binsim.bop.results_csv``: the BOP19 results CSV round trip and its millimetres."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from binsim.bop.results_csv import Estimate, format_results_csv, read_results_csv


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
