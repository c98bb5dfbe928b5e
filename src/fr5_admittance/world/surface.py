"""The base class of every workpiece surface: a height field in a part frame.

A surface is ``z = height(x, y)`` in its part frame ``T_world_part`` and faces the part's +z
axis (material below, free space above). Per-tick queries take a world point ``p_world`` (3,)
and are lean scalar code; vectorised queries (``height``, ``gradient``, ``point_world``) take
part-frame coordinate arrays and serve set-up work (planning, meshes).

Signed distance of a height field: first ``d0 = (z - h) / sqrt(1 + |grad h|^2)`` at the
vertical projection ``(x, y)`` of the point (the height gap along the local normal), then once
more at the foot point ``(x, y) - d0 * n_xy`` that this estimate implies: the distance along
the normal there, ``n(foot) . (p - foot)``, and that normal. Exact for planes; for curved
height fields the residual is second order in the foot error (below 1e-8 m at 1 mm from a sine
with 63 1/m curvature, measured in the tests). Subclasses with a closed form (planes, the
cylinder) override it with the exact distance.
"""

from __future__ import annotations

import copy
import math

import numpy as np

from .._checks import finite_array, positive
from ..errors import InvalidParameter

__all__ = ["Surface", "as_transform"]

ORTHONORMAL_TOLERANCE = 1e-9  # [-] allowed |R^T R - I| of a given rotation (round-off only)
PROJECT_TOLERANCE = 1e-12  # [m] Gauss-Newton step size at which ``project`` stops
PROJECT_MAX_ITERATIONS = 30  # [-] enough for any smooth surface within its curvature radius


