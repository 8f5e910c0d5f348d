"""Pair records: what ``binsim eval`` keeps of one scored anchor -> instance pair, and its file.

A :class:`PairRecord` is written by the runner (:mod:`binsim.runner`), read back by the study
aggregation, the tables and the figures. On disk the records of a run are one JSON object per
line (``records.jsonl``), appended in (scene, method) batches, those of one evaluation task in one
write; each batch ends with a line carrying its id, its record count and the sha256 of its
record lines (:func:`scan_records`). A batch cut short by a kill (and a torn last line) is dropped with a
message and evaluated again; a repeated batch is dropped with a message naming both; an edited
or mistyped line is refused naming the file, the line and the field.
"""

from __future__ import annotations

import hashlib
import json
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping, Optional

import numpy as np

from binsim.bop.reader import BopFormatError
from binsim.bop.results_csv import Estimate
from binsim.eval.correspondences import StagePrecision
from binsim.eval.target_errors import PoseErrors, TargetErrors
from binsim.io.atomic import write_bytes_atomic
from binsim.io.messages import shorten

RECORDS_FILE = "records.jsonl"

_ERROR_FIELDS = ("mssd_m", "mspd_px", "add_m", "adi_m", "re_deg", "te_m")


@dataclass(frozen=True, eq=False)
class PairRecord:
    """One anchor -> instance pair of one image and object, scored for one method.

    Attributes
    ----------
    method : str
        Registered method name.
    scene_id, im_id, obj_id : int
        BOP identifiers of the image and the object.
    anchor, gt_id : int
        Indices of the anchor and of the target instance in the image's ``scene_gt`` list.
    difficulty : str
        PRENCH bin of the pair ("easy", "medium", "hard").
    overlap : float
        PRENCH overlap of the target with the anchor, in [0, 1].
    inst_count : int
        Instances of the object in the image (targets, anchor included).
    im_width_px : int
        Width of the evaluated image, pixels.
    diameter_m : float
        Object diameter, metres.
    symmetric : bool
        Whether the object has symmetries.
    visib_fract : float
        Visible fraction of the target instance (:attr:`binsim.bop.reader.Observation.visib_fract`).
    errors : PoseErrors
        Errors of the estimate (all inf when there is none).
    pose_abs : (4, 4) float64 or None
        The estimate as an absolute pose T_aj @ T_a_gt, metres; None without an estimate.
    confidence : float or None
        The method's confidence in the estimate.
    failed : str or None
        The method's reason for giving no estimate.
    time_s : float
        Seconds of the method on the problem (one per image and object): what it would take alone,
        work it shared with other methods of the run included (:mod:`binsim.methods.groups`).
    timings_s : mapping stage -> seconds
        The method's own per-stage timings of that problem, the shared stages included.
    correspondences : mapping stage -> StagePrecision
        Precision of the method's declared matches of this pair per stage, in pipeline order,
        against the GT (:mod:`binsim.eval.correspondences`); empty when it declares none.
    covisibility : float or None
        Fraction of the anchor's samples with a right target among the instance's samples
        (the precision ceiling); None when the method declares no matches.
    relative_rotation_deg : float or None
        The GT turn between the anchor and the target, degrees in [0, 180], the least over the
        object's symmetries (:func:`binsim.eval.pose_error.re_sym` of the two GT poses); None in
        records written before it was kept.
    """

    method: str
    scene_id: int
    im_id: int
    obj_id: int
    anchor: int
    gt_id: int
    difficulty: str
    overlap: float
    inst_count: int
    im_width_px: int
    diameter_m: float
    symmetric: bool
    visib_fract: float
    errors: PoseErrors
    pose_abs: Optional[np.ndarray] = None
    confidence: Optional[float] = None
    failed: Optional[str] = None
    time_s: float = 0.0
    timings_s: Mapping[str, float] = field(default_factory=dict)
    correspondences: Mapping[str, StagePrecision] = field(default_factory=dict)
    covisibility: Optional[float] = None
    relative_rotation_deg: Optional[float] = None

    def __post_init__(self):
        if not isinstance(self.errors, PoseErrors):
            raise ValueError(f"`errors` must be a PoseErrors; got {type(self.errors).__name__}")
        if self.pose_abs is not None:
            pose = np.array(self.pose_abs, dtype=np.float64).reshape(4, 4)
            pose.setflags(write=False)
            object.__setattr__(self, "pose_abs", pose)

    @property
    def key(self) -> tuple[int, int, int, int, int]:
        """Identity of the pair across methods: (scene, image, object, anchor, gt)."""
        return self.scene_id, self.im_id, self.obj_id, self.anchor, self.gt_id

    @property
    def image(self) -> tuple[int, int]:
        """The (scene, image) the pair belongs to (the bootstrap's cluster)."""
        return self.scene_id, self.im_id

    @property
    def call(self) -> tuple[int, int, int]:
        """The method call the pair came from: (scene, image, object)."""
        return self.scene_id, self.im_id, self.obj_id

    def target(self) -> TargetErrors:
        """The pair as a scoring target (:mod:`binsim.eval.scoring`)."""
        return TargetErrors(
            scene_id=self.scene_id, im_id=self.im_id, obj_id=self.obj_id, gt_id=self.gt_id, errors=self.errors,
            diameter_m=self.diameter_m, im_width_px=self.im_width_px, symmetric=self.symmetric,
            difficulty=self.difficulty, inst_count=self.inst_count,
        )

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready mapping (inf errors as null, the pose as 16 numbers)."""
        e = self.errors
        errors: dict[str, Any] = {k: _finite_or_none(getattr(e, k)) for k in _ERROR_FIELDS}
        errors["vsd"] = None if e.vsd is None else [_finite_or_none(v) for v in e.vsd]
        errors["estimated"] = e.estimated
        return {
            "method": self.method, "scene_id": self.scene_id, "im_id": self.im_id, "obj_id": self.obj_id,
            "anchor": self.anchor, "gt_id": self.gt_id, "difficulty": self.difficulty, "overlap": self.overlap,
            "inst_count": self.inst_count, "im_width_px": self.im_width_px, "diameter_m": self.diameter_m,
            "symmetric": self.symmetric, "visib_fract": self.visib_fract, "errors": errors,
            "pose_abs": None if self.pose_abs is None else self.pose_abs.reshape(-1).tolist(),
            "confidence": self.confidence, "failed": self.failed, "time_s": self.time_s,
            "timings_s": dict(self.timings_s),
            "correspondences": {stage: {"matches": p.matches, "precision": _finite_or_none(p.precision),
                                        "chance": _finite_or_none(p.chance)}
                                for stage, p in self.correspondences.items()},
            "covisibility": None if self.covisibility is None else _finite_or_none(self.covisibility),
            "relative_rotation_deg": self.relative_rotation_deg,
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any], *, where: str = "record") -> "PairRecord":
        """Inverse of :meth:`to_json`; a missing or mistyped field raises naming ``where`` and the field.

        Types are checked, not coerced: a scene id ``"zero"`` or ``1.5`` is refused, not read
        as another number.
        """
        if not isinstance(data, Mapping):
            raise BopFormatError(f"{where}: expected a JSON object; got {shorten(data)}")
        field_of = _Fields(data, where)
        e = _Fields(field_of.mapping("errors"), where, "errors.")
        vsd = e.numbers("vsd", nulls=True)
        errors = PoseErrors(
            **{k: _inf_if_none(e.number(k, optional=True)) for k in _ERROR_FIELDS},
            vsd=None if vsd is None else np.array([_inf_if_none(v) for v in vsd]),
            estimated=e.boolean("estimated"),
        )
        pose = field_of.numbers("pose_abs", length=16)
        failed = field_of.string("failed", optional=True)
        timings = field_of.mapping("timings_s")
        timing = _Fields(timings, where, "timings_s.")
        stages = field_of.mapping("correspondences", optional=True)
        return cls(
            method=field_of.string("method"), scene_id=field_of.integer("scene_id"), im_id=field_of.integer("im_id"),
            obj_id=field_of.integer("obj_id"), anchor=field_of.integer("anchor"), gt_id=field_of.integer("gt_id"),
            difficulty=field_of.string("difficulty"), overlap=field_of.number("overlap"),
            inst_count=field_of.integer("inst_count"), im_width_px=field_of.integer("im_width_px"),
            diameter_m=field_of.number("diameter_m"), symmetric=field_of.boolean("symmetric"),
            visib_fract=field_of.number("visib_fract"), errors=errors, pose_abs=pose,
            confidence=field_of.number("confidence", optional=True), failed=failed,
            time_s=field_of.number("time_s"),
            timings_s={str(k): timing.number(k) for k in timings},
            correspondences={str(stage): _stage_precision(stages, stage, where) for stage in stages},
            covisibility=field_of.number("covisibility", optional=True),
            relative_rotation_deg=field_of.number("relative_rotation_deg", optional=True),
        )


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


@dataclass(frozen=True)
class _Fields:
    """Typed reads of the fields of one JSON object; a wrong one raises naming ``where`` and the
    field (after ``prefix``, the path of a nested object: ``"errors."``)."""

    data: Mapping[str, Any]
    where: str
    prefix: str = ""

    def _get(self, key: str, optional: bool) -> Any:
        if key not in self.data:
            if optional:
                return None
            raise BopFormatError(f"{self.where}: missing field '{self.prefix}{key}'")
        return self.data[key]

    def _refuse(self, key: str, expected: str) -> BopFormatError:
        return BopFormatError(f"{self.where}, field '{self.prefix}{key}': expected {expected}; "
                              f"got {shorten(self.data[key])}")

    def integer(self, key: str) -> int:
        value = self._get(key, optional=False)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self._refuse(key, "an integer")
        return value

    def number(self, key: str, *, optional: bool = False) -> float | None:
        value = self._get(key, optional)
        if value is None and optional:
            return None
        if not _is_number(value):
            raise self._refuse(key, "a number" + (" or null" if optional else ""))
        return float(value)

    def string(self, key: str, *, optional: bool = False) -> str | None:
        value = self._get(key, optional)
        if value is None and optional:
            return None
        if not isinstance(value, str):
            raise self._refuse(key, "a string" + (" or null" if optional else ""))
        return value

    def numbers(self, key: str, *, length: int | None = None, nulls: bool = False) -> list | None:
        """A list of numbers (and nulls, with ``nulls``), of ``length`` when given; the field may be null."""
        value = self._get(key, optional=False)
        if value is None:
            return None
        if not (isinstance(value, list) and (length is None or len(value) == length)
                and all(_is_number(v) or (nulls and v is None) for v in value)):
            count = "" if length is None else f"{length} "
            raise self._refuse(key, f"a list of {count}numbers{' or nulls' if nulls else ''}, or null")
        return value

    def boolean(self, key: str) -> bool:
        value = self._get(key, optional=False)
        if not isinstance(value, bool):
            raise self._refuse(key, "true or false")
        return value

    def mapping(self, key: str, *, optional: bool = False) -> Mapping[str, Any]:
        value = self._get(key, optional)
        if value is None and optional:
            return {}
        if not isinstance(value, Mapping):
            raise self._refuse(key, "a JSON object")
        return value


def _stage_precision(stages: Mapping[str, Any], stage: str, where: str) -> StagePrecision:
    """The ``correspondences`` entry of one stage of a record (``where``)."""
    fields = _Fields(_Fields(stages, where, "correspondences.").mapping(stage), where, f"correspondences.{stage}.")
    return StagePrecision(fields.integer("matches"), _nan_if_none(fields.number("precision", optional=True)),
                          _nan_if_none(fields.number("chance", optional=True)))


def _inf_if_none(value: float | None) -> float:
    return np.inf if value is None else value


def _finite_or_none(value: float) -> float | None:
    return float(value) if np.isfinite(value) else None


def _nan_if_none(value: float | None) -> float:
    return float("nan") if value is None else float(value)


@dataclass(frozen=True)
class RecordsScan:
    """What :func:`scan_records` found in a records file.

    Attributes
    ----------
    batches : mapping (scene_id, method) -> list of PairRecord
        The complete, checked batches, in file order; a repeated batch only once (its first copy).
    kept : bytes
        The file's bytes without what was dropped (the lines of the kept batches, in order).
    dropped : tuple of str
        One message per part dropped: a torn last line, a batch cut short at the end of the
        file, a repeated batch (naming its lines and the lines of the copy kept).
    """

    batches: Mapping[tuple[int, str], list[PairRecord]]
    kept: bytes
    dropped: tuple[str, ...]


def batch_id(scene_id: int, method: str) -> str:
    """The id a batch's end line carries: ``"<scene_id>:<method>"``."""
    return f"{scene_id}:{method}"


