"""A MuJoCo physics plant: the FR5's rigid-body dynamics under joint position servos.

:class:`MujocoPlant` implements :class:`~fr5_admittance.plants.plant.Plant`: ``reset(q0)``,
then one control period per ``step(q_cmd)``, each returning the joints and the F/T reading
after it. Needs the optional extra ``mujoco`` (``pip install -e ".[mujoco]"``).

What is simulated (the model is built by :mod:`.model`):

- **Arm**: ``robots/fr5_urdf/fr5.urdf`` through MuJoCo's own URDF import; link inertials are
  the URDF's (``inertia="urdf"``, 31.9 kg with the base) or the vendor manual's masses
  (``inertia="manual"``: 4.64/10.08/2.71/1.56/1.56/0.36 kg). Assumption for "manual": each
  link keeps the URDF's centre of mass and the shape of its inertia, its inertia tensor scaled
  by the mass ratio (the manual gives masses only). Gravity is compensated like the FR5's
  controller does (``gravcomp = 1`` on every link and on the tool, i.e. the payload is set).
- **Joint servo**: a ``position`` actuator per joint, fed ``q_cmd`` (held over the period,
  after ``servo_delay_ticks`` of transport delay). Gains rule, per joint, at every
  :meth:`MujocoPlant.reset`: with ``I`` the diagonal of the joint-space inertia at ``q0``
  (links + tool + armature :data:`~.model.DEFAULT_ARMATURE`), the loop ``I q'' = kp (q_cmd - q)
  - kv q'`` gets two real poles, the fast one :data:`~.model.FAST_POLE_RATIO` (10) times the
  slow one, placed so that its step response reaches 63 % at ``tau`` (corrected for the physics
  step ``h`` so the discrete response matches the exactly discretised lag of the kinematic
  servo): ``kp = I / (tau_s tau_f)``, ``kv = I (1/tau_s + 1/tau_f)``, ``kv / kp = tau_s + tau_f
  ~ tau`` (:func:`~.model.lag_gains`). Such a damping-dominated PD with armature behaves like
  the kinematic plant's first-order lag; ``servo_tau = 0`` asks for the stiffest well-behaved
  loop, ``tau = max(2 h, 2 ms)`` (:data:`STIFF_TAU`). Measured (dt = h = 1 ms, small steps from
  home, every joint): 63 % at 1.08 tau (tau = 2 ms), 1.03 tau (4 ms), 1.005 tau (20 ms), no
  overshoot; the other joints move by at most 7 % of the step (inertial coupling). The URDF's
  effort limits (150 N m j1..j3, 28 N m j4..j6) are off by default (``torque_limits``): a lag
  fed a staircase of commands needs impulsive torques at each step, and clamped torques make
  MuJoCo's implicit integration disagree with its own force sensors (measured: a 3.7 N false Fz
  at 8 ms periods, 20 mm/s).
- **Tool**: a rigid body welded at the flange with sites ``ft_sensor`` (the flange, our sensor
  frame) and ``tool_tip`` (the undeflected tip), and below it the **sprung tip**: a light body
  (``tip_mass``) on a slide joint along the tool z with stiffness ``contact_stiffness`` [N/m]
  and damping ``contact_damping`` [N s/m], resting on a stop in the air, carrying a sphere of
  ``tip_radius`` whose lowest point is the tip. Together they have the inertia of sensor disk
  + spindle + pad (:class:`~fr5_admittance.robot.tool.PolishingTool`). The tip-part contact
  is stiff (a flat impedance, a 5 ms time constant: :data:`~.model.CONTACT_TIMECONST`), so
  the spring is most of the contact compliance; the contact's own, ``c`` [m/N]
  (:func:`~.model.contact_compliance`), is taken off it: the spring is ``k / (1 - k c)``,
  the two in series ``k``. A stiffer, 2 ms contact let the 50 g tip go for single physics
  steps when the tool jittered at the control rate. A spring ``s`` along the tool axis
  under a surface whose normal is at ``theta`` to it is ``s / cos^2(theta)`` stiff along the
  normal; each period the spring (and its damper) is set to ``k_s cos^2(theta)`` of the real
  surface under the tip, so that the contact is ``k`` [N/m] stiff along the surface's normal,
  as the kinematic plant's spring contact is (``Truth.stiffness``: ``k``). With the spring
  held at ``k`` the two plants' contacts differ on a tilted surface (measured on
  ``paper-sine``, 17 degrees of tilt: the true steady band 12 % narrower on MuJoCo).
  MuJoCo's ``solref`` is no stiffness in N/m; a sprung workpiece was tried first and lost
  contact whenever the tool moved jerkily (8 ms periods) or slid with friction.
- **Friction**: MuJoCo's contact is frictionless; the plant applies the kinematic contact's
  smoothed Coulomb law at the contact point each period (see :meth:`MujocoPlant.
  _apply_friction`).
- **F/T sensor**: MuJoCo's ``force``/``torque`` site sensors at ``ft_sensor`` report what the
  flange exerts on the tool (measured: tool down in the air, ``Fz = -m g``). The plant reports
  the opposite, the wrench of everything else on the tool (contact + the tool's weight - its
  inertia) in the ``ft_sensor`` frame, moments about its origin: the stack's convention
  (pressing reads ``Fz < 0``); tool down in the air it reads ``Fz = +m_tool g``, as a real
  sensor before payload compensation; in motion it has the tool's inertia ``-m a`` of the
  motion integrated (see :meth:`MujocoPlant._physics_step`). The observation carries the
  joint velocities at the period's end (``dq``). That raw reading goes through a
  :class:`~fr5_admittance.sim.sensor.ForceTorqueSensor` (delay, bias, noise, low-pass), the
  same pipeline as the kinematic plant's.
- **Workpiece**: the world :class:`~fr5_admittance.world.Surface`: planes a static box over a
  part-frame region; curved parts a contact patch, a box the plant lays tangent to the real
  surface under the tip before every physics step (see :func:`.model.add_workpiece`).
- **Truth**: the force on the tool (world): the tip body's external force ``cfrc_ext``,
  i.e. the contacts plus the friction applied (equal to ``mj_contactForce`` summed + the
  friction: :meth:`MujocoPlant.summed_contact_force`, held equal by a test; ``cfrc_ext``
  is the cheaper read); its part along the actual surface's normal at the tip; along the
  tool axis; the stiffness; the undeflected tip.

One control period: the command is set, then ``substeps`` physics steps (``implicitfast``).
The reading and the truth forces are the means over the period of what MuJoCo applied in its
steps (a sensor that averages over its sample period); ``q`` and the tip are at the period's
end. (Forces re-evaluated at the end, with the old command, are forces never applied: they
showed tool inertia of 5 N that the motion did not have.)
"""

