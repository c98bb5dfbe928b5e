"""A tube mesh around a polyline, so a path reads at any zoom (WebGL lines are 1 px wide)."""

from __future__ import annotations

import numpy as np

__all__ = ["tube_mesh"]


def tube_mesh(
    points: np.ndarray, radius: float, sides: int = 6, colors: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Triangulate a tube of ``radius`` [m] around the polyline ``points`` (N, 3) [m].

    Rings are built in frames transported along the path (no twist flips at bends).

    Args:
        points: (N, 3) polyline vertices, N >= 2, world frame [m].
        radius: tube radius [m].
        sides: vertices per ring.
        colors: optional (N, 3) RGB per polyline vertex, repeated on its ring.

    Returns:
        ``(vertices (N*sides, 3), faces (2*(N-1)*sides, 3), vertex colours or None)``.
    """
    points = np.asarray(points, dtype=float)
    keep = np.ones(len(points), dtype=bool)
    keep[1:] = np.linalg.norm(np.diff(points, axis=0), axis=1) > 1e-9  # drop repeats
    points = points[keep]
    if colors is not None:
        colors = np.asarray(colors, dtype=float)[keep]
    if len(points) < 2:
        points = np.vstack([points[:1], points[:1] + [0.0, 0.0, 1e-6]])
        if colors is not None:
            colors = np.vstack([colors[:1], colors[:1]])
    tangents = np.gradient(points, axis=0)
    tangents /= np.linalg.norm(tangents, axis=1, keepdims=True)
    normal = np.cross(tangents[0], [0.0, 0.0, 1.0])
    if np.linalg.norm(normal) < 1e-6:
        normal = np.cross(tangents[0], [1.0, 0.0, 0.0])
    normal /= np.linalg.norm(normal)
    angles = np.linspace(0.0, 2.0 * np.pi, sides, endpoint=False)
    rings = np.empty((len(points), sides, 3))
    for i, (p, t) in enumerate(zip(points, tangents, strict=True)):
        normal = normal - np.dot(normal, t) * t  # transport: remove the tangent part
        normal /= np.linalg.norm(normal)
        binormal = np.cross(t, normal)
        rings[i] = p + radius * (
            np.outer(np.cos(angles), normal) + np.outer(np.sin(angles), binormal)
        )
    n = len(points)
    ring = np.arange(sides)
    a = (np.arange(n - 1)[:, None] * sides + ring[None, :]).ravel()
    b = (np.arange(n - 1)[:, None] * sides + ((ring + 1) % sides)[None, :]).ravel()
    faces = np.concatenate([np.stack([a, b, b + sides], 1), np.stack([a, b + sides, a + sides], 1)])
    vertex_colors = None if colors is None else np.repeat(colors, sides, axis=0)
    return rings.reshape(-1, 3), faces.astype(np.int64), vertex_colors
