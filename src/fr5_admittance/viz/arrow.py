"""A force arrow in meshcat: a shaft and a head whose length follows the force [N].

The arrow node's frame sits at the anchor point with its y axis (three.js cylinders are
y-aligned) along the force; its children ``shaft`` and ``head`` carry the length as a scale
and an offset, so one set of unit meshes serves every force without re-sending geometry.
"""

from __future__ import annotations

import meshcat.geometry as mg
import numpy as np

__all__ = ["ArrowGeometry", "rotation_y_to"]

SHAFT_RADIUS = 0.004  # [m]
HEAD_LENGTH = 0.02  # [m]
HEAD_RADIUS = 0.009  # [m]
MIN_FORCE = 1e-6  # [N] below this the arrow is hidden (scaled to ~0)
_HIDDEN = 1e-6  # a scale three.js can still invert


def rotation_y_to(direction: np.ndarray) -> np.ndarray:
    """Return a rotation matrix whose y axis is the unit vector ``direction``."""
    y = np.asarray(direction, dtype=float)
    y = y / np.linalg.norm(y)
    helper = np.array([1.0, 0.0, 0.0]) if abs(y[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    x = np.cross(y, helper)
    x /= np.linalg.norm(x)
    z = np.cross(x, y)
    return np.column_stack([x, y, z])


class ArrowGeometry:
    """The force arrow's geometry and its per-instant transforms.

    Args:
        scale: arrow length per newton [m/N].
        anchor: ``"tail"`` (arrow starts at the point) or ``"head"`` (it ends there).
    """

    def __init__(self, scale: float, anchor: str = "tail") -> None:
        self.scale = scale
        self.anchor = anchor

    def load(self, node) -> None:
        """Send the unit shaft and head meshes under meshcat node ``node``."""
        # Drawn over everything: a force along the tool axis lies inside the tool's body.
        material = mg.MeshLambertMaterial(
            color=0xFFFFFF, depthTest=False, transparent=True, opacity=0.95
        )
        node["shaft"].set_object(mg.Cylinder(1.0, SHAFT_RADIUS), material)
        node["head"].set_object(
            mg.Cylinder(HEAD_LENGTH, radiusTop=0.0, radiusBottom=HEAD_RADIUS), material
        )

    def transforms(
        self, point: np.ndarray, force: np.ndarray
    ) -> tuple[np.ndarray, dict[str, tuple[np.ndarray, np.ndarray]]]:
        """Return the arrow frame (4x4) and each part's (position, scale) in that frame.

        Args:
            point: the anchor point, world frame [m].
            force: the force, world frame [N].
        """
        magnitude = float(np.linalg.norm(force))
        T = np.eye(4)
        if magnitude < MIN_FORCE:
            T[:3, 3] = point
            hidden = np.full(3, _HIDDEN)
            return T, {"shaft": (np.zeros(3), hidden), "head": (np.zeros(3), hidden)}
        length = magnitude * self.scale
        head = min(HEAD_LENGTH, length)
        shaft = max(length - head, _HIDDEN)
        R = rotation_y_to(force)
        start = point if self.anchor == "tail" else point - length * R[:, 1]
        T[:3, :3] = R
        T[:3, 3] = start
        head_scale = head / HEAD_LENGTH
        parts = {
            "shaft": (np.array([0.0, 0.5 * shaft, 0.0]), np.array([1.0, shaft, 1.0])),
            "head": (
                np.array([0.0, shaft + 0.5 * head, 0.0]),
                np.full(3, head_scale),
            ),
        }
        return T, parts

    def show(self, node, point: np.ndarray, force: np.ndarray, rgb: np.ndarray) -> None:
        """Place and colour the arrow now (live view)."""
        T, parts = self.transforms(point, force)
        node.set_transform(T)
        color = [float(c) for c in rgb] + [1.0]
        for name, (position, scale) in parts.items():
            M = np.diag(np.append(scale, 1.0))
            M[:3, 3] = position
            node[name].set_transform(M)
            node[name].set_property("color", color)

    def key(self, frame, point: np.ndarray, force: np.ndarray, rgb: np.ndarray) -> None:
        """Write the arrow's keys into an animation frame (``Animation.at_frame(...)[path]``)."""
        T, parts = self.transforms(point, force)
        frame.set_transform(T)
        color = [float(c) for c in rgb]
        for name, (position, scale) in parts.items():
            frame[name].set_property("position", "vector3", [float(v) for v in position])
            frame[name].set_property("scale", "vector3", [float(v) for v in scale])
            frame[name]["<object>"].set_property("material.color", "color", color)