from __future__ import annotations

import copy
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

try:
    import mujoco
except ImportError as _error:  # pragma: no cover - depends on the environment
    raise ImportError(
        "the MuJoCo plant needs the 'mujoco' package: pip install -e '.[mujoco]'"
    ) from _error

from ..._checks import count, finite_array, non_negative, one_of, positive
from ...errors import InvalidParameter, ModelError, UnstableSettings
from ...robot.fr5 import fr5_urdf_path
from ...robot.tool import DEFAULT_TOOL_MASS, DEFAULT_TOOL_OFFSET, PolishingTool
from ...sim.sensor import ForceTorqueSensor
from ...world import DEFAULT_SLIP_SPEED, Surface
from ...world.stiffness import as_stiffness
from ..plant import NO_TRUTH, Observation, Truth
from .model import (
    ARM_JOINTS,
    DEFAULT_ARMATURE,
    TIP_TRAVEL,
    build_model,
    contact_compliance,
    lag_gains,
    patch_pose,
)

__all__ = [
    "INERTIA_KINDS",
    "MAX_PHYSICS_STEP",
    "STIFF_TAU",
    "STIFF_TAU_STEPS",
    "WARNINGS",
    "MujocoPlant",
    "MujocoSettings",
]

INERTIA_KINDS = ("urdf", "manual")
MAX_PHYSICS_STEP = 1e-3  # [s] the default physics step is the longest that divides dt under it
STIFF_TAU_STEPS = 2.0  # servo_tau = 0: the lag of this many physics steps, and at least
#: STIFF_TAU [s]: stiffer loops need gains so high that MuJoCo's force sensors (which use the
#: explicit acceleration) part from its implicit integration. Measured on the paper's sine at
#: 0.1 ms steps: the sensor minus the contact force followed the tool's acceleration as if
#: 5.4 kg moved (tau = 0.2 ms), 2.2 kg (1 ms), 1.55 kg (3 ms); the tool is 1.2 kg.
STIFF_TAU = 0.002
#: Below this cos^2 of the tool's angle to the surface normal the tip's spring is not scaled
#: (a tool lying along the surface: no pressing along its axis to speak of).
MIN_COS_SQUARED = 1e-6
#: The largest share of the contact's compliance the plant takes off the tip's spring: the
#: stiffness asked for at most this times the stiffness of the tip-part contact itself.
MAX_CONTACT_SHARE = 0.5
SPRING_STEP_LIMIT = 0.5  # [-] largest omega * h of the sprung tip (MuJoCo's springs: explicit)
DAMPER_STEP_LIMIT = 2.0  # [-] largest b * h / m of the sprung tip against the stiff contact
ABSOLUTE_DT_TOLERANCE = 1e-9  # [s] timestep * substeps must equal dt to this
SLIP_SQ = DEFAULT_SLIP_SPEED**2  # [m^2/s^2] friction smoothing, as the kinematic contact

#: MuJoCo's warnings in this process (the first :data:`MAX_WARNINGS`). MuJoCo's own handler
#: appends them to ``MUJOCO_LOG.TXT`` in the working directory, wherever a run is started;
#: this module's handler, installed unless the program set one, keeps them here and says
#: each on stderr instead.
WARNINGS: list[str] = []
MAX_WARNINGS = 100


def _warning(message: str) -> None:
    if len(WARNINGS) < MAX_WARNINGS:
        WARNINGS.append(message)
    print(f"warning: MuJoCo: {message}", file=sys.stderr)


if mujoco.get_mju_user_warning() is None:
    mujoco.set_mju_user_warning(_warning)