def scan_records(path: Path) -> RecordsScan:
    """Read and check every line of a records file.

    A batch is its record lines followed by its end line ``{"done": true, "batch": ID,
    "scene_id": S, "method": M, "records": N, "sha256": HEX}``, HEX the sha256 of the N record
    lines as written (each with its newline). A torn last line (no newline), record lines after
    the last end line (a batch cut short by a kill) and a batch already read are dropped, each
    with a message in :attr:`RecordsScan.dropped`.

    Raises
    ------
    BopFormatError
        Naming the file, the line and the field: a line that is not a JSON object, a record
        with a missing or mistyped field or of another scene or method than its batch, an end
        line whose count or checksum does not match its records (an edited file), records
        before an end line that do not belong to its batch.
    """
    path = Path(path)
    if not path.exists():
        return RecordsScan({}, b"", ())
    data = path.read_bytes()
    *lines, tail = data.split(b"\n")
    dropped = [f"{path} line {len(lines) + 1}: a torn last line (an interrupted write), cut"] if tail else []
    batches: dict[tuple[int, str], list[PairRecord]] = {}
    first_line: dict[tuple[int, str], int] = {}
    kept: list[bytes] = []
    pending: list[tuple[int, bytes, Any]] = []
    for number, raw in enumerate(lines, start=1):
        item = _json_line(path, number, raw)
        if item.get("done") is not True:
            pending.append((number, raw, item))
            continue
        key, records = _checked_batch(path, number, item, pending)
        body, pending = pending, []
        if key in batches:
            dropped.append(f"{path} {_line_span(body[0][0] if body else number, number)}: batch {batch_id(*key)} "
                           f"repeats the one ending at line {first_line[key]}, dropped")
            continue
        batches[key], first_line[key] = records, number
        kept += [line for _, line, _ in body] + [raw]
    if pending:
        dropped.append(f"{path} {_line_span(pending[0][0], pending[-1][0])}: records without their batch's end line "
                       "(an interrupted run), dropped; they are evaluated again")
    return RecordsScan(batches, b"".join(line + b"\n" for line in kept), tuple(dropped))


