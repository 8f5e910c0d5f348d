"""Read BOP datasets (synthetic or real) into observations in SI units.

Handles ``rgb/`` or ``gray/`` images (png, jpg, tif), uint16 depth with per-image
``depth_scale``, ``mask/`` and ``mask_visib/``, and the scene JSON files. Real datasets
name some folders and files with a sensor suffix (XYZ-IBD: ``gray_xyz/``, ``depth_xyz/``,
``scene_camera_xyz.json`` ...): pass ``sensor="xyz"`` to read those.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from assets_procedural.asset import readonly
from binsim.bop.images import depth_from_png_counts
from binsim.bop.layout import image_name, mask_name, pose_from_bop, scene_dir, suffixed
from binsim.eval.params import ROTATION_ATOL
from binsim.io.messages import shorten

IMAGE_SUFFIXES = ("png", "jpg", "jpeg", "tif", "tiff")
#: binsim's exact (instance-id buffer) visible fraction in ``scene_gt_info.json`` (:mod:`binsim.bop.gt_info`).
ID_BUFFER_VISIB_FRACT = "visib_fract_ids"


class BopFormatError(ValueError):
    """A BOP file that is missing or malformed; the message names the file and the field."""


@dataclass(frozen=True, eq=False)
class ImageGroundTruth:
    """What scoring reads of one BOP image: depth, K, GT poses and ``scene_gt_info``, in SI units.

    Attributes
    ----------
    scene_id, im_id : int
    depth_m : (H, W) float32, metres, 0 = missing
    K : (3, 3) float64
    obj_ids : (N,) int
        Object id of each gt instance, in scene_gt.json order.
    poses : (N, 4, 4) float64
        Model-to-camera GT poses, metres.
    gt_info : list of dict
        ``scene_gt_info.json`` entries (empty list when absent).
    world_to_cam : (4, 4) float64 or None
    """

    scene_id: int
    im_id: int
    depth_m: np.ndarray
    K: np.ndarray
    obj_ids: np.ndarray
    poses: np.ndarray
    gt_info: list
    world_to_cam: np.ndarray | None

    @property
    def visib_fract(self) -> np.ndarray:
        """(N,) float64 ``scene_gt_info.json``'s ``visib_fract`` of each gt instance (1.0 without the file)."""
        if self.gt_info:
            return np.array([float(info.get("visib_fract", 0.0)) for info in self.gt_info])
        return np.ones(len(self.obj_ids))


@dataclass(frozen=True, eq=False)
class Observation(ImageGroundTruth):
    """One image of a BOP scene with its ground truth and images, in SI units.

    Attributes
    ----------
    (those of :class:`ImageGroundTruth`, and)
    image : (H, W, 3) uint8 rgb or (H, W) uint8 gray
    masks_visib : (N, H, W) bool
    masks : (N, H, W) bool or None
        Amodal masks when the dataset has ``mask/``.
    """

    image: np.ndarray
    masks_visib: np.ndarray
    masks: np.ndarray | None

    @property
    def visib_fract(self) -> np.ndarray:
        """(N,) float64 visible fraction of each gt instance: ``scene_gt_info.json``'s
        ``visib_fract``; without that file the ratio of visible to amodal mask pixels; without
        amodal masks 1.0 (bop_toolkit's reading: every instance counts as visible)."""
        if self.gt_info or self.masks is None:
            return super().visib_fract
        full = self.masks.sum(axis=(1, 2))
        return np.where(full > 0, self.masks_visib.sum(axis=(1, 2)) / np.maximum(full, 1), 0.0)

    @property
    def visib_fract_exact(self) -> np.ndarray:
        """(N,) float64 visible fraction for PRENCH (anchor choice): :func:`prench_visib_fract`
        of ``scene_gt_info.json``, else (no such file) :attr:`visib_fract`."""
        return prench_visib_fract(self.gt_info) if self.gt_info else self.visib_fract

    @property
    def instance_ids(self) -> np.ndarray:
        """(H, W) int32 id map from the visible masks: 0 = background, k = gt k-1 + 1."""
        ids = np.zeros(self.depth_m.shape, dtype=np.int32)
        for k, mask in enumerate(self.masks_visib):
            ids[mask & (ids == 0)] = k + 1
        return ids


def prench_visib_fract(gt_info: list) -> np.ndarray:
    """(N,) float64 visible fraction PRENCH picks anchors by, from an image's (checked)
    ``scene_gt_info.json`` entries: binsim's exact id-buffer ``visib_fract_ids`` when every entry
    has it (binsim datasets), else BOP's ``visib_fract`` (0.0 where absent)."""
    key = ID_BUFFER_VISIB_FRACT if gt_info and all(ID_BUFFER_VISIB_FRACT in info for info in gt_info) else "visib_fract"
    return np.array([float(info.get(key, 0.0)) for info in gt_info])


