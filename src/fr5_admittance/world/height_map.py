"""A freeform surface from a grid of heights, interpolated by a C1 bicubic (Catmull-Rom)."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from .._checks import finite_array, positive
from ..errors import InvalidParameter
from .surface import Surface

__all__ = ["HeightMap"]

# Catmull-Rom basis: p(u) = [1 u u^2 u^3] @ _M @ [p-1 p0 p1 p2]; interpolating and C1.
_M = 0.5 * np.array(
    [[0.0, 2.0, 0.0, 0.0], [-1.0, 0.0, 1.0, 0.0], [2.0, -5.0, 4.0, -1.0], [-1.0, 3.0, -3.0, 1.0]]
)
MIN_SAMPLES = 2  # [-] per axis: one cell


def _pad_extrapolated(a: np.ndarray, axis: int) -> np.ndarray:
    """Add one sample at each end of ``axis``, extrapolated quadratically (linearly if 2).

    Quadratic extrapolation makes the border tangents second-order one-sided differences, so
    the border cells are as accurate as the interior ones to leading order.
    """
    a = np.moveaxis(a, axis, 0)
    if a.shape[0] >= 3:
        first = 3.0 * a[0] - 3.0 * a[1] + a[2]
        last = 3.0 * a[-1] - 3.0 * a[-2] + a[-3]
    else:
        first, last = 2.0 * a[0] - a[1], 2.0 * a[-1] - a[-2]
    return np.moveaxis(np.concatenate((first[None], a, last[None])), 0, axis)


class HeightMap(Surface):
    """Heights sampled on a regular grid, ``heights[iy, ix]`` at ``origin + (ix, iy) * spacing``.

    The bicubic Catmull-Rom interpolant passes through every sample and has a continuous
    gradient, so normals vary smoothly. Its 16 polynomial coefficients per cell are computed
    at set-up; a query costs one cell lookup. Past the grid's border the height stays at the
    border value (the slope across the border is zero there).

    Args:
        heights: (ny, nx) heights [m], ``nx, ny >= 2``.
        spacing: grid spacing [m], the same along x and y.
        origin_xy: part-frame coordinates [m] of ``heights[0, 0]``.
        T_world_part: pose of the part frame.
    """

    def __init__(
        self,
        heights: np.ndarray,
        spacing: float,
        origin_xy: tuple[float, float] = (0.0, 0.0),
        T_world_part: object = None,
    ) -> None:
        self.heights = finite_array("heights", heights)
        if self.heights.ndim != 2 or min(self.heights.shape) < MIN_SAMPLES:
            raise InvalidParameter(
                "heights",
                self.heights.shape,
                f"a 2-D array with at least {MIN_SAMPLES} samples per axis",
            )
        self.spacing = positive("spacing", spacing, "m")
        self.origin_xy = finite_array("origin_xy", origin_xy, (2,))
        self._ny, self._nx = self.heights.shape
        self._x0, self._y0 = self.origin_xy.tolist()
        self._x1 = self._x0 + (self._nx - 1) * self.spacing
        self._y1 = self._y0 + (self._ny - 1) * self.spacing
        self._coeffs = self._cell_coefficients(self.heights)
        super().__init__(T_world_part)

    @classmethod
    def from_function(
        cls,
        func: Callable[[np.ndarray, np.ndarray], np.ndarray],
        size_xy: tuple[float, float],
        spacing: float,
        origin_xy: tuple[float, float] = (0.0, 0.0),
        T_world_part: object = None,
    ) -> HeightMap:
        """Sample ``func(x, y) -> h`` [m] over ``size_xy`` [m] from ``origin_xy`` [m]."""
        spacing = positive("spacing", spacing, "m")
        lx, ly = finite_array("size_xy", size_xy, (2,)).tolist()
        nx = max(MIN_SAMPLES, int(math.ceil(lx / spacing - 1e-9)) + 1)
        ny = max(MIN_SAMPLES, int(math.ceil(ly / spacing - 1e-9)) + 1)
        x0, y0 = finite_array("origin_xy", origin_xy, (2,)).tolist()
        gx, gy = np.meshgrid(x0 + spacing * np.arange(nx), y0 + spacing * np.arange(ny))
        return cls(np.asarray(func(gx, gy), dtype=float), spacing, (x0, y0), T_world_part)

    @staticmethod
    def _cell_coefficients(heights: np.ndarray) -> np.ndarray:
        """Return (ny-1, nx-1, 4, 4) coefficients ``C`` with ``h = V^T C U`` in each cell."""
        padded = _pad_extrapolated(_pad_extrapolated(heights, axis=0), axis=1)
        ny, nx = heights.shape
        iy, ix = np.meshgrid(np.arange(ny - 1), np.arange(nx - 1), indexing="ij")
        offsets = np.arange(4)
        patches = padded[
            iy[..., None, None] + offsets[:, None], ix[..., None, None] + offsets[None, :]
        ]  # (ny-1, nx-1, 4, 4), rows along y
        return np.ascontiguousarray(np.einsum("ab,...bc,dc->...ad", _M, patches, _M))

    def _locate(self, x: np.ndarray, y: np.ndarray):
        fx = (np.clip(x, self._x0, self._x1) - self._x0) / self.spacing
        fy = (np.clip(y, self._y0, self._y1) - self._y0) / self.spacing
        ix = np.minimum(fx.astype(np.int64), self._nx - 2)
        iy = np.minimum(fy.astype(np.int64), self._ny - 2)
        return ix, iy, fx - ix, fy - iy

    def height(self, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
        """Height [m] at part-frame ``(x, y)`` [m] (vectorised)."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        ix, iy, u, v = self._locate(x, y)
        U = np.stack((np.ones_like(u), u, u * u, u * u * u), axis=-1)
        V = np.stack((np.ones_like(v), v, v * v, v * v * v), axis=-1)
        return np.einsum("...a,...ab,...b->...", V, self._coeffs[iy, ix], U)

    def gradient(
        self, x: np.ndarray | float, y: np.ndarray | float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Slopes ``(dh/dx, dh/dy)`` [-] at part-frame ``(x, y)`` [m] (vectorised)."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        ix, iy, u, v = self._locate(x, y)
        zero, one = np.zeros_like(u), np.ones_like(u)
        U = np.stack((one, u, u * u, u * u * u), axis=-1)
        V = np.stack((one, v, v * v, v * v * v), axis=-1)
        dU = np.stack((zero, one, 2.0 * u, 3.0 * u * u), axis=-1)
        dV = np.stack((zero, one, 2.0 * v, 3.0 * v * v), axis=-1)
        C = self._coeffs[iy, ix]
        inside_x = (x >= self._x0) & (x <= self._x1)
        inside_y = (y >= self._y0) & (y <= self._y1)
        hx = np.einsum("...a,...ab,...b->...", V, C, dU) / self.spacing
        hy = np.einsum("...a,...ab,...b->...", dV, C, U) / self.spacing
        return np.where(inside_x, hx, 0.0), np.where(inside_y, hy, 0.0)

    def _height_gradient(self, x: float, y: float) -> tuple[float, float, float]:
        fx = (min(max(x, self._x0), self._x1) - self._x0) / self.spacing
        fy = (min(max(y, self._y0), self._y1) - self._y0) / self.spacing
        ix = min(int(fx), self._nx - 2)
        iy = min(int(fy), self._ny - 2)
        u, v = fx - ix, fy - iy
        # rows of C are powers of v; each row is evaluated in u (and d/du) by Horner
        rows = self._coeffs[iy, ix].tolist()
        r = [c0 + u * (c1 + u * (c2 + u * c3)) for c0, c1, c2, c3 in rows]
        dr = [c1 + u * (2.0 * c2 + 3.0 * u * c3) for _, c1, c2, c3 in rows]
        h = r[0] + v * (r[1] + v * (r[2] + v * r[3]))
        hx = (dr[0] + v * (dr[1] + v * (dr[2] + v * dr[3]))) / self.spacing
        hy = (r[1] + v * (2.0 * r[2] + 3.0 * v * r[3])) / self.spacing
        if not self._x0 <= x <= self._x1:
            hx = 0.0
        if not self._y0 <= y <= self._y1:
            hy = 0.0
        return h, hx, hy