def _line_span(first: int, last: int) -> str:
    return f"line {first}" if first == last else f"lines {first}-{last}"


def _json_line(path: Path, number: int, raw: bytes) -> dict:
    where = f"{path} line {number}"
    try:
        item = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as err:
        raise BopFormatError(f"{where}: not UTF-8 text (byte {err.start}); expected JSON lines of binsim records") from None
    except ValueError:
        raise BopFormatError(f"{where}: not a JSON record") from None
    if not isinstance(item, dict):
        raise BopFormatError(f"{where}: expected a JSON object; got {shorten(item)}")
    return item


def _checked_batch(path: Path, number: int, end: dict, pending: list) -> tuple[tuple[int, str], list[PairRecord]]:
    """The key and the records of the batch that ``end`` (line ``number``) closes; ``pending`` holds
    the (line number, bytes, JSON object) of the record lines since the previous end line."""
    fields = _Fields(end, f"{path} line {number} (batch end)")
    key = fields.integer("scene_id"), fields.string("method")
    count, digest, given_id = fields.integer("records"), fields.string("sha256"), fields.string("batch")
    if given_id != batch_id(*key):
        raise BopFormatError(f"{fields.where}, field 'batch': expected {batch_id(*key)!r}; got {shorten(given_id)}")
    records = [PairRecord.from_json(item, where=f"{path} line {n}") for n, _, item in pending]
    for (n, _, _), record in zip(pending, records):
        if (record.scene_id, record.method) != key:
            raise BopFormatError(f"{path} line {n}, fields 'scene_id' and 'method': a record of scene "
                                 f"{record.scene_id}, method {record.method!r} in batch {batch_id(*key)}")
    first = pending[0][0] if pending else number
    if count != len(pending):
        raise BopFormatError(
            f"{path} line {number}, field 'records': batch {batch_id(*key)} counts {count} records, but "
            f"{_line_span(first, number - 1) if pending else 'no line'} before it hold {len(pending)} (an edited file); "
            "pass --force to evaluate again")
    if hashlib.sha256(b"".join(line + b"\n" for _, line, _ in pending)).hexdigest() != digest:
        raise BopFormatError(
            f"{path} {_line_span(first, number)}: batch {batch_id(*key)} does not match its field 'sha256' (edited "
            "after it was written); pass --force to evaluate again")
    return key, records


