"""Reading PROSE inputs from files: one image of a BOP scene folder, or an .npz file.

Used by the CLI only; the library itself works on arrays.

BOP scene folder (``{split}/{scene:06d}/``): ``scene_camera.json`` (per image ``cam_K``,
9 values row-major, and ``depth_scale``: depth_mm = png value x depth_scale),
``scene_gt.json`` (per image the list of instances; list index = gt id = instance id
here), ``mask_visib/{im:06d}_{gt:06d}.png`` (visible masks, nonzero = inside),
``depth/{im:06d}.png`` (uint16) and ``rgb/`` or ``gray/`` ``{im:06d}`` with extension
.png, .jpg, .jpeg, .tif or .tiff.

NPZ file keys: ``image`` (H, W, 3) RGB or (H, W) gray uint8; ``depth`` (H, W) float
metres, 0 = missing; ``K`` (3, 3); ``masks`` (H, W) integer id map (0 = background,
k = instance k, 1-based) or (N, H, W) bool, disjoint (a pixel belongs to one visible mask at
most); optional ``anchor`` (0-based instance index, one integer).

Both readers refuse a depth map whose median measured value is outside
:data:`PLAUSIBLE_MEDIAN_DEPTH_M` (millimetres given as metres, or a wrong ``depth_scale``),
and name the file and the field of any malformed value.
"""

from __future__ import annotations

import json
import reprlib
import zipfile
import zlib
from pathlib import Path

import cv2
import numpy as np

from .observation import Observation

IMAGE_EXTENSIONS = (".png", ".jpg", ".jpeg", ".tif", ".tiff")
NPZ_KEYS = ("image", "depth", "K", "masks")
#: Median measured depth, metres, outside which a depth map is taken to be in another unit.
PLAUSIBLE_MEDIAN_DEPTH_M = (0.02, 20.0)


def check_depth_unit(depth_m: np.ndarray, source: str, fix: str) -> None:
    """Refuse a depth map whose median measured value is implausible for metres.

    Parameters
    ----------
    depth_m : (H, W) float array, metres, 0 = missing
    source : str
        The file and field, for the message.
    fix : str
        What to pass instead, for the message.
    """
    measured = depth_m[np.isfinite(depth_m) & (depth_m > 0)]
    if not measured.size:
        return
    median = float(np.median(measured))
    low, high = PLAUSIBLE_MEDIAN_DEPTH_M
    if not low <= median <= high:
        raise ValueError(
            f"{source}: median depth {median:.4g} is implausible for metres (expected {low}-{high} m); {fix}"
        )


def _read_json(path: Path) -> dict:
    if not path.is_file():
        raise FileNotFoundError(f"BOP scene file not found: {path}")
    try:
        table = json.loads(path.read_bytes().decode("utf-8"))
    except ValueError as err:  # JSONDecodeError, UnicodeDecodeError
        raise ValueError(f"{path} is not valid JSON: {reprlib.repr(str(err))}") from None
    if not isinstance(table, dict):
        raise ValueError(f"{path} must map image ids to entries; got {reprlib.repr(table)}")
    return table


def _numbers(value, source: str, size: int) -> np.ndarray:
    """``value`` as a float64 array of ``size`` finite numbers, or an error naming ``source``."""
    try:
        array = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        array = None
    if array is None or array.size != size or not np.isfinite(array).all():
        raise ValueError(f"{source} must be {size} finite number(s); got {reprlib.repr(value)}")
    return array


def _read_png(path: Path, flags: int) -> np.ndarray:
    if not path.is_file():
        raise FileNotFoundError(f"BOP scene file not found: {path}")
    image = cv2.imread(str(path), flags)
    if image is None:
        raise ValueError(f"{path} could not be decoded as an image")
    return image


def _entry(table: dict, im_id: int, path: Path):
    key = str(im_id)
    if key not in table:
        known = sorted(table, key=lambda k: int(k) if k.isdigit() else k)[:10]
        raise KeyError(f"image {im_id} is not listed in {path}; known image ids start {known}")
    return table[key]


def _find_image(scene: Path, im_id: int) -> Path:
    for folder in ("rgb", "gray"):
        for ext in IMAGE_EXTENSIONS:
            path = scene / folder / f"{im_id:06d}{ext}"
            if path.is_file():
                return path
    raise FileNotFoundError(
        f"no image for image {im_id} in {scene}: expected rgb/ or gray/{im_id:06d} with one of {IMAGE_EXTENSIONS}"
    )


