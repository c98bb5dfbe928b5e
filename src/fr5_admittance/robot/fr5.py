"""The FAIRINO FR5 with its polishing tool (any other arm: :mod:`.load`).

The FR5 description is the project's own URDF (``robots/fr5_urdf/fr5.urdf``: the
manufacturer's fairino5_v6 joint origins, limits and inertials with primitive geometry). It is
found through the ``FR5_ADMITTANCE_URDF`` environment variable if set, else in the repository
next to the (editable-installed) package.

Home configuration: the tool z axis points straight down (world -z), the tool x axis along
world +x, the flange at (0.45, 0, 0.43) m, so the default 0.18 m tool's tip sits at
(0.45, 0, 0.25) m in front of the robot. The elbow is up and bent by about 104 deg, j5 is at
+90 deg (farthest from the wrist singularity at 0), and every joint is at least 1 rad from its
limits. :func:`fr5_tool_down_configuration` computes such configurations in closed form.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from .. import _checks
from ..errors import ModelError
from .model import RobotModel, load_urdf
from .tool import DEFAULT_TOOL_MASS, DEFAULT_TOOL_OFFSET, PolishingTool, attach_tool

__all__ = [
    "FLANGE_FRAME",
    "FR5_HOME",
    "FR5_HOME_FLANGE_POSITION",
    "FR5_URDF_ENV",
    "fr5_tool_down_configuration",
    "fr5_urdf_path",
    "load_fr5",
]

FR5_URDF_ENV = "FR5_ADMITTANCE_URDF"
FLANGE_FRAME = "flange"

# Chain lengths exactly as the URDF writes them (fairino5_v6; the DH table rounds
# 0.39501 to 0.395 and 0.1021 to 0.102) [m].
_D1 = 0.152  # base -> j2 height
_A2 = 0.425  # upper arm, j2 -> j3
_A3 = 0.39501  # forearm, j3 -> j4
_D4 = 0.1021  # j4 -> j5, lateral wrist offset along j4's axis
_D5 = 0.102  # j5 -> j6 along j5's axis
_D6 = 0.100  # j6 -> flange along j6's axis

FR5_HOME_FLANGE_POSITION = np.array([0.45, 0.0, 0.43])  # p_world_flange at home [m]


def fr5_tool_down_configuration(p_world_flange: np.ndarray) -> np.ndarray:
    """Return the elbow-up FR5 configuration [rad] with the flange at ``p_world_flange`` [m].

    The flange z axis points down (world -z), its x axis along world +x, j5 = +pi/2.
    Closed form: j1 cancels the lateral wrist offset, j2/j3 solve the planar two-link arm to
    j4, and j4 = -3 pi/2 - j2 - j3 keeps the wrist level.

    Raises:
        ModelError: if the point is out of reach of such a configuration.
    """
    x, y, z = _checks.finite_array("p_world_flange", p_world_flange, (3,))
    r = math.hypot(x, y)
    if r <= _D4 + _D5:
        raise ModelError(f"flange position {(x, y, z)} is too close to the j1 axis")
    q1 = math.atan2(y, x) + math.asin(_D4 / r)
    # j4 in the arm plane, relative to j2: forward distance and height [m].
    forward = math.sqrt(r**2 - _D4**2) - _D5
    up = z + _D6 - _D1
    cos_q3 = (forward**2 + up**2 - _A2**2 - _A3**2) / (2.0 * _A2 * _A3)
    if abs(cos_q3) > 1.0:
        raise ModelError(f"flange position {(x, y, z)} is out of the FR5's reach")
    q3 = -math.acos(cos_q3)  # elbow up
    elevation_upper_arm = math.atan2(up, forward) - math.atan2(
        _A3 * math.sin(q3), _A2 + _A3 * math.cos(q3)
    )
    q2 = elevation_upper_arm - math.pi  # j2 = 0 points the upper arm backwards (-x)
    q4 = -1.5 * math.pi - q2 - q3
    return np.array([q1, q2, q3, q4, 0.5 * math.pi, q1 - 0.5 * math.pi])


FR5_HOME = fr5_tool_down_configuration(FR5_HOME_FLANGE_POSITION)


def fr5_urdf_path() -> Path:
    """Return the FR5 URDF path: ``$FR5_ADMITTANCE_URDF`` if set, else the repository's.

    Raises:
        ModelError: if the file does not exist.
    """
    override = os.environ.get(FR5_URDF_ENV)
    if override:
        path = Path(override).expanduser()
        if not path.is_file():
            raise ModelError(f"{FR5_URDF_ENV}={override!r} does not name an existing file")
        return path
    # src/fr5_admittance/robot/fr5.py -> repository root is three folders up.
    path = Path(__file__).resolve().parents[3] / "robots" / "fr5_urdf" / "fr5.urdf"
    if not path.is_file():
        raise ModelError(
            f"FR5 URDF not found at {str(path)!r}; install the package editable from the "
            f"repository or set {FR5_URDF_ENV} to the file"
        )
    return path


def load_fr5(
    tool: bool = True,
    tool_offset: float = DEFAULT_TOOL_OFFSET,
    tool_mass: float = DEFAULT_TOOL_MASS,
    geometry: bool = True,
    home: np.ndarray | None = None,
) -> RobotModel:
    """Load the FR5 (home :data:`FR5_HOME`), with the polishing tool on the flange if asked.

    Args:
        tool: mount the tool (frames ``ft_sensor``, ``tool_tip``; mass; visuals).
        tool_offset: flange -> tool tip along the flange z axis [m], in (0, 0.5).
        tool_mass: total tool mass [kg], >= 0.
        geometry: also build visual and collision geometry (for meshcat).
        home: the home configuration [rad]; :data:`FR5_HOME` by default.
    """
    spec = PolishingTool(tool_offset, tool_mass) if tool else None
    start = FR5_HOME if home is None else home
    robot = load_urdf(fr5_urdf_path(), name="fr5", home=start, geometry=geometry)
    if spec is not None:
        attach_tool(robot, spec, FLANGE_FRAME)
    return robot
