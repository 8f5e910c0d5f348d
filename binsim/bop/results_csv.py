"""BOP19 results CSV: parse and write ``scene_id,im_id,obj_id,score,R,t,time`` files.

Facts (bop_toolkit ``docs/bop_challenge_2019.md``): one row per estimate, ``R`` the row-major
3x3 rotation as 9 numbers separated by spaces, ``t`` the translation in millimetres (3
numbers), ``time`` the seconds spent on the whole image (the same for every row of an image).
Inside binsim an estimate is a (4, 4) pose in metres; this module is the only place that
converts between the two.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

import numpy as np

from binsim.bop.layout import M_TO_MM, pose_from_bop
from binsim.bop.reader import BopFormatError
from binsim.eval.geometry import is_rigid

CSV_COLUMNS = ("scene_id", "im_id", "obj_id", "score", "R", "t", "time")


@dataclass(frozen=True)
class Estimate:
    """One row of a results CSV.

    Attributes
    ----------
    scene_id, im_id, obj_id : int
    score : float
        Confidence; higher is better (BOP keeps the best-scored estimates per target).
    pose : (4, 4) float64
        Absolute model-to-camera pose, metres.
    time_s : float
        Seconds spent on the image.
    """

    scene_id: int
    im_id: int
    obj_id: int
    score: float
    pose: np.ndarray
    time_s: float


def read_results_csv(path: Path) -> list[Estimate]:
    """Parse a BOP19 results CSV; errors name the file, the line and the field."""
    path = Path(path)
    try:
        handle = open(path, newline="")
    except OSError as err:
        raise BopFormatError(f"cannot read results file {path}: {err.strerror or err}") from None
    with handle:
        reader = csv.DictReader(handle)
        missing = [c for c in CSV_COLUMNS if c not in (reader.fieldnames or [])]
        if missing:
            raise BopFormatError(f"{path}: header lacks column(s) {missing}; expected {','.join(CSV_COLUMNS)}")
        out = []
        for line, row in enumerate(reader, start=2):
            where = f"{path} line {line}"
            try:
                pose = pose_from_bop([float(v) for v in row["R"].split()], [float(v) for v in row["t"].split()])
                ids = [int(row[k]) for k in ("scene_id", "im_id", "obj_id")]
                score, time_s = float(row["score"]), float(row["time"])
            except (ValueError, TypeError, AttributeError) as err:
                raise BopFormatError(f"{where}: malformed field ({err}); R needs 9 and t 3 numbers") from None
            if not is_rigid(pose):
                raise BopFormatError(f"{where}: field R is not a rotation matrix (R R^T != I or det < 0)")
            out.append(Estimate(*ids, score, pose, time_s))
    return out


def format_results_csv(estimates: Iterable[Estimate]) -> str:
    """The text of a BOP19 results CSV (header first; R with 8 decimals, t in mm with 4)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    for est in estimates:
        pose = np.asarray(est.pose, dtype=np.float64)
        writer.writerow([
            est.scene_id, est.im_id, est.obj_id, f"{est.score:.6f}",
            " ".join(f"{x:.8f}" for x in pose[:3, :3].reshape(-1)),
            " ".join(f"{x:.4f}" for x in pose[:3, 3] * M_TO_MM),
            f"{est.time_s:.4f}",
        ])
    return buffer.getvalue()
