"""A BOP dataset checker written from BOP's format documentation, not from binsim's writer.

Sources: bop_toolkit ``docs/bop_datasets_format.md`` (folder and file names, JSON fields, units,
mask names ``IMID_GTID.png`` with 0/255 values, 16-bit depth, ``models[_eval]/models_info.json``
with diameter and 3D box, ``camera[_CAMTYPE].json``, ``[_CAMTYPE]`` suffixes of multi-sensor
datasets, ``visib_fract = px_count_visib / px_count_all``) and ``docs/bop_challenge_2019.md``
(``test_targets_bop19.json``: per image and object the number of instances with at least 10 %
of the projected surface visible, ``visib_fract >= 0.1``).

``check_dataset(root)`` returns the list of problems found (empty when the dataset conforms).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import cv2
import numpy as np

SIX_DIGITS = re.compile(r"^\d{6}$")
MODEL_INFO_NUMBERS = ("diameter", "min_x", "min_y", "min_z", "size_x", "size_y", "size_z")
CAMERA_FIELDS = {"cx": float, "cy": float, "depth_scale": float, "fx": float, "fy": float, "height": int, "width": int}
GT_INFO_INTS = ("px_count_all", "px_count_valid", "px_count_visib")
TARGET_KEYS = {"im_id", "inst_count", "obj_id", "scene_id"}


def _name(stem: str, camtype: str | None) -> str:
    return f"{stem}_{camtype}" if camtype else stem


def _json(path: Path, problems: list[str]):
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        problems.append(f"missing {path}")
    except ValueError as err:
        problems.append(f"{path}: invalid JSON ({err})")
    return None


def _is_int(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _numbers(value, count: int) -> bool:
    return isinstance(value, list) and len(value) == count and all(isinstance(v, (int, float)) for v in value)


def _check_models(folder: Path, problems: list[str]) -> set[int]:
    info = _json(folder / "models_info.json", problems)
    if not isinstance(info, dict):
        return set()
    ids = set()
    for key, entry in info.items():
        if not key.isdigit():
            problems.append(f"{folder}/models_info.json: key {key!r} is not an object id")
            continue
        ids.add(int(key))
        for field in MODEL_INFO_NUMBERS:
            if not isinstance(entry.get(field), (int, float)):
                problems.append(f"{folder}/models_info.json obj {key}: {field} missing or not a number")
        ply = folder / f"obj_{int(key):06d}.ply"
        if not ply.is_file():
            problems.append(f"missing {ply}")
            continue
        header = ply.read_bytes()[:2000].split(b"end_header")[0].decode("ascii", "replace")
        if not header.startswith("ply") or "element vertex" not in header:
            problems.append(f"{ply}: not a PLY with vertices")
        for prop in ("x", "y", "z", "nx", "ny", "nz"):
            if not re.search(rf"property \w+ {prop}\n", header):
                problems.append(f"{ply}: no vertex property {prop} (models include normals)")
        for texture in re.findall(r"comment TextureFile (\S+)", header):
            if not (folder / texture).is_file():
                problems.append(f"{ply}: names texture {texture}, which is not beside it")
    return ids


def _image(path: Path, problems: list[str]):
    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if image is None:
        problems.append(f"missing or unreadable {path}")
    return image


def _check_image_files(scene: Path, im_id: str, n_gt: int, size: tuple[int, int], camtype, problems) -> None:
    name = f"{int(im_id):06d}.png"
    colour = [scene / _name(m, camtype) / name for m in ("rgb", "gray") if (scene / _name(m, camtype) / name).exists()]
    if not colour:
        problems.append(f"{scene}: no rgb/ or gray/ image {name}")
    else:
        image = _image(colour[0], problems)
        gray = colour[0].parent.name.startswith("gray")
        if image is not None and (image.dtype != np.uint8 or image.ndim != (2 if gray else 3)):
            problems.append(f"{colour[0]}: expected 8-bit {'gray' if gray else 'colour'}; got {image.dtype} {image.shape}")
        if image is not None and image.shape[:2] != size:
            problems.append(f"{colour[0]}: size {image.shape[:2]} differs from camera.json {size}")
    depth = _image(scene / _name("depth", camtype) / name, problems)
    if depth is not None and (depth.dtype != np.uint16 or depth.ndim != 2 or depth.shape != size):
        problems.append(f"{scene}/depth {name}: expected 16-bit {size}; got {depth.dtype} {depth.shape}")
    for kind in ("mask", "mask_visib"):
        for gt_id in range(n_gt):
            path = scene / _name(kind, camtype) / f"{int(im_id):06d}_{gt_id:06d}.png"
            mask = _image(path, problems)
            if mask is not None and (mask.dtype != np.uint8 or mask.ndim != 2 or not set(np.unique(mask)) <= {0, 255}):
                problems.append(f"{path}: expected an 8-bit 0/255 mask")


def _check_scene(scene: Path, model_ids: set[int], size, camtype, problems) -> dict:
    camera = _json(scene / f"{_name('scene_camera', camtype)}.json", problems) or {}
    gt = _json(scene / f"{_name('scene_gt', camtype)}.json", problems) or {}
    info = _json(scene / f"{_name('scene_gt_info', camtype)}.json", problems) or {}
    if not (set(camera) == set(gt) == set(info)):
        problems.append(f"{scene}: scene_camera, scene_gt and scene_gt_info list different images")
    visible = {}
    for im_id, gts in gt.items():
        cam = camera.get(im_id, {})
        if not _numbers(cam.get("cam_K"), 9) or not isinstance(cam.get("depth_scale"), (int, float)):
            problems.append(f"{scene} image {im_id}: cam_K (9 numbers) or depth_scale missing")
        infos = info.get(im_id, [])
        if len(infos) != len(gts):
            problems.append(f"{scene} image {im_id}: {len(gts)} GT poses but {len(infos)} gt_info entries")
            continue
        for gt_id, (pose, entry) in enumerate(zip(gts, infos)):
            where = f"{scene} image {im_id} gt {gt_id}"
            if not _is_int(pose.get("obj_id")) or pose["obj_id"] not in model_ids:
                problems.append(f"{where}: obj_id {pose.get('obj_id')!r} is not a model id")
            if not _numbers(pose.get("cam_R_m2c"), 9) or not _numbers(pose.get("cam_t_m2c"), 3):
                problems.append(f"{where}: cam_R_m2c (9) or cam_t_m2c (3) missing")
            else:
                R = np.reshape(pose["cam_R_m2c"], (3, 3))
                if np.abs(R @ R.T - np.eye(3)).max() > 1e-5 or np.linalg.det(R) < 0:
                    problems.append(f"{where}: cam_R_m2c is not a rotation")
            for key in ("bbox_obj", "bbox_visib"):
                if not (isinstance(entry.get(key), list) and len(entry[key]) == 4 and all(map(_is_int, entry[key]))):
                    problems.append(f"{where}: {key} is not 4 integers")
            if not all(_is_int(entry.get(k)) and entry[k] >= 0 for k in GT_INFO_INTS):
                problems.append(f"{where}: {', '.join(GT_INFO_INTS)} must be integers >= 0")
                continue
            if entry["px_count_visib"] > entry["px_count_all"] or entry["px_count_valid"] > entry["px_count_all"]:
                problems.append(f"{where}: more visible or valid pixels than silhouette pixels")
            fract = entry["px_count_visib"] / entry["px_count_all"] if entry["px_count_all"] else 0.0
            if not isinstance(entry.get("visib_fract"), float) or abs(entry["visib_fract"] - fract) > 1e-9:
                problems.append(f"{where}: visib_fract {entry.get('visib_fract')!r} != px_count_visib / px_count_all")
            if entry.get("visib_fract", 0.0) >= 0.1:
                visible[(int(im_id), pose.get("obj_id"))] = visible.get((int(im_id), pose.get("obj_id")), 0) + 1
        _check_image_files(scene, im_id, len(gts), size, camtype, problems)
    return visible


def check_dataset(root: Path, *, split: str = "test", camtype: str | None = None) -> list[str]:
    """Problems of a BOP dataset; ``camtype`` is the ``[_CAMTYPE]`` suffix of multi-sensor datasets."""
    root, problems = Path(root), []
    camera = _json(root / f"{_name('camera', camtype)}.json", problems) or {}
    for key, kind in CAMERA_FIELDS.items():
        if not isinstance(camera.get(key), (int, float)) or (kind is int and not _is_int(camera.get(key))):
            problems.append(f"{root}/camera.json: {key} missing or not {kind.__name__}")
    size = (camera.get("height"), camera.get("width"))
    model_ids = _check_models(root / "models", problems)
    if (root / "models_eval").is_dir():
        if _check_models(root / "models_eval", problems) != model_ids:
            problems.append(f"{root}/models_eval: not the objects of models/")
    else:
        problems.append(f"missing {root}/models_eval (bop_toolkit evaluates with it)")
    visible = {}
    for scene in sorted((root / split).iterdir()):
        if not SIX_DIGITS.match(scene.name):
            problems.append(f"{scene}: scene folders are named with 6 digits")
            continue
        for (im_id, obj_id), count in _check_scene(scene, model_ids, size, camtype, problems).items():
            visible[(int(scene.name), im_id, obj_id)] = count
    targets = _json(root / "test_targets_bop19.json", problems) or []
    listed = {}
    for i, target in enumerate(targets):
        if set(target) != TARGET_KEYS or not all(_is_int(v) for v in target.values()):
            problems.append(f"test_targets_bop19.json entry {i}: expected integer {sorted(TARGET_KEYS)}")
            continue
        listed[(target["scene_id"], target["im_id"], target["obj_id"])] = target["inst_count"]
    for key, count in listed.items():
        if visible.get(key, 0) != count:
            problems.append(f"test_targets_bop19.json {key}: inst_count {count} but {visible.get(key, 0)} "
                            "instances with visib_fract >= 0.1")
    return problems