@dataclass(frozen=True)
class MujocoSettings:
    """Everything a :class:`MujocoPlant` is built from but the part (explicit, no TOML yet).

    Timing:
        dt: control period [s] (one :meth:`MujocoPlant.step`).
        timestep: physics timestep [s]; ``None``: ``dt / substeps``.
        substeps: physics steps per control period; ``None``: ``dt / timestep``. Both
            ``None``: the fewest steps of at most 1 ms. Given both, ``timestep * substeps``
            must equal ``dt`` within 1e-9 s.

    Arm and servo:
        inertia: ``"urdf"`` (the URDF's link inertials, the default: the only complete and
            self-consistent set of masses, centres of mass and tensors, the vendor's own ROS
            description, and the model the stack's kinematics load) or ``"manual"`` (the
            manual's masses, tensors scaled by the mass ratio). Under the position servos
            the choice changes little: the gains follow the inertia at each reset.
        armature: joint armature j1..j6 [kg m^2] (the reflected rotor inertia).
        servo_tau: joint-loop time constant [s]; 0 = the stiffest well-behaved loop
            (``2 * timestep``, at least :data:`STIFF_TAU`).
        servo_delay_ticks: transport delay of the joint command [ticks].
        torque_limits: clamp the servo torques at the URDF's effort limits (off: see the
            module doc).

    Contact and part:
        contact_stiffness: the contact stiffness [N/m] (the sprung tip's spring), or a law
            ``k(t [s], p_world) -> N/m`` (e.g. :class:`~fr5_admittance.world.PaperStiffness`),
            applied each period at the tip.
        contact_damping: the contact damping [N s/m] (the sprung tip's damper); refused if
            ``contact_damping * timestep / tip_mass > 2`` (measured: 4 oscillates).
        friction: Coulomb friction coefficient tool-part [-].

    Tool:
        tool_offset: flange -> tool tip along the flange z [m].
        tool_mass: sensor + spindle + pad [kg], all below the F/T sensor (it reads their
            weight).
        tip_radius: radius of the contact sphere at the tip [m].
        tip_mass: the sprung tip's share of ``tool_mass`` [kg]; refused if the tip rings on
            its spring at ``sqrt(k / tip_mass) * timestep > 0.5`` (MuJoCo's joint springs are
            explicit).

    F/T sensor (used when no sensor object is given to the plant):
        sensor_noise_force: white noise std per force axis [N].
        sensor_noise_torque: white noise std per torque axis [N m].
        sensor_bias: constant bias (6,) or one number for all axes [N, N m].
        sensor_delay_ticks: transport delay [ticks].
        sensor_cutoff_hz: first-order low-pass cut-off [Hz], ``None`` for none.
        seed: seed of the sensor noise.
    """

    dt: float = 1e-3
    timestep: float | None = None
    substeps: int | None = None
    inertia: str = "urdf"
    armature: tuple[float, ...] = DEFAULT_ARMATURE
    servo_tau: float = 0.0
    servo_delay_ticks: int = 0
    torque_limits: bool = False
    contact_stiffness: Any = 6000.0
    contact_damping: float = 0.0
    friction: float = 0.0
    tool_offset: float = DEFAULT_TOOL_OFFSET
    tool_mass: float = DEFAULT_TOOL_MASS
    tip_radius: float = 0.002
    tip_mass: float = 0.05
    sensor_noise_force: float = 0.0
    sensor_noise_torque: float = 0.0
    sensor_bias: Any = 0.0
    sensor_delay_ticks: int = 0
    sensor_cutoff_hz: float | None = None
    seed: int | None = None
    tau: float = field(init=False, repr=False)  # the servo time constant in use [s]

    def __post_init__(self) -> None:
        put = object.__setattr__
        dt = positive("dt", self.dt, "s")
        timestep, substeps = self.timestep, self.substeps
        if timestep is None and substeps is None:
            substeps = max(1, math.ceil(dt / MAX_PHYSICS_STEP - 1e-9))
        if timestep is None:
            substeps = count("substeps", substeps)
            timestep = dt / substeps
        timestep = positive("timestep", timestep, "s")
        if substeps is None:
            substeps = max(1, round(dt / timestep))
        substeps = count("substeps", substeps)
        if abs(timestep * substeps - dt) > ABSOLUTE_DT_TOLERANCE:
            raise InvalidParameter(
                "timestep",
                timestep,
                f"timestep * substeps = dt = {dt:g} s within 1e-9 s",
                f"{timestep:g} s x {substeps} = {timestep * substeps:g} s",
            )
        put(self, "dt", dt)
        put(self, "timestep", timestep)
        put(self, "substeps", substeps)
        one_of("inertia", self.inertia, INERTIA_KINDS)
        armature = finite_array("armature", self.armature, (len(ARM_JOINTS),))
        if np.any(armature < 0.0):
            raise InvalidParameter("armature", self.armature, ">= 0 [kg m^2] per joint")
        put(self, "armature", tuple(armature.tolist()))
        tau = non_negative("servo_tau", self.servo_tau, "s")
        put(self, "tau", tau if tau > 0.0 else max(STIFF_TAU_STEPS * timestep, STIFF_TAU))
        for name in ("servo_delay_ticks", "sensor_delay_ticks"):
            put(self, name, count(name, getattr(self, name), 0))
        if not callable(self.contact_stiffness):
            positive("contact_stiffness", self.contact_stiffness, "N/m")
        non_negative("contact_damping", self.contact_damping, "N s/m")
        non_negative("friction", self.friction)
        positive("tip_radius", self.tip_radius, "m")
        if self.tip_radius >= self.tool_offset:
            raise InvalidParameter("tip_radius", self.tip_radius, "< tool_offset [m]")
        positive("tip_mass", self.tip_mass, "kg")
        if self.tip_mass > self.tool_mass:
            raise InvalidParameter("tip_mass", self.tip_mass, f"<= tool_mass = {self.tool_mass}")


