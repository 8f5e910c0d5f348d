"""The data model of a procedural object: mesh, appearance, symmetries, collision pieces.

Everything here is plain data (frozen dataclasses over read-only arrays, SI units); nothing
knows of MuJoCo, a renderer or the BOP file layout.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from assets_procedural.geometry import point_set_diameter


def readonly(array: np.ndarray, dtype=None) -> np.ndarray:
    """Return a C-contiguous copy of ``array`` (optionally cast) with the write flag cleared."""
    out = np.array(array, dtype=dtype, copy=True, order="C")
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class Material:
    """Surface reflectance of an object, used by the renderers and the sensor models.

    Attributes
    ----------
    albedo_rgb : tuple of 3 floats in [0, 1]
        Diffuse base colour (sRGB-encoded, as the renderers take it). For a textured object it
        multiplies the texture and is normally white.
    metallic : float in [0, 1]
        0 = dielectric (plastic, paper, painted), 1 = bare metal.
    roughness : float in [0, 1]
        Microfacet roughness: 0 = mirror, 1 = fully matte.
    specular : float in [0, 1]
        Strength of the specular lobe (MuJoCo's ``specular``); drives sensor dropout on shiny parts.
    """

    albedo_rgb: tuple[float, float, float]
    metallic: float
    roughness: float
    specular: float

    def __post_init__(self) -> None:
        if len(self.albedo_rgb) != 3 or not all(0.0 <= c <= 1.0 for c in self.albedo_rgb):
            raise ValueError(f"albedo_rgb must be 3 values in [0, 1]; got {self.albedo_rgb!r}")
        for name in ("metallic", "roughness", "specular"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"{name} must be in [0, 1]; got {value!r}")


@dataclass(frozen=True)
class ContinuousSymmetry:
    """A continuous rotational symmetry: any rotation about ``axis`` through ``offset_m``.

    Attributes
    ----------
    axis : (3,) float64
        Unit rotation axis in model coordinates.
    offset_m : (3,) float64
        A point on the axis, metres (BOP's ``offset``, which is in millimetres in files).
    """

    axis: np.ndarray
    offset_m: np.ndarray

    def __post_init__(self) -> None:
        axis = np.asarray(self.axis, dtype=np.float64).reshape(3)
        norm = np.linalg.norm(axis)
        if not np.isfinite(norm) or norm < 1e-9:
            raise ValueError(f"symmetry axis must be a non-zero 3-vector; got {self.axis!r}")
        object.__setattr__(self, "axis", readonly(axis / norm))
        object.__setattr__(self, "offset_m", readonly(np.asarray(self.offset_m, float).reshape(3)))


@dataclass(frozen=True)
class Symmetries:
    """Symmetries of an object in BOP form.

    Attributes
    ----------
    discrete : tuple of (4, 4) float64
        Model-to-model transforms (metres) that leave the object's appearance unchanged,
        identity excluded.
    continuous : tuple of ContinuousSymmetry
        At most what BOP supports: rotation axes of continuous symmetry.
    """

    discrete: tuple[np.ndarray, ...] = ()
    continuous: tuple[ContinuousSymmetry, ...] = ()

    def __post_init__(self) -> None:
        mats = []
        for m in self.discrete:
            m = np.asarray(m, dtype=np.float64)
            if m.shape != (4, 4):
                raise ValueError(f"discrete symmetry must be 4x4; got shape {m.shape}")
            rot = m[:3, :3]
            if not np.allclose(rot @ rot.T, np.eye(3), atol=1e-9) or np.linalg.det(rot) < 0:
                raise ValueError("discrete symmetry rotation part is not a proper rotation")
            mats.append(readonly(m))
        object.__setattr__(self, "discrete", tuple(mats))
        object.__setattr__(self, "continuous", tuple(self.continuous))

    @property
    def symmetry_class(self) -> str:
        """Short label: ``none``, ``discrete-N`` (N transforms incl. identity) or ``continuous``."""
        if self.continuous:
            return "continuous" + (f"+discrete-{len(self.discrete) + 1}" if self.discrete else "")
        if self.discrete:
            return f"discrete-{len(self.discrete) + 1}"
        return "none"


@dataclass(frozen=True, eq=False)
class VisualModel:
    """The visual side of an object: a watertight, outward-oriented triangle mesh with UVs.

    Attributes
    ----------
    vertices_m : (V, 3) float64
        Vertex positions, metres, model frame (origin at the bounding-box centre unless the
        recipe documents otherwise).
    faces : (F, 3) int64
        Triangles, counter-clockwise seen from outside; every edge shared by exactly two faces.
    uv_corners : (F, 3, 2) float32
        Texture coordinates per face corner in [0, 1] (v up, OpenGL/BOP convention). Kept per
        corner so that the mesh stays welded (watertight) while the UV map has seams.
    texture_rgb : (H, W, 3) uint8 or None
        Albedo texture for textured objects; None for untextured (material colour only).
    material : Material
    convex_parts_m : tuple of (n_k, 3) float64
        Exact convex pieces from the recipe's construction (metres, model frame), when it has
        them; empty means "decompose the mesh".
    """

    vertices_m: np.ndarray
    faces: np.ndarray
    uv_corners: np.ndarray
    texture_rgb: np.ndarray | None
    material: Material
    convex_parts_m: tuple = ()

    def __post_init__(self) -> None:
        v = readonly(self.vertices_m, np.float64)
        f = readonly(self.faces, np.int64)
        uv = readonly(self.uv_corners, np.float32)
        if v.ndim != 2 or v.shape[1] != 3:
            raise ValueError(f"vertices_m must be (V, 3); got {v.shape}")
        if f.ndim != 2 or f.shape[1] != 3 or (f.size and (f.min() < 0 or f.max() >= len(v))):
            raise ValueError(f"faces must be (F, 3) indices into {len(v)} vertices")
        if uv.shape != (len(f), 3, 2):
            raise ValueError(f"uv_corners must be ({len(f)}, 3, 2); got {uv.shape}")
        object.__setattr__(self, "vertices_m", v)
        object.__setattr__(self, "faces", f)
        object.__setattr__(self, "uv_corners", uv)
        object.__setattr__(self, "convex_parts_m", tuple(readonly(p, np.float64) for p in self.convex_parts_m))
        if self.texture_rgb is not None:
            tex = readonly(self.texture_rgb, np.uint8)
            if tex.ndim != 3 or tex.shape[2] != 3:
                raise ValueError(f"texture_rgb must be (H, W, 3) uint8; got {tex.shape}")
            object.__setattr__(self, "texture_rgb", tex)


@dataclass(frozen=True, eq=False)
class ObjectAsset:
    """One procedural object, ready for physics, rendering and BOP export.

    Attributes
    ----------
    family : str
        Recipe name (``assets_procedural.families()``).
    params : Mapping[str, float]
        The full, validated parameter set the recipe was built with (SI units, see the recipe).
    visual : VisualModel
        Watertight mesh with UVs, texture and material.
    symmetries : Symmetries
        Declared by the recipe, BOP form.
    collision_pieces : tuple of (n_k, 3) float64
        Vertices (metres, model frame) of convex pieces whose union approximates the mesh.
    textured : bool
        True for everyday objects with a label texture, False for textureless (metal) parts.
    """

    family: str
    params: Mapping[str, float]
    visual: VisualModel
    symmetries: Symmetries
    collision_pieces: tuple[np.ndarray, ...]
    textured: bool
    _derived: dict = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "params", dict(sorted(self.params.items())))
        pieces = tuple(readonly(p, np.float64) for p in self.collision_pieces)
        for i, p in enumerate(pieces):
            if p.ndim != 2 or p.shape[1] != 3 or len(p) < 4:
                raise ValueError(f"collision piece {i} must be (n >= 4, 3); got {p.shape}")
        object.__setattr__(self, "collision_pieces", pieces)

    @property
    def diameter_m(self) -> float:
        """Largest distance between two vertices of the visual mesh, metres (BOP ``diameter``)."""
        if "diameter" not in self._derived:
            self._derived["diameter"] = point_set_diameter(self.visual.vertices_m)
        return self._derived["diameter"]

    @property
    def bbox_min_m(self) -> np.ndarray:
        """(3,) float64: minimum corner of the axis-aligned bounding box, metres."""
        return readonly(self.visual.vertices_m.min(axis=0))

    @property
    def bbox_size_m(self) -> np.ndarray:
        """(3,) float64: extent of the axis-aligned bounding box along x, y, z, metres."""
        return readonly(np.ptp(self.visual.vertices_m, axis=0))