def read_records(path: Path) -> list[PairRecord]:
    """The records of the complete batches of ``path``, in file order (:func:`scan_records`)."""
    return [record for batch in scan_records(path).batches.values() for record in batch]


def repair_records(path: Path) -> RecordsScan:
    """Rewrite ``path`` without what :func:`scan_records` drops, so that batches appended next start
    clean; returns the scan (its ``dropped`` messages say what was removed)."""
    scan = scan_records(path)
    if scan.dropped:
        write_bytes_atomic(Path(path), scan.kept)
    return scan


def append_batches(path: Path, batches: Mapping[str, Iterable[PairRecord]], *, scene_id: int) -> None:
    """Append the (scene, method) batches of one scene (method -> its records), each followed by its
    end line (batch id, record count, sha256 of its record lines), in one write."""
    chunks = []
    for method, records in batches.items():
        body = "".join(json.dumps(r.to_json()) + "\n" for r in records).encode()
        end = {"done": True, "batch": batch_id(scene_id, method), "scene_id": scene_id, "method": method,
               "records": body.count(b"\n"), "sha256": hashlib.sha256(body).hexdigest()}
        chunks.append(body + (json.dumps(end) + "\n").encode())
    with open(path, "ab") as handle:
        handle.write(b"".join(chunks))


def bop_estimates(records: Iterable[PairRecord], method: str) -> list[Estimate]:
    """One method's estimates as BOP19 results rows (:mod:`binsim.bop.results_csv`).

    A row's time is the image's: the method calls of the image (one per object) summed. The score
    is the method's confidence (1 when it gave none).
    """
    chosen = [r for r in records if r.method == method]
    image_time: dict[tuple[int, int], float] = defaultdict(float)
    for record in {r.call: r for r in chosen}.values():
        image_time[record.image] += record.time_s
    return [
        Estimate(r.scene_id, r.im_id, r.obj_id, 1.0 if r.confidence is None else r.confidence, r.pose_abs,
                 image_time[r.image])
        for r in chosen if r.pose_abs is not None
    ]