def read_bop_image(scene_dir, im_id: int, *, anchor: int | None = None) -> Observation:
    """One image of a BOP scene as an Observation (depth in metres).

    Parameters
    ----------
    scene_dir : str or pathlib.Path
        The scene folder.
    im_id : int
        Image id.
    anchor : int, optional
        Anchor instance (index into the image's scene_gt.json list).

    Returns
    -------
    Observation
        Instances in scene_gt.json order, masks from ``mask_visib``.
    """
    scene = Path(scene_dir)
    if not scene.is_dir():
        raise FileNotFoundError(f"BOP scene folder not found: {scene}")
    camera = _entry(_read_json(scene / "scene_camera.json"), im_id, scene / "scene_camera.json")
    gts = _entry(_read_json(scene / "scene_gt.json"), im_id, scene / "scene_gt.json")
    if not isinstance(gts, list):
        raise ValueError(f"{scene / 'scene_gt.json'}: image {im_id} must list its instances; got {reprlib.repr(gts)}")
    if not isinstance(camera, dict):
        raise ValueError(f"{scene / 'scene_camera.json'}: image {im_id} must be a mapping; got {reprlib.repr(camera)}")
    for key in ("cam_K", "depth_scale"):
        if key not in camera:
            raise KeyError(f"{scene / 'scene_camera.json'}: image {im_id} has no {key!r}")
    camera_path = scene / "scene_camera.json"
    K = _numbers(camera["cam_K"], f"{camera_path}: cam_K of image {im_id}", 9)
    depth_scale = float(_numbers(camera["depth_scale"], f"{camera_path}: depth_scale of image {im_id}", 1)[0])
    depth_path = scene / "depth" / f"{im_id:06d}.png"
    raw = _read_png(depth_path, cv2.IMREAD_UNCHANGED)
    if raw.ndim != 2 or raw.dtype != np.uint16:
        raise ValueError(f"{depth_path} must be a single-channel uint16 PNG; got {raw.dtype} with shape {raw.shape}")
    depth = (raw.astype(np.float64) * depth_scale / 1000.0).astype(np.float32)
    check_depth_unit(depth, f"{depth_path} with depth_scale {depth_scale:g} of image {im_id}",
                     "set scene_camera.json depth_scale so that PNG value x depth_scale = millimetres")
    image_path = _find_image(scene, im_id)
    if image_path.parent.name == "gray":
        image = _read_png(image_path, cv2.IMREAD_GRAYSCALE)
    else:
        image = cv2.cvtColor(_read_png(image_path, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
    masks = [
        _read_png(scene / "mask_visib" / f"{im_id:06d}_{gt:06d}.png", cv2.IMREAD_GRAYSCALE) > 0
        for gt in range(len(gts))
    ]
    return Observation(image=image, depth=depth, K=K.reshape(3, 3), masks=masks, anchor=anchor)


def _stored_anchor(value: np.ndarray, path: Path) -> int:
    """The file's ``anchor``: one integer (a 0-d integer array), not a fraction nor an array."""
    if value.shape != () or not np.issubdtype(value.dtype, np.integer):
        shown = value.item() if value.size == 1 else f"an array of shape {value.shape}"
        raise ValueError(f"{path} key 'anchor': expected one integer (a 0-based instance index); "
                         f"got {reprlib.repr(shown)} of dtype {value.dtype}")
    return int(value)


def _check_disjoint(masks: np.ndarray, path: Path) -> None:
    """Refuse (N, H, W) visible masks that share pixels: a pixel shows one instance at most."""
    shared = masks.sum(axis=0) > 1
    if shared.any():
        first = np.flatnonzero(masks[:, shared][:, 0])
        raise ValueError(f"{path} key 'masks': visible masks overlap on {int(shared.sum())} pixels (first: "
                         f"instances {first.tolist()}); visible masks must be disjoint, one instance per pixel")


def read_npz(path, *, anchor: int | None = None) -> Observation:
    """An Observation from an .npz file (keys in the module docstring).

    Parameters
    ----------
    path : str or pathlib.Path
        The file.
    anchor : int, optional
        Overrides the file's ``anchor`` key.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"npz file not found: {path}")
    try:
        with np.load(path, allow_pickle=False) as data:
            missing = [k for k in NPZ_KEYS if k not in data.files]
            if missing:
                raise KeyError(f"{path} lacks the keys {missing}; expected {list(NPZ_KEYS)} (+ optional 'anchor'), "
                               f"got {reprlib.repr(data.files)}")
            arrays = {k: data[k] for k in NPZ_KEYS}
            stored = data["anchor"] if "anchor" in data.files else None
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError) as err:  # ValueError: pickled data
        raise ValueError(f"{path}: not a readable npz file ({type(err).__name__}: {str(err)[:120]}); "
                         f"expected numpy.savez arrays {list(NPZ_KEYS)}") from None
    if np.issubdtype(np.asarray(arrays["depth"]).dtype, np.number):
        check_depth_unit(np.asarray(arrays["depth"], dtype=np.float64), f"{path} key 'depth'",
                         "pass depth in metres (millimetres / 1000)")
    if anchor is None and stored is not None:
        anchor = _stored_anchor(stored, path)
    masks = arrays.pop("masks")
    if masks.ndim == 3:
        masks = masks.astype(bool)
        _check_disjoint(masks, path)
    return Observation(masks=masks, anchor=anchor, **arrays)