class MujocoPlant:
    """The FR5 in MuJoCo with the polishing tool, its sprung tip pressing on a static part.

    Args:
        surface: the actual part surface (world frame), any :class:`~fr5_admittance.world.
            Surface`: planes become a box, anything else a height field.
        region: the part-frame rectangle ``(x_min, x_max, y_min, y_max)`` [m] to build it over;
            ``None``: a height map's own grid, else 0.3 m x 0.3 m about the part origin.
        settings: :class:`MujocoSettings` (defaults: 1 ms control and physics).
        sensor: an F/T sensor model with ``measure(wrench, R_world_sensor)`` and
            ``reset(wrench)`` (e.g. :class:`~fr5_admittance.sim.sensor.ForceTorqueSensor`,
            sampled at ``settings.dt``); ``None``: one from the ``sensor_*`` settings.
        urdf: the arm's URDF; ``None``: the FR5's (:func:`~fr5_admittance.robot.fr5_urdf_path`).

    Attributes:
        dt: control period [s].
        truth: :class:`~fr5_admittance.plants.plant.Truth` at the last observation.
        model, data: MuJoCo's model and data (for inspection; the plant owns them).
        kp, kv: the servo gains per joint set at the last reset [N m/rad, N m s/rad].
        metadata: what a run's log should record about this plant (dict).
    """

    def __init__(
        self,
        surface: Surface,
        region: object = None,
        settings: MujocoSettings | None = None,
        sensor: object = None,
        urdf: str | Path | None = None,
    ) -> None:
        if not isinstance(surface, Surface):
            raise InvalidParameter("surface", surface, "a fr5_admittance.world.Surface")
        self.settings = settings = settings or MujocoSettings()
        self.surface = surface
        self.dt = settings.dt
        self.tool = PolishingTool(settings.tool_offset, settings.tool_mass)
        self._stiffness = as_stiffness(settings.contact_stiffness)
        self._varying = callable(settings.contact_stiffness)
        k0 = float(self._stiffness(0.0, np.array(surface.p_world_part)))
        omega_h = math.sqrt(k0 / settings.tip_mass) * settings.timestep
        if omega_h > SPRING_STEP_LIMIT:
            raise UnstableSettings(
                f"the sprung tip ({settings.tip_mass:g} kg on {k0:g} N/m) rings at "
                f"omega * timestep = {omega_h:.2f} > {SPRING_STEP_LIMIT}: raise tip_mass to "
                f">= {k0 * (settings.timestep / SPRING_STEP_LIMIT) ** 2:.3g} kg or shorten "
                "the timestep"
            )
        damping_h = settings.contact_damping * settings.timestep / settings.tip_mass
        if damping_h > DAMPER_STEP_LIMIT:
            raise UnstableSettings(
                f"the sprung tip ({settings.tip_mass:g} kg, {settings.contact_damping:g} N s/m) "
                f"has damping * timestep / mass = {damping_h:.2f} > {DAMPER_STEP_LIMIT:g} "
                "(measured: 2 is stable, 4 oscillates): raise tip_mass to >= "
                f"{settings.contact_damping * settings.timestep / DAMPER_STEP_LIMIT:.3g} kg or "
                "shorten the timestep"
            )
        self.model, self.index = build_model(
            str(urdf or fr5_urdf_path()),
            timestep=settings.timestep,
            inertia=settings.inertia,
            armature=settings.armature,
            torque_limits=settings.torque_limits,
            tool=self.tool,
            tip_radius=settings.tip_radius,
            surface=surface,
            region=region,
            tip_mass=settings.tip_mass,
            stiffness=k0,
            damping=settings.contact_damping,
        )
        self.data = mujoco.MjData(self.model)
        #: the contact's own compliance [m/N] (:func:`~.model.contact_compliance`)
        self._compliance = contact_compliance(self.model, self.index, settings.timestep)
        if k0 * self._compliance > MAX_CONTACT_SHARE:
            raise UnstableSettings(
                f"a contact stiffness of {k0:g} N/m is more than {MAX_CONTACT_SHARE:g} of what "
                f"the tip-part contact itself is ({1.0 / self._compliance:.3g} N/m): raise "
                "tip_mass or lower contact_stiffness"
            )
        if sensor is None:
            sensor = ForceTorqueSensor(
                settings.dt,
                settings.sensor_noise_force,
                settings.sensor_noise_torque,
                settings.sensor_bias,
                settings.sensor_delay_ticks,
                settings.sensor_cutoff_hz,
                seed=settings.seed,
            )
        elif not (hasattr(sensor, "measure") and hasattr(sensor, "reset")):
            raise InvalidParameter("sensor", sensor, "an F/T sensor model (measure, reset)")
        sensor_dt = getattr(sensor, "dt", settings.dt)
        if abs(sensor_dt - settings.dt) > ABSOLUTE_DT_TOLERANCE:
            raise InvalidParameter("sensor.dt", sensor_dt, f"the control period {settings.dt} s")
        self.sensor = sensor
        self.truth = NO_TRUTH
        self.kp = self.kv = np.zeros(len(ARM_JOINTS))
        self._k = k0  # the sprung tip's spring [N/m] now
        self._k0 = k0
        self._eye = np.eye(3)
        self._force6 = np.zeros(6)
        self._friction = (0.0, 0.0, 0.0)  # applied over the period [N], world
        self._v_tip = (0.0, 0.0, 0.0)  # tip velocity over the last period [m/s]
        self._tick = 0
        self._line: list[np.ndarray] = []
        self._head = 0
        self._bind()
        self.metadata = {
            "plant": "mujoco",
            "mujoco_version": mujoco.__version__,
            "dt_s": settings.dt,
            "timestep_s": settings.timestep,
            "substeps": settings.substeps,
            "inertia": settings.inertia,
            "servo_tau_s": settings.tau,
            "armature_kg_m2": list(settings.armature),
            "contact_stiffness_N_per_m": k0,
            "tool_mass_kg": self.tool.mass,
            "tool_offset_m": self.tool.offset,
        }

    def _bind(self) -> None:
        """Cache views into MuJoCo's arrays (they live as long as model and data)."""
        m, d, ix = self.model, self.data, self.index
        self._qpos, self._qvel, self._ctrl = d.qpos, d.qvel, d.ctrl
        self._qacc, self._qvel_before = d.qacc, np.zeros(m.nv)
        self._inv_h = 1.0 / self.settings.timestep
        self._sensordata = d.sensordata
        self._tip_pos = d.site_xpos[ix.tip_site]
        self._sensor_R = d.site_xmat[ix.sensor_site]
        self._sensor_p = d.site_xpos[ix.sensor_site]
        tool_body = int(m.site_bodyid[ix.sensor_site])
        self._cfrc_int_tool = d.cfrc_int[tool_body]
        self._tree_com = d.subtree_com[int(m.body_rootid[tool_body])]
        self._tip_R = d.site_xmat[ix.tip_site]
        self._xfrc_tip = d.xfrc_applied[ix.tip_body]
        # the tip body's external force: contacts + the applied friction (rnePostConstraint,
        # run for the force sensors), world frame, the last 3 of MuJoCo's [torque, force]
        self._tip_force = d.cfrc_ext[ix.tip_body][3:]
        self._inv_dt = 1.0 / self.dt
        self._half_step = 0.5 * self.settings.timestep
        self._friction_mu = self.settings.friction
        self._jnt_stiffness = m.jnt_stiffness
        self._dof_damping = m.dof_damping
        self._tip_joint = ix.tip_joint
        self._tip_dof = int(m.jnt_dofadr[ix.tip_joint])
        self._gain, self._bias = m.actuator_gainprm, m.actuator_biasprm
        self._arm, self._arm_dof = ix.arm_qpos, ix.arm_dof
        if np.array_equal(ix.arm_qpos, np.arange(len(ARM_JOINTS))):
            self._arm = slice(0, len(ARM_JOINTS))  # a slice copies faster than an index array
        if np.array_equal(ix.arm_dof, np.arange(len(ARM_JOINTS))):
            self._arm_dof = slice(0, len(ARM_JOINTS))
        self._wrench_slice = slice(ix.force_adr, ix.force_adr + 3)
        self._torque_slice = slice(ix.torque_adr, ix.torque_adr + 3)
        if ix.torque_adr != ix.force_adr + 3:
            raise ModelError("the force and torque sensors are not next to each other")
        self._ft = d.sensordata[ix.force_adr : ix.force_adr + 6]
        self._patch = ix.patch_mocap
        self._tip_centre = d.xpos[ix.tip_body]
        if ix.patch_mocap is not None:
            self._patch_pos = d.mocap_pos[ix.patch_mocap]
            self._patch_quat = d.mocap_quat[ix.patch_mocap]

    # ---- the plant protocol --------------------------------------------------------------

    def reset(self, q0: np.ndarray) -> Observation:
        """Put the arm at rest at ``q0`` [rad] (time 0); return the first observation.

        The servo gains are set for ``q0`` (see the module doc). If the tip starts inside
        the part, the part starts deflected by the penetration (at rest, pressed).
        """
        self._check_model()
        q0 = finite_array("q0", q0, (len(ARM_JOINTS),))
        m, d, ix = self.model, self.data, self.index
        mujoco.mj_resetData(m, d)
        self._qpos[ix.arm_qpos] = q0
        self._ctrl[:] = q0
        self._tick = 0
        mujoco.mj_kinematics(m, d)
        self._set_stiffness(0.0, np.array(self._tip_pos))
        self._set_gains()
        mujoco.mj_kinematics(m, d)
        self._qpos[ix.tip_qpos] = self._rest_deflection()
        if self._patch is not None:
            mujoco.mj_kinematics(m, d)
            self._place_patch()
        mujoco.mj_forward(m, d)
        self._line = [q0.copy() for _ in range(self.settings.servo_delay_ticks + 1)]
        self._head = 0
        self._friction = (0.0, 0.0, 0.0)
        self._v_tip = (0.0, 0.0, 0.0)
        raw = self._raw_wrench()
        self.sensor.reset(raw)
        self.truth = self._truth(self._tip_force.tolist())
        reading = np.asarray(self.sensor.measure(raw, self._eye))
        return Observation(0.0, q0.copy(), reading, np.zeros(len(ARM_JOINTS)))

    def step(self, q_cmd: np.ndarray) -> Observation:
        """Command joints ``q_cmd`` [rad] for one period; return the observation after it."""
        m, d = self.model, self.data
        line = self._line
        if len(line) == 1:
            self._ctrl[:] = q_cmd  # MuJoCo's own copy
        else:
            line[self._head] = np.array(q_cmd, dtype=float)  # a copy: the caller may reuse it
            self._head = (self._head + 1) % len(line)
            self._ctrl[:] = line[self._head]  # the command sent servo_delay_ticks ago
        self._set_stiffness(self._tick * self.dt, self._tip_pos)
        if self._friction_mu > 0.0:
            self._apply_friction()
        ax, ay, az = self._tip_pos.tolist()
        substeps = self.settings.substeps
        patched = self._patch is not None
        if substeps == 1:
            if patched:
                self._place_patch()
            self._physics_step()
            f0, f1, f2, t0, t1, t2 = self._ft.tolist()
            force = self._tip_force.tolist()
        else:  # the means over the period of what MuJoCo applied in each physics step
            ft, tip_force = np.zeros(6), np.zeros(3)
            for _ in range(substeps):
                if patched:
                    self._place_patch()
                self._physics_step()
                ft += self._ft
                tip_force += self._tip_force
            f0, f1, f2, t0, t1, t2 = (ft / substeps).tolist()
            force = (tip_force / substeps).tolist()
        mujoco.mj_kinematics(m, d)  # the tip and sensor poses at the end of the period
        bx, by, bz = self._tip_pos.tolist()
        inv_dt = self._inv_dt
        self._v_tip = ((bx - ax) * inv_dt, (by - ay) * inv_dt, (bz - az) * inv_dt)
        self._tick += 1
        t = self._tick * self.dt
        if d.time < t - self._half_step:
            # MuJoCo resets the data (time 0) when accelerations blow up
            raise UnstableSettings(
                f"MuJoCo's simulation diverged before t = {t:.4f} s (bad accelerations; it "
                "reset itself): lengthen servo_tau or shorten the timestep"
            )
        self.truth = self._truth(force)
        # MuJoCo's site sensors: what the flange exerts on the tool; ours: the opposite
        reading = self.sensor.measure((-f0, -f1, -f2, -t0, -t1, -t2), self._eye)
        dq = self._qvel[self._arm_dof].copy()
        return Observation(t, self._qpos[self._arm].copy(), np.asarray(reading), dq)

    def _physics_step(self) -> None:
        """One ``mj_step``, its F/T sensors re-evaluated with the accelerations it applied.

        MuJoCo evaluates the force and torque sensors in ``mj_forward``, with the explicit
        accelerations ``M^-1 f``; the implicit integrator then moves the joints with those of
        ``(M + h D)^-1 f``, ``D`` the servo's damping. With the damping-dominated joint loop
        here (``h kv / I`` up to ~5) the two differ several-fold, and the sensors read tool
        inertia the motion does not have (measured: 6.7x the actual joint acceleration, 221 N
        against 38 N of ``m a`` at a 50 Hz wrist oscillation in the air). So the sensors are
        evaluated again at the step's start state with the acceleration the step applied,
        ``(v' - v) / h``: the reading then is the contact, the weight and the inertia of the
        motion that happened. The two sensors are written from ``cfrc_int`` as MuJoCo's
        ``mj_sensorAcc`` does (a test holds them equal; the call itself costs most of a
        physics step).
        """
        m, d = self.model, self.data
        before = self._qvel_before
        before[:] = self._qvel
        mujoco.mj_step(m, d)
        qacc = self._qacc
        np.subtract(self._qvel, before, out=qacc)
        qacc *= self._inv_h
        mujoco.mj_rnePostConstraint(m, d)
        self._ft[:] = self.flange_wrench()

    def flange_wrench(self) -> tuple[float, ...]:
        """The force and torque sensors' values from ``cfrc_int`` (MuJoCo's convention).

        What the flange exerts on the tool, in the ``ft_sensor`` site's frame, the torque
        about the site: ``cfrc_int`` of the site's body (world axes, about its tree's centre
        of mass ``c``) carried to the site ``p`` (``t - (p - c) x f``) and rotated.
        """
        t0, t1, t2, f0, f1, f2 = self._cfrc_int_tool.tolist()
        px, py, pz = self._sensor_p.tolist()
        cx, cy, cz = self._tree_com.tolist()
        rx, ry, rz = px - cx, py - cy, pz - cz
        t0, t1, t2 = t0 - (ry * f2 - rz * f1), t1 - (rz * f0 - rx * f2), t2 - (rx * f1 - ry * f0)
        xx, xy, xz, yx, yy, yz, zx, zy, zz = self._sensor_R.tolist()
        return (
            xx * f0 + yx * f1 + zx * f2,
            xy * f0 + yy * f1 + zy * f2,
            xz * f0 + yz * f1 + zz * f2,
            xx * t0 + yx * t1 + zx * t2,
            xy * t0 + yy * t1 + zy * t2,
            xz * t0 + yz * t1 + zz * t2,
        )

    def close(self) -> None:
        """Drop the MuJoCo model and data (the plant cannot be stepped after this)."""
        self.model = self.data = None  # type: ignore[assignment]
        for name in ("_qpos", "_qvel", "_ctrl", "_sensordata", "_tip_pos", "_sensor_R"):
            setattr(self, name, None)

    # ---- what else the plant tells ---------------------------------------------------------

    @property
    def q(self) -> np.ndarray:
        """The joints now [rad] (a copy)."""
        return self._qpos[self._arm].copy()

    @property
    def t(self) -> float:
        """Time since the last reset [s]."""
        return self._tick * self.dt

    @property
    def payload(self) -> tuple[float, np.ndarray]:
        """The tool below the F/T sensor: ``(mass [kg], centre of mass (3,) [m])``.

        The centre of mass is in the ``ft_sensor`` frame: what payload identification should
        find from :meth:`static_readings`.
        """
        inertia = self.tool.inertia()
        return float(inertia.mass), np.array(inertia.lever)

    def joint_inertia(self, q: np.ndarray) -> np.ndarray:
        """Diagonal of the joint-space inertia at ``q`` [kg m^2] (links, tool, armature)."""
        self._check_model()
        q = finite_array("q", q, (len(ARM_JOINTS),))
        data = mujoco.MjData(self.model)
        data.qpos[self.index.arm_qpos] = q
        mujoco.mj_forward(self.model, data)
        return _mass_diagonal(self.model, data, self.index.arm_dof)

    def static_readings(self, q_list: object, with_sensor: bool = False) -> list[np.ndarray]:
        """Raw F/T readings (6,) [N, N m] with the arm at rest at each pose, tool in the air.

        Each pose is solved statically (at rest, servo at its command, gravity compensated:
        zero acceleration), so the reading is the tool's weight seen in the sensor frame:
        ``F = R_world_sensor^T m g``, ``M = c x F`` (``c``: :attr:`payload`'s centre of mass).
        The plant's own state is not touched.

        Args:
            q_list: the poses, each (6,) [rad].
            with_sensor: pass each reading once through a copy of the plant's sensor model
                (its bias and noise; delay and filter settled), as a real sensor would give.

        Raises:
            InvalidParameter: if the tool touches the part at a pose.
        """
        self._check_model()
        m, ix = self.model, self.index
        data = mujoco.MjData(m)
        sensor = copy.deepcopy(self.sensor) if with_sensor else None
        readings = []
        for i, q in enumerate(q_list):
            q = finite_array(f"q_list[{i}]", q, (len(ARM_JOINTS),))
            mujoco.mj_resetData(m, data)
            data.qpos[ix.arm_qpos] = q
            data.ctrl[:] = q
            mujoco.mj_forward(m, data)
            if data.ncon:
                raise InvalidParameter(
                    f"q_list[{i}]", q.tolist(), "a pose with the tool in the air", "it touches"
                )
            reading = -np.concatenate(
                (data.sensordata[self._wrench_slice], data.sensordata[self._torque_slice])
            )
            if sensor is not None:
                sensor.reset(reading)
                reading = np.asarray(sensor.measure(reading, self._eye))
            readings.append(reading)
        return readings

    # ---- internals -------------------------------------------------------------------------

    def _check_model(self) -> None:
        if self.model is None:
            raise InvalidParameter("plant", "closed", "an open plant", "close() was called")

    def _place_patch(self) -> None:
        """Lay a curved part's contact patch tangent to it under the tip sphere's centre."""
        position, quaternion = patch_pose(self.surface, self._tip_centre.tolist())
        self._patch_pos[:] = position
        self._patch_quat[:] = quaternion

    def _set_gains(self) -> None:
        """kp, kv per joint from the joint-space inertia at the current joints."""
        m, d, ix = self.model, self.data, self.index
        mujoco.mj_forward(m, d)
        inertia = _mass_diagonal(m, d, ix.arm_dof)
        self.kp, self.kv = lag_gains(inertia, self.settings.tau, self.settings.timestep)
        self._gain[: len(ARM_JOINTS), 0] = self.kp
        self._bias[: len(ARM_JOINTS), 1] = -self.kp
        self._bias[: len(ARM_JOINTS), 2] = -self.kv

    def _set_stiffness(self, t: float, p_tip: np.ndarray) -> None:
        """Set the tip's spring for the coming period: ``k_s(t, p_tip) cos^2(theta)``.

        ``theta`` is the angle between the tool axis and the real surface's normal nearest
        the tip; ``k_s = k / (1 - k c)`` is the stiffness ``k`` asked for with the contact's
        own compliance ``c`` (:func:`~.model.contact_compliance`) taken off: spring and
        contact in series are then ``k`` stiff along that normal (see the module doc). The
        damper is scaled by the same cos^2.
        """
        k = float(self._stiffness(t, p_tip)) if self._varying else self._k0
        k /= 1.0 - min(k * self._compliance, MAX_CONTACT_SHARE)
        x, y, z = p_tip.tolist()
        _, nx, ny, nz = self.surface.distance_normal_xyz(x, y, z)
        R = self._tip_R
        cos = nx * R[2] + ny * R[5] + nz * R[8]
        share = cos * cos if cos * cos > MIN_COS_SQUARED else 1.0
        spring = k * share
        if spring == self._k:
            return
        self._k = spring
        self._jnt_stiffness[self._tip_joint] = spring
        self._dof_damping[self._tip_dof] = self.settings.contact_damping * share

    def _rest_deflection(self) -> float:
        """The tip slide [m] that puts the tip on the surface if the tool starts in it."""
        d, nx, ny, nz = self.surface.distance_normal_xyz(*self._tip_pos.tolist())
        R = self._tip_R
        cos = abs(nx * R[2] + ny * R[5] + nz * R[8])
        if d >= 0.0 or cos < 1e-3:
            return 0.0
        return max(d / cos, -TIP_TRAVEL)

    def _raw_wrench(self) -> np.ndarray:
        """The site sensors in our convention: the wrench ON the tool (see the module doc)."""
        out = self._force6
        out[:3] = self._sensordata[self._wrench_slice]
        out[3:] = self._sensordata[self._torque_slice]
        return -out

    def summed_contact_force(self) -> tuple[float, float, float]:
        """The force on the tip [N], world: ``mj_contactForce`` summed + the friction applied.

        Of MuJoCo's last forward pass (the last physics step). The truth takes the same force
        from the tip body's ``cfrc_ext`` (faster); a test holds the two equal.
        """
        m, d = self.model, self.data
        total = np.array(self._friction, dtype=float)
        buffer = np.zeros(6)
        tip = self.index.tip_geom
        for i in range(d.ncon):
            contact = d.contact[i]
            mujoco.mj_contactForce(m, d, i, buffer)
            # the force geom1 exerts on geom2, in the contact frame (normal from geom1 to 2)
            force = contact.frame.reshape(3, 3).T @ buffer[:3]
            total += -force if contact.geom1 == tip else force
        fx, fy, fz = total.tolist()
        return fx, fy, fz

    def _apply_friction(self) -> None:
        """Coulomb friction on the tip for the coming period: the kinematic contact's law.

        ``-mu Fn v_t / sqrt(|v_t|^2 + v_s^2)`` (``v_s`` = 1 mm/s, as
        :class:`~fr5_admittance.world.SpringContact`) with the normal force and the tip's
        tangential velocity of the last period, applied at the contact point (the sphere's
        lowest point along the normal). MuJoCo's own soft friction made the stiff contact
        chatter when sliding (measured: contact lost in 10 % of the steps at mu = 0.2).
        """
        fn = self.truth.force_normal
        if not fn > 0.0:
            self._friction = (0.0, 0.0, 0.0)
            self._xfrc_tip[:] = 0.0
            return
        x, y, z = self._tip_pos.tolist()
        _, nx, ny, nz = self.surface.distance_normal_xyz(x, y, z)
        vx, vy, vz = self._v_tip
        vn = vx * nx + vy * ny + vz * nz
        tx, ty, tz = vx - vn * nx, vy - vn * ny, vz - vn * nz
        scale = -self.settings.friction * fn / math.sqrt(tx * tx + ty * ty + tz * tz + SLIP_SQ)
        fx, fy, fz = scale * tx, scale * ty, scale * tz
        self._friction = (fx, fy, fz)
        r = -self.settings.tip_radius  # lever from the sphere's centre to the contact point
        rx, ry, rz = r * nx, r * ny, r * nz
        self._xfrc_tip[:] = (fx, fy, fz, ry * fz - rz * fy, rz * fx - rx * fz, rx * fy - ry * fx)

    def _truth(self, force: tuple[float, float, float]) -> Truth:
        x, y, z = self._tip_pos.tolist()
        fx, fy, fz = force
        _, nx, ny, nz = self.surface.distance_normal_xyz(x, y, z)
        normal = fx * nx + fy * ny + fz * nz
        _, _, zx, _, _, zy, _, _, zz = self._tip_R.tolist()
        along_tool = -float(fx * zx + fy * zy + fz * zz)
        # the spring acts along the tool z: along a normal at angle theta it is k / cos^2, in
        # series with the contact's own compliance
        cos = nx * zx + ny * zy + nz * zz
        in_contact = normal > 0.0 and cos * cos > 1e-6
        k = 1.0 / (cos * cos / self._k + self._compliance) if in_contact else 0.0
        return Truth((fx, fy, fz), max(0.0, normal), along_tool, k, (x, y, z))


def _mass_diagonal(model: Any, data: Any, dofs: np.ndarray) -> np.ndarray:
    """Diagonal entries of the joint-space inertia at ``dofs`` (``mj_mulM`` on unit vectors)."""
    unit, column = np.zeros(model.nv), np.zeros(model.nv)
    diagonal = []
    for dof in dofs:
        unit[:] = 0.0
        unit[dof] = 1.0
        mujoco.mj_mulM(model, data, column, unit)
        diagonal.append(column[dof])
    return np.array(diagonal)
