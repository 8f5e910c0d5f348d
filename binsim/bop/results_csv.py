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
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

import numpy as np

from binsim.bop.layout import M_TO_MM, pose_from_bop
from binsim.bop.reader import BopFormatError
from binsim.io.messages import shorten

CSV_COLUMNS = ("scene_id", "im_id", "obj_id", "score", "R", "t", "time")
#: Rows of an image whose times differ by more than this (seconds) are refused (bop_toolkit's check).
TIME_TOLERANCE_S = 0.001
#: Largest entry-wise departure of R from the nearest rotation that is accepted (covers R
#: rounded to 2 decimals; bop_toolkit checks nothing, binsim refuses what is not a rotation).
RESULTS_ROTATION_ATOL = 0.01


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
        Seconds spent on the image (negative: not given).
    line : int or None
        Line in the CSV it was read from (None when not read from a file).
    """

    scene_id: int
    im_id: int
    obj_id: int
    score: float
    pose: np.ndarray
    time_s: float
    line: int | None = None


def bop_results_filename(method: str, dataset: str, split: str) -> str:
    """``{method}_{dataset}-{split}.csv``, spelt so that bop_toolkit's ``inout.parse_result_filename``
    reads it back: it splits the stem on ``_`` (method first) and the rest on ``-`` (dataset, split),
    and the name on ``.``; so ``_`` and ``.`` in a method name become ``-``, and the dataset and
    split keep only letters and digits (``xyz_ibd`` -> ``xyzibd``; an empty dataset name -> ``binsim``)."""
    method_part = re.sub(r"[^A-Za-z0-9-]+", "-", method).strip("-") or "method"
    dataset_part = re.sub(r"[^A-Za-z0-9]+", "", dataset).lower() or "binsim"
    split_part = re.sub(r"[^A-Za-z0-9]+", "", split) or "test"
    return f"{method_part}_{dataset_part}-{split_part}.csv"


def nearest_rotation(rotation: np.ndarray) -> np.ndarray:
    """The (3, 3) proper rotation nearest to a (3, 3) matrix in the Frobenius norm (SVD)."""
    u, _, vt = np.linalg.svd(rotation)
    fix = np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt))])
    return u @ fix @ vt


def _numbers(row: dict, key: str, count: int, where: str) -> list[float]:
    try:
        values = [float(v) for v in row[key].split()]
    except ValueError:
        raise BopFormatError(f"{where}: field {key} {row[key]!r} is not {count} numbers separated by spaces") from None
    if len(values) != count:
        raise BopFormatError(f"{where}: field {key} has {len(values)} numbers; expected {count}")
    if not np.all(np.isfinite(values)):
        raise BopFormatError(f"{where}: field {key} {row[key]!r} holds NaN or inf; expected finite numbers")
    return values


def _estimate(row: dict, where: str, line: int) -> Estimate:
    ids = []
    for key in ("scene_id", "im_id", "obj_id"):
        try:
            ids.append(int(row[key]))
        except ValueError:
            raise BopFormatError(f"{where}: field {key} {row[key]!r} is not an integer") from None
    score, time_s = (_numbers(row, k, 1, where)[0] for k in ("score", "time"))
    rotation = np.asarray(_numbers(row, "R", 9, where)).reshape(3, 3)
    nearest = nearest_rotation(rotation)
    if np.linalg.det(rotation) <= 0 or np.abs(rotation - nearest).max() > RESULTS_ROTATION_ATOL:
        raise BopFormatError(
            f"{where}: field R is not a rotation matrix within {RESULTS_ROTATION_ATOL} per entry "
            f"(largest departure {np.abs(rotation - nearest).max():.3g}, det {np.linalg.det(rotation):.3g})"
        )
    pose = pose_from_bop(nearest.reshape(-1), _numbers(row, "t", 3, where))
    return Estimate(*ids, score, pose, time_s, line=line)


def read_results_csv(path: Path) -> list[Estimate]:
    """Parse a BOP19 results CSV; errors name the file, the line and the field.

    Accepts what bop_toolkit's ``inout.load_bop_results`` and ``check_results_bop19.py``
    accept, with two refusals of meaningless rows: NaN or inf in a field, and R farther than
    :data:`RESULTS_ROTATION_ATOL` per entry from a rotation (rounded rotations, e.g. to 3
    decimals, are accepted and replaced by the nearest rotation). Refused as bop_toolkit
    refuses them: a header other than ``scene_id,im_id,obj_id,score,R,t,time``, a line
    without 7 fields, a file without estimates, and an image whose rows give times that
    differ by more than :data:`TIME_TOLERANCE_S`.
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as err:
        raise BopFormatError(f"cannot read results file {path}: {err.strerror or err}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        line = data.count(b"\n", 0, err.start) + 1
        raise BopFormatError(f"{path} line {line}: not UTF-8 text (byte {err.start}); "
                             f"expected a BOP19 results CSV ({','.join(CSV_COLUMNS)})") from None
    reader = csv.DictReader(io.StringIO(text, newline=""))
    try:
        out = _rows(reader, path)
    except csv.Error as err:  # e.g. a field over csv.field_size_limit() (128 KiB)
        raise BopFormatError(f"{path} line {reader.line_num + 1}: not a BOP19 results row ({err})") from None
    if not out:
        raise BopFormatError(f"{path}: no estimates after the header (bop_toolkit's check_results: 'Empty results')")
    _check_image_times(out, path)
    return out


def _rows(reader: csv.DictReader, path: Path) -> list[Estimate]:
    """The estimates of the rows of ``reader`` after checking its header."""
    header = reader.fieldnames or []
    if tuple(header) != CSV_COLUMNS:
        missing = [c for c in CSV_COLUMNS if c not in header]
        detail = f"lacks column(s) {missing}" if missing else f"is {shorten(','.join(header))}"
        raise BopFormatError(f"{path}: header {detail}; expected {','.join(CSV_COLUMNS)}")
    out = []
    for row in reader:
        line = reader.line_num
        where = f"{path} line {line}"
        if None in row or None in row.values():
            raise BopFormatError(f"{where}: expected 7 comma-separated fields ({','.join(CSV_COLUMNS)})")
        out.append(_estimate(row, where, line))
    return out


def filename_warning(path: Path, dataset: str, split: str) -> str | None:
    """A warning when ``path`` is named ``{method}_{dataset}-{split}.csv`` (bop_toolkit's
    convention, :func:`bop_results_filename`) for another dataset or split than the one it is
    scored against; None when it matches or does not follow the convention."""
    stem = Path(path).name
    match = re.fullmatch(r"[^_]+_([A-Za-z0-9]+)-([A-Za-z0-9]+)\.csv", stem)
    if match is None:
        return None
    expected = bop_results_filename("m", dataset, split).split("_", 1)[1][:-len(".csv")]
    named = f"{match.group(1)}-{match.group(2)}"
    if named.lower() == expected.lower():
        return None
    return (f"{path}: the name says dataset-split {named!r} (bop_toolkit reads the dataset from it), but it is scored "
            f"against {dataset!r} split {split!r} ({expected!r}); check --dataset and --split")


def _check_image_times(estimates: list[Estimate], path: Path) -> None:
    """bop_toolkit's ``check_consistent_timings``: one time per image (negative = not given)."""
    first: dict[tuple[int, int], Estimate] = {}
    for est in estimates:
        if est.time_s < 0:
            continue
        seen = first.setdefault((est.scene_id, est.im_id), est)
        if abs(seen.time_s - est.time_s) > TIME_TOLERANCE_S:
            raise BopFormatError(
                f"{path} line {est.line}: field time {est.time_s} differs from line {seen.line}'s {seen.time_s} "
                f"for scene {est.scene_id} image {est.im_id}; every row of an image carries the image's time"
            )


def duplicate_warnings(estimates: Iterable[Estimate], path: Path) -> list[str]:
    """One line per row that repeats an earlier row's ids, R and t (bop_toolkit scores both)."""
    seen: dict[tuple, int | None] = {}
    out = []
    for est in estimates:
        key = (est.scene_id, est.im_id, est.obj_id, np.round(est.pose, 9).tobytes())
        if key in seen:
            out.append(f"{path} line {est.line}: duplicates line {seen[key]} (same ids and pose); both are scored")
        else:
            seen[key] = est.line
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