def as_transform(name: str, T: object) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(R, p)`` of a pose given as ``pin.SE3``, a 4x4 array or ``None`` (identity)."""
    if T is None:
        return np.eye(3), np.zeros(3)
    if hasattr(T, "rotation") and hasattr(T, "translation"):
        R = finite_array(name, np.array(T.rotation), (3, 3))  # type: ignore[attr-defined]
        p = finite_array(name, np.array(T.translation), (3,))  # type: ignore[attr-defined]
    else:
        M = finite_array(name, T, (4, 4))
        if not np.allclose(M[3], (0.0, 0.0, 0.0, 1.0)):
            raise InvalidParameter(name, T, "a homogeneous transform", "last row not 0 0 0 1")
        R, p = M[:3, :3].copy(), M[:3, 3].copy()
    if np.max(np.abs(R.T @ R - np.eye(3))) > ORTHONORMAL_TOLERANCE or np.linalg.det(R) <= 0.0:
        raise InvalidParameter(name, T, "a proper rotation (orthonormal, det +1)")
    return R, p


def _read_only(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


class Surface:
    """A height field ``z = h(x, y)`` in the part frame, facing the part's +z axis.

    Args:
        T_world_part: pose of the part frame in the world (``pin.SE3``, 4x4 array or ``None``
            for identity).

    Subclasses implement :meth:`height`, :meth:`gradient` (vectorised, part frame) and
    :meth:`_height_gradient` (one point, Python floats, the per-tick fast path).
    """

    def __init__(self, T_world_part: object = None) -> None:
        R, p = as_transform("T_world_part", T_world_part)
        self._set_frame(R, p)

    def _set_frame(self, R_world_part: np.ndarray, p_world_part: np.ndarray) -> None:
        self.R_world_part = _read_only(np.array(R_world_part, dtype=float))
        self.p_world_part = _read_only(np.array(p_world_part, dtype=float))
        self._R_part_world = np.ascontiguousarray(self.R_world_part.T)
        self._p_part_world = -self._R_part_world @ self.p_world_part
        # the same frame as Python floats, for the per-tick scalar path
        self._R_part_world_rows = tuple(tuple(row) for row in self._R_part_world.tolist())
        self._R_world_part_rows = tuple(tuple(row) for row in self.R_world_part.tolist())
        self._p_part_world_floats = tuple(self._p_part_world.tolist())

    def _to_part(self, x: float, y: float, z: float) -> tuple[float, float, float]:
        """A world point given as floats, in the part frame (floats)."""
        (a, b, c), (d, e, f), (g, h, i) = self._R_part_world_rows
        px, py, pz = self._p_part_world_floats
        return a * x + b * y + c * z + px, d * x + e * y + f * z + py, g * x + h * y + i * z + pz

    def _to_world_direction(self, u: float, v: float, w: float) -> tuple[float, float, float]:
        """A part-frame direction given as floats, in world axes (floats)."""
        (a, b, c), (d, e, f), (g, h, i) = self._R_world_part_rows
        return a * u + b * v + c * w, d * u + e * v + f * w, g * u + h * v + i * w

    @property
    def T_world_part(self) -> np.ndarray:
        """Pose of the part frame in the world, a 4x4 homogeneous transform (a copy)."""
        T = np.eye(4)
        T[:3, :3] = self.R_world_part
        T[:3, 3] = self.p_world_part
        return T

    def with_frame(self, T_world_part: object) -> Surface:
        """Return a copy of this surface placed at another part frame."""
        moved = copy.copy(self)
        R, p = as_transform("T_world_part", T_world_part)
        moved._set_frame(R, p)
        return moved

    # ---- the shape, in the part frame (subclasses) ---------------------------------------

    def height(self, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
        """Height ``h(x, y)`` [m] of the surface at part-frame coordinates [m] (vectorised)."""
        raise NotImplementedError

    def gradient(
        self, x: np.ndarray | float, y: np.ndarray | float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Slopes ``(dh/dx, dh/dy)`` [-] at part-frame coordinates [m] (vectorised)."""
        raise NotImplementedError

    def _height_gradient(self, x: float, y: float) -> tuple[float, float, float]:
        """Return ``(h, dh/dx, dh/dy)`` at one part-frame point (floats, per-tick path)."""
        raise NotImplementedError

    # ---- vectorised helpers (set-up) -----------------------------------------------------

    def to_part(self, p_world: np.ndarray) -> np.ndarray:
        """Express world points (..., 3) [m] in the part frame."""
        return np.asarray(p_world, dtype=float) @ self.R_world_part + self._p_part_world

    def point_world(self, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
        """Surface points (..., 3) [m] in the world above part-frame coordinates ``(x, y)``."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        p_part = np.stack((x, y, np.asarray(self.height(x, y), dtype=float)), axis=-1)
        return p_part @ self._R_part_world + self.p_world_part

    def normal_part(self, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
        """Unit outward normals (..., 3) in the part frame at ``(x, y)`` [m] (vectorised)."""
        hx, hy = self.gradient(x, y)
        hx, hy = np.broadcast_arrays(np.asarray(hx, dtype=float), np.asarray(hy, dtype=float))
        n = np.stack((-hx, -hy, np.ones_like(hx)), axis=-1)
        return n / np.linalg.norm(n, axis=-1, keepdims=True)

    def normal_world_at(self, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
        """Unit outward normals (..., 3) in the world at part-frame ``(x, y)`` [m]."""
        return self.normal_part(x, y) @ self._R_part_world

    # ---- per-tick queries (world points) -------------------------------------------------

    def distance_and_normal(self, p_world: np.ndarray) -> tuple[float, np.ndarray]:
        """Return ``(signed_distance [m], unit outward normal_world (3,))`` for one point.

        One refinement of the vertical projection (see the module docstring): the normal and
        the distance are taken at the foot point estimated from the first-order distance.
        """
        d, nx, ny, nz = self.distance_normal_xyz(*np.asarray(p_world, dtype=float).tolist())
        return d, np.array((nx, ny, nz))

    def distance_normal_xyz(self, x: float, y: float, z: float) -> tuple[float, ...]:
        """:meth:`distance_and_normal` of the world point ``(x, y, z)`` [m], all floats.

        Returns ``(d, nx, ny, nz)``: the per-tick path of the contact, free of small arrays.
        """
        x, y, z = self._to_part(x, y, z)
        h, hx, hy = self._height_gradient(x, y)
        inv = 1.0 / math.sqrt(1.0 + hx * hx + hy * hy)
        d = (z - h) * inv
        xf, yf = x + d * hx * inv, y + d * hy * inv  # foot estimate: p - d * n, in xy
        h, hx, hy = self._height_gradient(xf, yf)
        inv = 1.0 / math.sqrt(1.0 + hx * hx + hy * hy)
        d = (-hx * (x - xf) - hy * (y - yf) + (z - h)) * inv  # n(foot) . (p - foot)
        return (d, *self._to_world_direction(-hx * inv, -hy * inv, inv))

    def signed_distance(self, p_world: np.ndarray) -> float:
        """Distance [m] of a world point to the surface: > 0 above, < 0 when penetrating."""
        return self.distance_and_normal(p_world)[0]

    def normal_world(self, p_world: np.ndarray) -> np.ndarray:
        """Unit outward normal (3,) in the world at the point's projection onto the surface."""
        return self.distance_and_normal(p_world)[1]

    def project(self, p_world: np.ndarray) -> np.ndarray:
        """Closest point (3,) [m] on the surface to a world point (Gauss-Newton from above).

        Converges for points closer to the surface than its smallest radius of curvature.
        """
        px, py, pz = self.to_part(p_world).tolist()
        x, y = px, py
        for _ in range(PROJECT_MAX_ITERATIONS):
            h, hx, hy = self._height_gradient(x, y)
            # residual r = (x - px, y - py, h - pz); Jacobian J = [[1, 0], [0, 1], [hx, hy]]
            gx = (x - px) + hx * (h - pz)
            gy = (y - py) + hy * (h - pz)
            a, b, d = 1.0 + hx * hx, hx * hy, 1.0 + hy * hy
            det = a * d - b * b
            dx = -(d * gx - b * gy) / det
            dy = -(a * gy - b * gx) / det
            x, y = x + dx, y + dy
            if abs(dx) + abs(dy) < PROJECT_TOLERANCE:
                break
        h = self._height_gradient(x, y)[0]
        return self.R_world_part @ np.array((x, y, h)) + self.p_world_part

    # ---- geometry for the 3-D viewer -----------------------------------------------------

    def mesh(
        self,
        extent: tuple[float, float, float, float],
        resolution: int | tuple[int, int] = 50,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Triangulate the surface over a part-frame rectangle.

        Args:
            extent: ``(x_min, x_max, y_min, y_max)`` in the part frame [m].
            resolution: cells along x and y (one int for both).

        Returns:
            ``(vertices (V, 3) [m] in the world, faces (F, 3) int)``, faces counter-clockwise
            seen from outside (their right-hand normals point out of the material).
        """
        x_min, x_max, y_min, y_max = finite_array("extent", extent, (4,)).tolist()
        if not (x_max > x_min and y_max > y_min):
            raise InvalidParameter("extent", extent, "x_min < x_max and y_min < y_max [m]")
        nx, ny = (resolution, resolution) if np.ndim(resolution) == 0 else resolution
        nx = int(positive("resolution", nx))
        ny = int(positive("resolution", ny))
        gx, gy = np.meshgrid(np.linspace(x_min, x_max, nx + 1), np.linspace(y_min, y_max, ny + 1))
        vertices = self.point_world(gx, gy).reshape(-1, 3)
        ix, iy = np.meshgrid(np.arange(nx), np.arange(ny))
        i00 = (iy * (nx + 1) + ix).ravel()
        i10, i01 = i00 + 1, i00 + nx + 1
        i11 = i01 + 1
        faces = np.concatenate(
            (np.stack((i00, i10, i11), axis=1), np.stack((i00, i11, i01), axis=1))
        )
        return vertices, faces.astype(np.int64)
