"""Exact CPU depth rendering of one triangle mesh by ray casting (Open3D).

Pixel convention (OpenCV, bop_toolkit ``depth_im_to_dist_im``): the ray of
pixel ``(u, v)`` passes through image coordinates ``(u, v)`` exactly, i.e.
``K^-1 [u, v, 1]``; a camera point ``X`` is hit by the ray of pixel
``(round(fx X/Z + cx), round(fy Y/Z + cy))``. There is no half-pixel offset.
(bop_toolkit's OpenGL renderer samples at ``u + 0.5`` of this convention, so
silhouettes there sit half a pixel away; interior depths agree.)

The scene is built once per model, in model coordinates; each call moves the
rays into the model frame, so one renderer serves every pose of that model.
Open3D stores the mesh in float32: depths are exact to float32 rounding.
"""

import numpy as np

from binsim.eval._checks import as_array, as_image_size, as_intrinsics, as_pose
from binsim.eval.geometry import pixel_rays, project_points, transform_points


class RaycastDepthRenderer:
    """Depth renderer of one mesh for VSD, built once and reused over poses.

    Parameters
    ----------
    vertices_m : (n, 3) float
        Mesh vertices in model coordinates, metres.
    faces : (m, 3) int
        Triangle vertex indices.

    Notes
    -----
    Call :meth:`close` (or use the renderer as a context manager) to release
    the Open3D scene; ``close`` is idempotent, and :meth:`depth` after
    ``close`` raises ``RuntimeError``.
    """

    def __init__(self, vertices_m, faces):
        self._scene = None
        vertices = as_array(vertices_m, "vertices_m", (None, 3))
        faces = as_array(faces, "faces", (None, 3), dtype=np.int64)
        if len(vertices) == 0 or len(faces) == 0:
            raise ValueError(
                f"`vertices_m` and `faces` must be non-empty; got {vertices.shape} and {faces.shape}"
            )
        if faces.min() < 0 or faces.max() >= len(vertices):
            raise ValueError(
                f"`faces` must index `vertices_m` (0 .. {len(vertices) - 1}); "
                f"got indices {faces.min()} .. {faces.max()}"
            )
        import open3d as o3d  # deferred: heavy import, only needed when rendering

        scene = o3d.t.geometry.RaycastingScene()
        scene.add_triangles(
            o3d.core.Tensor(vertices.astype(np.float32)), o3d.core.Tensor(faces.astype(np.uint32))
        )
        self._o3d = o3d
        self._vertices = vertices
        self._scene = scene

    @property
    def closed(self):
        """bool: whether :meth:`close` has been called."""
        return self._scene is None

    def close(self):
        """Release the ray-casting scene. Safe to call more than once."""
        self._scene = None

    def __enter__(self):
        return self

    def __exit__(self, *exc_info):
        self.close()

    def _pixel_window(self, pose, K, width, height):
        """Column/row ranges that can see the mesh: the projected vertices' bounding box.

        The projection of a mesh in front of the camera lies inside the convex
        hull of its projected vertices, so no other pixel centre can be hit.
        Returns the full image when a vertex is at or behind the camera plane.
        """
        cam = transform_points(self._vertices, pose)
        if np.any(cam[:, 2] <= 0):
            return 0, width, 0, height
        uv = project_points(cam, K)
        u0, v0 = np.floor(uv.min(axis=0)).astype(int)
        u1, v1 = np.ceil(uv.max(axis=0)).astype(int) + 1
        return max(u0, 0), min(u1, width), max(v0, 0), min(v1, height)

    def depth(self, pose, K, width, height):
        """Render the planar depth of the mesh at a pose.

        Parameters
        ----------
        pose : (4, 4) float64
            Model->camera pose (metres, OpenCV axes).
        K : (3, 3) float64
            Intrinsic matrix.
        width, height : int
            Image size in pixels.

        Returns
        -------
        (height, width) float32
            Depth along the optical axis (camera z) in metres of the first
            surface hit by each pixel-centre ray, 0 where the ray misses.
        """
        u0, v0, window = self.depth_window(pose, K, width, height)
        width, height = as_image_size(width, height)
        out = np.zeros((height, width), dtype=np.float32)
        out[v0 : v0 + window.shape[0], u0 : u0 + window.shape[1]] = window
        return out

    def depth_window(self, pose, K, width, height):
        """:meth:`depth` cropped to the pixels that can see the mesh (cheap for small silhouettes).

        Returns
        -------
        u0, v0 : int
            Column and row of the crop's top-left pixel in the image.
        (h, w) float32
            Depth of those pixels, metres, 0 where the ray misses; (0, 0) when no pixel can see the mesh.
        """
        if self._scene is None:
            raise RuntimeError("RaycastDepthRenderer is closed; create a new renderer to render again")
        pose = as_pose(pose, "pose")
        K = as_intrinsics(K)
        width, height = as_image_size(width, height)
        u0, u1, v0, v1 = self._pixel_window(pose, K, width, height)
        if u0 >= u1 or v0 >= v1:
            return 0, 0, np.zeros((0, 0), dtype=np.float32)
        # Rays with camera-frame direction K^-1 [u, v, 1] (z = 1): the hit
        # parameter t is the planar depth, also after moving to the model frame.
        dirs_cam = pixel_rays(K, u1 - u0, v1 - v0, origin=(u0, v0)).reshape(-1, 3)
        rot, trans = pose[:3, :3], pose[:3, 3]
        origin = -rot.T @ trans
        dirs = dirs_cam @ rot
        rays = np.concatenate([np.broadcast_to(origin, dirs.shape), dirs], axis=1).astype(np.float32)
        t_hit = self._scene.cast_rays(self._o3d.core.Tensor(rays))["t_hit"].numpy()
        t_hit[~np.isfinite(t_hit)] = 0.0
        return int(u0), int(v0), t_hit.reshape(v1 - v0, u1 - u0).astype(np.float32, copy=False)