def load_json(path: Path) -> Any:
    """Parse a JSON file (UTF-8); errors name the file."""
    try:
        return json.loads(Path(path).read_bytes().decode("utf-8"))
    except FileNotFoundError:
        raise BopFormatError(f"missing file {path}") from None
    except ValueError as err:  # JSONDecodeError, UnicodeDecodeError
        raise BopFormatError(f"{path}: not valid JSON: {shorten(str(err))}") from None


def load_image_table(path: Path) -> dict[str, Any]:
    """A scene JSON file mapping image ids ("0", "1", ...) to entries; errors name the file and key."""
    table = load_json(path)
    if not isinstance(table, dict):
        raise BopFormatError(f"{path}: must map image ids to entries; got {shorten(table)}")
    bad = [k for k in table if not k.isdigit()]
    if bad:
        raise BopFormatError(f"{path}: key {shorten(bad[0])} is not an image id (a non-negative integer)")
    return table


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _read_image(path: Path, flags: int) -> np.ndarray:
    image = cv2.imread(str(path), flags)
    if image is None:
        raise BopFormatError(f"cannot read image {path}")
    return image


def _find_image(folder: Path, im_id: int, sensor: str | None) -> tuple[Path, str]:
    for modality in ("rgb", "gray"):
        sub = folder / suffixed(modality, sensor)
        for suffix in IMAGE_SUFFIXES:
            path = sub / image_name(im_id, suffix)
            if path.exists():
                return path, modality
    raise BopFormatError(f"no rgb/ or gray/ image {im_id:06d} in {folder} (sensor suffix {sensor!r})")


def finite_numbers(value: Any, size: int, source: str) -> np.ndarray:
    """``value`` (a number or a list) as a (size,) float64 array of finite numbers.

    Raises
    ------
    BopFormatError
        Naming ``source`` and the (shortened) value.
    """
    try:
        array = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        array = None
    if array is None or array.size != size or not np.isfinite(array).all():
        raise BopFormatError(f"{source} must be {size} finite number(s); got {shorten(value)}")
    return array


def _field(entry: Any, key: str, source: str, length: int | None = None) -> Any:
    """``entry[key]``; with ``length``, as a (length,) float64 array of finite numbers."""
    if not isinstance(entry, dict):
        raise BopFormatError(f"{source}: must be a mapping of fields; got {shorten(entry)}")
    if key not in entry:
        raise BopFormatError(f"{source}: missing field {key!r}")
    value = entry[key]
    return value if length is None else finite_numbers(value, length, f"{source}: field {key!r}")


def _pose_field(entry: Any, rotation_key: str, translation_key: str, source: str) -> np.ndarray:
    """The (4, 4) pose, metres, of a BOP entry's rotation (9 numbers, a rotation within
    :data:`binsim.eval.params.ROTATION_ATOL`) and translation (3 numbers, mm)."""
    rotation = _field(entry, rotation_key, source, 9)
    R = rotation.reshape(3, 3)
    departure = max(np.abs(R @ R.T - np.eye(3)).max(), abs(np.linalg.det(R) - 1.0))
    if departure > ROTATION_ATOL:
        raise BopFormatError(f"{source}: field {rotation_key!r} is not a rotation (R R^T = I and det 1 within "
                             f"{ROTATION_ATOL}; det {np.linalg.det(R):.4g}); got {shorten(rotation.tolist())}")
    return pose_from_bop(rotation, _field(entry, translation_key, source, 3))


def _number_field(entry: Any, key: str, source: str, default: float | None = None, *, integer: bool = False):
    """A finite number (an integer with ``integer``) ``entry[key]``, or ``default`` when absent."""
    if default is not None and isinstance(entry, dict) and key not in entry:
        return default
    value = _field(entry, key, source)
    if not _is_number(value) or (integer and value != int(value)):
        raise BopFormatError(f"{source}: field {key!r} must be a finite {'integer' if integer else 'number'}; "
                             f"got {shorten(value)}")
    return int(value) if integer else float(value)


