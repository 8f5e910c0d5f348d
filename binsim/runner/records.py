"""Pair records: what ``binsim eval`` keeps of one scored anchor -> instance pair, and its file.

A :class:`PairRecord` is written by the runner (:mod:`binsim.runner`), read back by the study
aggregation, the tables and the figures. On disk the records of a run are one JSON object per
line (``records.jsonl``), appended in (scene, method) batches, those of one evaluation task in one
write; each batch ends with a ``{"done": true, "scene_id": S, "method": M}`` line. A batch cut short by a kill (and a torn
last line) is ignored on reading and evaluated again.
"""

from __future__ import annotations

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
        """Inverse of :meth:`to_json`; a missing or malformed field raises naming ``where`` and the field."""
        try:
            e = data["errors"]
            num = lambda v: np.inf if v is None else float(v)  # noqa: E731
            errors = PoseErrors(
                **{k: num(e[k]) for k in _ERROR_FIELDS},
                vsd=None if e["vsd"] is None else np.array([num(v) for v in e["vsd"]]),
                estimated=bool(e["estimated"]),
            )
            return cls(
                method=str(data["method"]), scene_id=int(data["scene_id"]), im_id=int(data["im_id"]),
                obj_id=int(data["obj_id"]), anchor=int(data["anchor"]), gt_id=int(data["gt_id"]),
                difficulty=str(data["difficulty"]), overlap=float(data["overlap"]),
                inst_count=int(data["inst_count"]), im_width_px=int(data["im_width_px"]),
                diameter_m=float(data["diameter_m"]), symmetric=bool(data["symmetric"]),
                visib_fract=float(data["visib_fract"]), errors=errors, pose_abs=data["pose_abs"],
                confidence=None if data["confidence"] is None else float(data["confidence"]),
                failed=data["failed"], time_s=float(data["time_s"]),
                timings_s={str(k): float(v) for k, v in data["timings_s"].items()},
                correspondences={
                    str(stage): StagePrecision(int(p["matches"]), _nan_if_none(p["precision"]), _nan_if_none(p["chance"]))
                    for stage, p in data.get("correspondences", {}).items()
                },
                covisibility=None if data.get("covisibility") is None else float(data["covisibility"]),
                relative_rotation_deg=(None if data.get("relative_rotation_deg") is None
                                       else float(data["relative_rotation_deg"])),
            )
        except KeyError as err:
            raise BopFormatError(f"{where}: missing field {err.args[0]!r}") from None
        except (TypeError, ValueError) as err:
            raise BopFormatError(f"{where}: malformed field ({err})") from None


def _finite_or_none(value: float) -> float | None:
    return float(value) if np.isfinite(value) else None


def _nan_if_none(value: float | None) -> float:
    return float("nan") if value is None else float(value)


def read_records(path: Path) -> list[PairRecord]:
    """The records of the (scene, method) batches of ``path`` that were written completely.

    Raises
    ------
    BopFormatError
        A line other than the last that is not JSON, or a record with a bad field (naming the
        file and the line).
    """
    path = Path(path)
    if not path.exists():
        return []
    lines = _lines(path)
    parsed = []
    for number, line in enumerate(lines, start=1):
        try:
            parsed.append((number, json.loads(line)))
        except ValueError:
            if number == len(lines):
                break
            raise BopFormatError(f"{path} line {number}: not a JSON record") from None
    complete = {(r["scene_id"], r["method"]) for _, r in parsed if r.get("done")}
    return [
        PairRecord.from_json(r, where=f"{path} line {number}")
        for number, r in parsed
        if not r.get("done") and (r["scene_id"], r["method"]) in complete
    ]


def complete_batches(path: Path) -> set[tuple[int, str]]:
    """(scene, method) batches of ``path`` that end with their ``done`` line."""
    path = Path(path)
    if not path.exists():
        return set()
    out = set()
    for number, line in enumerate(_lines(path), start=1):
        if '"done": true' in line:
            try:
                record = json.loads(line)
                out.add((int(record["scene_id"]), str(record["method"])))
            except (ValueError, KeyError, TypeError):
                raise BopFormatError(f"{path} line {number}: not a batch end line") from None
    return out


def _lines(path: Path) -> list[str]:
    try:
        return path.read_bytes().decode("utf-8").splitlines()
    except UnicodeDecodeError as err:
        raise BopFormatError(f"{path}: not UTF-8 text (byte {err.start}); expected JSON lines of binsim records") from None


def drop_torn_tail(path: Path) -> None:
    """Cut a last line left incomplete by a kill, so that appended batches start on a fresh line."""
    path = Path(path)
    if not path.exists():
        return
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        path.write_bytes(data[: data.rfind(b"\n") + 1])


def append_batches(path: Path, batches: Mapping[str, Iterable[PairRecord]], *, scene_id: int) -> None:
    """Append the (scene, method) batches of one scene (method -> its records), each followed by its
    ``done`` line, in one write."""
    lines = []
    for method, records in batches.items():
        lines += [r.to_json() for r in records] + [{"done": True, "scene_id": scene_id, "method": method}]
    with open(path, "a") as handle:
        handle.write("".join(json.dumps(item) + "\n" for item in lines))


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
