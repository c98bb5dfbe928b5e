"""A kinematic model wrapper over Pinocchio: limits, frames, FK and Jacobians once per q.

:class:`RobotModel` owns a ``pin.Model`` and its ``pin.Data``. :meth:`RobotModel.update` runs
forward kinematics, frame placements and joint Jacobians for a configuration once; every
query after it (frame poses, frame Jacobians) reads those results without recomputing them.
Nothing here is FR5-specific: :func:`load_urdf` and :func:`load_example_robot` load any arm.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import LimitDefinitionError, ModelError

__all__ = ["JointLimits", "RobotModel", "load_example_robot", "load_urdf"]


@dataclass(frozen=True)
class JointLimits:
    """Per-joint limits, each an array of length ``nv`` (revolute joints: nq == nv).

    Attributes:
        lower: lower position limit [rad].
        upper: upper position limit [rad].
        velocity: symmetric velocity limit [rad/s].
        effort: symmetric effort limit [N m].
    """

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray

    def __post_init__(self) -> None:
        n = self.lower.shape[0]
        for name in ("upper", "velocity", "effort"):
            if getattr(self, name).shape != (n,):
                raise LimitDefinitionError(f"joint limit {name!r} must have shape ({n},)")
        bad = np.flatnonzero(self.lower > self.upper)
        if bad.size:
            raise LimitDefinitionError(
                f"joint {int(bad[0])}: lower position limit {self.lower[bad[0]]:g} rad is above "
                f"the upper limit {self.upper[bad[0]]:g} rad"
            )
        if np.any(self.velocity <= 0.0):
            raise LimitDefinitionError("joint velocity limits must be > 0 [rad/s]")

    def margin(self, q: np.ndarray) -> np.ndarray:
        """Return the distance of each joint to its nearest position limit [rad] (< 0 outside)."""
        return np.minimum(q - self.lower, self.upper - q)


class RobotModel:
    """Kinematics of a fixed-base serial arm, computed once per :meth:`update`.

    Args:
        model: a Pinocchio model with revolute (or other nq == nv) joints.
        name: a label used in messages.
        visual_model: optional visual geometry model (for meshcat).
        collision_model: optional collision geometry model.
        home: a default configuration [rad]; the mid-range configuration if omitted.
    """

    def __init__(
        self,
        model: pin.Model,
        name: str = "robot",
        visual_model: pin.GeometryModel | None = None,
        collision_model: pin.GeometryModel | None = None,
        home: np.ndarray | None = None,
    ) -> None:
        if model.nq != model.nv:
            raise ModelError(
                f"{name}: only joints with nq == nv are supported (got nq={model.nq}, "
                f"nv={model.nv})"
            )
        self.model = model
        self._q_shape = (model.nq,)
        self.data = model.createData()
        self.name = name
        self.visual_model = visual_model
        self.collision_model = collision_model
        self.limits = JointLimits(
            lower=np.array(model.lowerPositionLimit, dtype=float),
            upper=np.array(model.upperPositionLimit, dtype=float),
            velocity=np.array(model.velocityLimit, dtype=float),
            effort=np.array(model.effortLimit, dtype=float),
        )
        if home is None:
            home = 0.5 * (self.limits.lower + self.limits.upper)
        self.home = np.array(home, dtype=float)
        if self.home.shape != self._q_shape:
            raise ModelError(
                f"robot.home has {self.home.size} values for {name}'s {model.nq} arm joints "
                f"({', '.join(self.joint_names)}): expected one per joint [rad]"
            )
        outside = np.flatnonzero((self.home < self.limits.lower) | (self.home > self.limits.upper))
        if outside.size:
            j = int(outside[0])
            raise ModelError(
                f"robot.home puts joint {self.joint_names[j]} at {self.home[j]:g} rad, outside "
                f"its limits [{self.limits.lower[j]:g}, {self.limits.upper[j]:g}] rad"
            )
        self.q = self.home.copy()
        #: joints of the full description locked out of this model: name -> value [rad]
        self.locked_joints: dict[str, float] = {}
        self._frame_ids: dict[str, int] = {}
        self.update(self.q)

    @property
    def nq(self) -> int:
        """Number of configuration variables."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Number of joint velocities (== nq here)."""
        return self.model.nv

    @property
    def joint_names(self) -> list[str]:
        """Names of the actuated joints, in configuration order."""
        return [str(n) for n in self.model.names[1:]]

    @property
    def frame_names(self) -> list[str]:
        """Names of every frame in the model."""
        return [str(f.name) for f in self.model.frames]

    def frame_id(self, name: str) -> int:
        """Return the id of frame ``name`` (cached); raise :class:`ModelError` if missing."""
        fid = self._frame_ids.get(name)
        if fid is None:
            if not self.model.existFrame(name):
                raise ModelError(
                    f"{self.name} has no frame {name!r}; frames include "
                    + ", ".join(self.frame_names[-8:])
                )
            fid = self.model.getFrameId(name)
            self._frame_ids[name] = fid
        return fid

    def update(self, q: np.ndarray) -> None:
        """Compute FK, frame placements and joint Jacobians at ``q`` [rad], once."""
        q = np.asarray(q, dtype=float)
        if q.shape != self._q_shape:
            raise ModelError(f"{self.name}: q must have shape ({self.nq},), got {q.shape}")
        self.q = q.copy()
        pin.computeJointJacobians(self.model, self.data, self.q)
        pin.updateFramePlacements(self.model, self.data)

    def frame_pose(self, frame: str | int) -> pin.SE3:
        """Return ``T_world_frame`` at the last :meth:`update` (a copy)."""
        fid = frame if isinstance(frame, int) else self.frame_id(frame)
        return pin.SE3(self.data.oMf[fid])

    def frame_jacobian(
        self,
        frame: str | int,
        reference: pin.ReferenceFrame = pin.LOCAL,
    ) -> np.ndarray:
        """Return the 6 x nv frame Jacobian (linear rows first) at the last :meth:`update`.

        ``reference`` is ``pin.LOCAL`` (body twist in the frame), ``pin.LOCAL_WORLD_ALIGNED``
        or ``pin.WORLD``.
        """
        fid = frame if isinstance(frame, int) else self.frame_id(frame)
        return pin.getFrameJacobian(self.model, self.data, fid, reference)

    def random_configuration(self, rng: np.random.Generator, margin: float = 0.0) -> np.ndarray:
        """Return a configuration drawn uniformly inside the limits shrunk by ``margin`` [rad]."""
        lower = self.limits.lower + margin
        upper = self.limits.upper - margin
        return rng.uniform(lower, upper)

    def add_frame(self, name: str, parent_frame: str, placement: pin.SE3) -> int:
        """Add a fixed frame at ``placement`` relative to ``parent_frame``; return its id.

        The model's data is rebuilt, so call this at set-up, not in a loop.
        """
        if self.model.existFrame(name):
            raise ModelError(f"{self.name} already has a frame {name!r}")
        parent_id = self.frame_id(parent_frame)
        parent = self.model.frames[parent_id]
        frame = pin.Frame(
            name,
            parent.parentJoint,
            parent_id,
            parent.placement * placement,
            pin.FrameType.OP_FRAME,
        )
        fid = self.model.addFrame(frame)
        self._rebuild_data()
        return fid

    def add_body_inertia(self, frame: str, inertia: pin.Inertia) -> None:
        """Rigidly attach a body of spatial ``inertia`` (expressed in ``frame``) to its link.

        The inertia is added to the joint that carries ``frame`` (e.g. a tool on the flange);
        the model's data is rebuilt, so call this at set-up, not in a loop.
        """
        fid = self.frame_id(frame)
        placed = self.model.frames[fid]
        joint = placed.parentJoint
        self.model.inertias[joint] = pin.Inertia(self.model.inertias[joint]) + placed.placement.act(
            inertia
        )
        self._rebuild_data()

    def _rebuild_data(self) -> None:
        self.data = self.model.createData()
        self._frame_ids.clear()
        self.update(self.q)