class BopScene:
    """One scene folder of a BOP dataset; reads its JSON files once."""

    def __init__(self, dataset: Path, split: str, scene_id: int, *, sensor: str | None = None):
        self.folder = scene_dir(dataset, split, scene_id)
        if not self.folder.is_dir():
            raise BopFormatError(f"no scene folder {self.folder}")
        self.scene_id, self.sensor = scene_id, sensor
        self.camera = load_image_table(self.folder / f"{suffixed('scene_camera', sensor)}.json")
        self.gt = load_image_table(self.folder / f"{suffixed('scene_gt', sensor)}.json")
        info_path = self.folder / f"{suffixed('scene_gt_info', sensor)}.json"
        self.gt_info = load_image_table(info_path) if info_path.exists() else {}
        self._info_path = info_path

    def image_ids(self) -> list[int]:
        return sorted(int(k) for k in self.gt)

    def ground_truth(self, im_id: int) -> ImageGroundTruth:
        """Depth, K, GT poses and gt_info of one image (no colour image, no masks: a depth-only split scores)."""
        key = str(im_id)
        cam_src = f"{self.folder / suffixed('scene_camera', self.sensor)}.json image {im_id}"
        if key not in self.camera:
            raise BopFormatError(f"{cam_src}: no entry")
        cam = self.camera[key]
        K = np.asarray(_field(cam, "cam_K", cam_src, 9), dtype=np.float64).reshape(3, 3)
        depth_path = self.folder / suffixed("depth", self.sensor) / image_name(im_id)
        depth_scale = _number_field(cam, "depth_scale", cam_src, 1.0)
        depth_m = depth_from_png_counts(_read_image(depth_path, cv2.IMREAD_UNCHANGED), depth_scale)
        obj_ids, poses = self.instances(im_id)
        w2c = None
        if "cam_R_w2c" in cam and "cam_t_w2c" in cam:
            w2c = _pose_field(cam, "cam_R_w2c", "cam_t_w2c", cam_src)
        return ImageGroundTruth(
            scene_id=self.scene_id,
            im_id=im_id,
            depth_m=readonly(depth_m),
            K=readonly(K),
            obj_ids=obj_ids,
            poses=poses,
            gt_info=self.image_gt_info(im_id, len(obj_ids)),
            world_to_cam=None if w2c is None else readonly(w2c),
        )

    def instances(self, im_id: int) -> tuple[np.ndarray, np.ndarray]:
        """The GT instances of one image from ``scene_gt.json`` (no image file is read).

        Returns
        -------
        obj_ids : (N,) int64, read-only
            Object id of each gt instance, in file order.
        poses : (N, 4, 4) float64, read-only
            Model-to-camera GT poses, metres.
        """
        gt_src = f"{self.folder / suffixed('scene_gt', self.sensor)}.json image {im_id}"
        gts = self.gt.get(str(im_id), [])
        if not isinstance(gts, list):
            raise BopFormatError(f"{gt_src}: must be a list of instances; got {shorten(gts)}")
        poses, obj_ids = [], []
        for gt_id, gt in enumerate(gts):
            src = f"{gt_src} gt {gt_id}"
            obj_ids.append(_number_field(gt, "obj_id", src, integer=True))
            poses.append(_pose_field(gt, "cam_R_m2c", "cam_t_m2c", src))
        return readonly(np.asarray(obj_ids, dtype=np.int64)), readonly(np.asarray(poses).reshape(-1, 4, 4))

    def image_gt_info(self, im_id: int, n_gts: int) -> list:
        """The image's ``scene_gt_info.json`` entries, checked: one per gt, numeric ``visib_fract``."""
        entries = self.gt_info.get(str(im_id), [])
        source = f"{self._info_path} image {im_id}"
        if not isinstance(entries, list) or (entries and len(entries) != n_gts):
            raise BopFormatError(f"{source}: must be a list of {n_gts} entries (one per gt); got {shorten(entries)}")
        for gt_id, entry in enumerate(entries):
            _number_field(entry, "visib_fract", f"{source} gt {gt_id}", 0.0)
        return list(entries)

    def observation(self, im_id: int) -> Observation:
        """:meth:`ground_truth` with the image and the masks."""
        truth = self.ground_truth(im_id)
        path, modality = _find_image(self.folder, im_id, self.sensor)
        image = _read_image(path, cv2.IMREAD_GRAYSCALE if modality == "gray" else cv2.IMREAD_COLOR)
        if modality == "rgb":
            image = cv2.cvtColor(image, cv2.COLOR_BGR2RGB)
        if truth.depth_m.shape != image.shape[:2]:
            raise BopFormatError(f"{path}: image size {image.shape[:2]} differs from depth size {truth.depth_m.shape}")
        n_gt = len(truth.obj_ids)
        visib = [self._mask("mask_visib", im_id, gt_id, image.shape[:2]) for gt_id in range(n_gt)]
        amodal_paths = [self.folder / suffixed("mask", self.sensor) / mask_name(im_id, g) for g in range(n_gt)]
        amodal = None
        if n_gt and all(p.exists() for p in amodal_paths):
            amodal = readonly(np.asarray([self._mask("mask", im_id, g, image.shape[:2]) for g in range(n_gt)], dtype=bool))
        return Observation(
            **{name: getattr(truth, name) for name in ImageGroundTruth.__dataclass_fields__},
            image=readonly(image),
            masks_visib=readonly(np.asarray(visib, dtype=bool).reshape(n_gt, *image.shape[:2])),
            masks=amodal,
        )

    def _mask(self, kind: str, im_id: int, gt_id: int, shape: tuple[int, int]) -> np.ndarray:
        path = self.folder / suffixed(kind, self.sensor) / mask_name(im_id, gt_id)
        mask = _read_image(path, cv2.IMREAD_GRAYSCALE)
        if mask.shape != shape:
            raise BopFormatError(f"{path}: mask size {mask.shape} differs from image size {shape}")
        return mask > 127


def scene_ids(dataset: Path, split: str) -> list[int]:
    """Scene ids present under ``dataset/split``."""
    folder = Path(dataset) / split
    if not folder.is_dir():
        raise BopFormatError(f"no split folder {folder}")
    return sorted(int(p.name) for p in folder.iterdir() if p.is_dir() and p.name.isdigit())