def load_urdf(
    path: str | Path,
    name: str | None = None,
    package_dirs: list[str] | None = None,
    home: np.ndarray | None = None,
    geometry: bool = True,
) -> RobotModel:
    """Load any URDF as a :class:`RobotModel` (visual and collision geometry if asked)."""
    path = Path(path)
    if not path.is_file():
        raise ModelError(f"URDF file {str(path)!r} does not exist")
    dirs = package_dirs if package_dirs is not None else [str(path.parent)]
    try:
        model = pin.buildModelFromUrdf(str(path))
        visual = collision = None
        if geometry:
            visual = pin.buildGeomFromUrdf(
                model, str(path), pin.GeometryType.VISUAL, package_dirs=dirs
            )
            collision = pin.buildGeomFromUrdf(
                model, str(path), pin.GeometryType.COLLISION, package_dirs=dirs
            )
    except (RuntimeError, ValueError) as error:
        raise ModelError(f"cannot load URDF {str(path)!r}: {error}") from None
    return RobotModel(model, name or path.stem, visual, collision, home)


def load_example_robot(name: str, home: np.ndarray | None = None) -> RobotModel:
    """Load an arm from example-robot-data by name (e.g. ``"ur5"``) as a :class:`RobotModel`."""
    import example_robot_data

    known = sorted(getattr(example_robot_data, "ROBOTS", {}))
    if known and name not in known:
        close = difflib.get_close_matches(name, known, n=1)
        raise ModelError(
            f"robot.name = {name!r} is not allowed: expected 'fr5', a .urdf file or an "
            "example-robot-data robot: "
            + ", ".join(known)
            + (f" (did you mean {close[0]!r}?)" if close else "")
        )
    try:
        robot = example_robot_data.load(name)
    except (ValueError, KeyError, ImportError, RuntimeError) as error:
        raise ModelError(f"example-robot-data has no robot {name!r}: {error}") from None
    return RobotModel(robot.model, name, robot.visual_model, robot.collision_model, home)
