"""Building the MuJoCo model of the MuJoCo plant (see :mod:`.mujoco`): URDF import + MjSpec edits.

The arm is our own ``robots/fr5_urdf/fr5.urdf`` read by MuJoCo's URDF importer; everything else
is added with ``mujoco.MjSpec`` edits, never a second hand-written robot description:

- joint armature and one ``position`` actuator per joint (gains set later, per reset: see
  :func:`servo_gains`), gravity compensation (``gravcomp = 1``) on every moving body;
- the tool: a body welded at the flange with the inertia of :class:`~fr5_admittance.robot.tool.
  PolishingTool` (sensor disk + spindle + pad), sites ``ft_sensor`` (at the flange, the sensor
  frame) and ``tool_tip``, ``force``/``torque`` sensors at ``ft_sensor``; below it the sprung
  tip (see :func:`_add_tool`): the contact compliance in N/m;
- the workpiece: a static box for flat parts, a contact patch the plant keeps tangent to
  the surface under the tip for curved ones (see :func:`add_workpiece`);
- one explicit contact pair, tip sphere against the part, frictionless (the plant applies the
  friction): no other geometry collides.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
import pinocchio as pin

from ...errors import InvalidParameter, ModelError
from ...robot.tool import PolishingTool
from ...world import InclinedPlane, Plane, Surface
from ...world.height_map import HeightMap

__all__ = [
    "ARM_BODIES",
    "ARM_JOINTS",
    "DEFAULT_ARMATURE",
    "FAST_POLE_RATIO",
    "FLANGE_OFFSET",
    "MANUAL_MASSES",
    "ModelIndex",
    "build_model",
    "contact_compliance",
    "contact_timeconst",
    "patch_pose",
    "lag_gains",
    "t63_ratio",
]

ARM_BODIES = (
    "shoulder_link",
    "upperarm_link",
    "forearm_link",
    "wrist1_link",
    "wrist2_link",
    "wrist3_link",
)
ARM_JOINTS = ("j1", "j2", "j3", "j4", "j5", "j6")
#: The vendor manual's link masses [kg] (fr5-facts / plants notes; the URDF's: 31.9 kg total).
MANUAL_MASSES = dict(zip(ARM_BODIES, (4.64, 10.08, 2.71, 1.56, 1.56, 0.36), strict=True))
#: wrist3 -> flange along the j6 axis [m] (the URDF's fixed ``flange_joint``, fused by MuJoCo).
FLANGE_OFFSET = 0.100
#: Joint armature [kg m^2], j1..j6: the gearboxes' reflected rotor inertia. No data sheet gives
#: it; stand-ins of the usual size for a cobot's harmonic drives (rotor ~4e-5 kg m^2 on the
#: 150 N m joints, ~1e-5 on the 28 N m wrist joints, gear ratio ~100: J N^2 = 0.4 and 0.1).
DEFAULT_ARMATURE = (0.4, 0.4, 0.4, 0.1, 0.1, 0.1)
#: The joint loop's second (fast) pole sits this many times faster than the slow one.
FAST_POLE_RATIO = 10.0
#: The tip-part contact: stiff, so the tip's spring is most of the contact compliance; what
#: the contact itself yields (:func:`contact_compliance`) the plant takes off the spring. Its
#: impedance is flat (the same at any penetration: a linear compliance) and its time constant
#: 5 ms: at 2 ms (MuJoCo's shortest, two 1 ms steps) and an impedance of 0.99..0.999 the
#: contact held 20 N with 4..16 um of penetration, and the 50 g tip, shaken by the tool's
#: jitter at the control rate (the wrist at +-0.3 mrad per tick, tool tilted 11 degrees to the
#: normal: a massless spring's force moves +-0.08 N), let go for one physics step and came
#: back at twice the force (measured: 0 and 43.9 N; on ``freeform-misregistered``, TD+AAC,
#: 162 such steps, true peak 45.3 N).
CONTACT_TIMECONST = 0.005  # [s], raised to 2 physics steps if the timestep is longer
CONTACT_IMPEDANCE = 0.99  # [-] MuJoCo's solimp d, flat
CONTACT_SOLIMP = (CONTACT_IMPEDANCE, CONTACT_IMPEDANCE, 0.0005, 0.5, 2.0)
PART_THICKNESS = 0.04  # [m] the box under the surface
PATCH_HALF_SIZE = 0.02  # [m] half the side of the contact patch of curved parts
TIP_TRAVEL = 0.05  # [m] how far the sprung tip can be pushed into the tool
MIN_HEIGHT_RANGE = 1e-9  # [m] a height field flatter than this is built as a box


def t63_ratio(r: float) -> float:
    """63 % rise time of ``1 / ((tau_s s + 1)(tau_s s / r + 1))`` in units of ``tau_s``."""
    tf = 1.0 / r
    target = 1.0 - math.exp(-1.0)
    lo, hi = 0.0, 2.0 + 2.0 * tf
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        y = 1.0 - (math.exp(-mid) - tf * math.exp(-mid / tf)) / (1.0 - tf)
        lo, hi = (mid, hi) if y < target else (lo, mid)
    return 0.5 * (lo + hi)


def lag_gains(
    inertia: np.ndarray, tau: float, timestep: float, ratio: float = FAST_POLE_RATIO
) -> tuple[np.ndarray, np.ndarray]:
    """Position-servo gains ``(kp [N m/rad], kv [N m s/rad])`` per joint for a lag ``tau``.

    Each joint is taken alone with its inertia ``I`` (the joint-space mass matrix's diagonal,
    armature included): ``I q'' = kp (q_cmd - q) - kv q'``, poles placed real at ``1/tau_s``
    and ``ratio/tau_s``: ``kp = I / (tau_s tau_f)``, ``kv = I (1/tau_s + 1/tau_f)`` with
    ``tau_f = tau_s / ratio``. ``tau_s`` is chosen so that the step response reaches 63 % at
    ``tau_d = h / (1 - exp(-h / tau))`` (``h`` the physics timestep): the semi-implicit step
    of MuJoCo then reproduces the exactly discretised lag ``q += (1 - exp(-h/tau)) e``. With
    ``kv`` large the joint is damping-dominated, ``kv / kp ~ tau``: the first-order lag.
    """
    tau_d = timestep / (1.0 - math.exp(-timestep / tau))
    tau_s = tau_d / t63_ratio(ratio)
    tau_f = tau_s / ratio
    inertia = np.asarray(inertia, dtype=float)
    return inertia / (tau_s * tau_f), inertia * (1.0 / tau_s + 1.0 / tau_f)


@dataclass(frozen=True)
class ModelIndex:
    """Where things are in the compiled model.

    Attributes:
        arm_qpos: qpos addresses of j1..j6.
        arm_dof: dof addresses of j1..j6.
        tip_joint: the sprung tip's slide joint (along the tool z; 0 at rest, < 0 pressed).
        tip_qpos: its qpos address.
        tip_body: the sprung tip's body.
        tip_geom: the tip's collision sphere.
        part_geom: the part's geometry.
        sensor_site: the ``ft_sensor`` site.
        tip_site: the ``tool_tip`` site (on the rigid tool: the undeflected tip).
        patch_mocap: the mocap index of a curved part's contact patch (``None``: a static
            box).
        force_adr: sensordata address of the force sensor (3 values).
        torque_adr: sensordata address of the torque sensor (3 values).
    """

    arm_qpos: np.ndarray
    arm_dof: np.ndarray
    tip_joint: int
    tip_qpos: int
    tip_body: int
    tip_geom: int
    part_geom: int
    sensor_site: int
    tip_site: int
    patch_mocap: int | None
    force_adr: int
    torque_adr: int


def _body(spec: mujoco.MjSpec, name: str):
    finder = getattr(spec, "body", None) or spec.find_body  # MuJoCo >= 3.3 / 3.2
    body = finder(name)
    if body is None:
        raise ModelError(f"the FR5 URDF has no link {name!r} after MuJoCo's import")
    return body


def _joint(spec: mujoco.MjSpec, name: str):
    finder = getattr(spec, "joint", None)  # MuJoCo >= 3.3; 3.2 has no find_joint
    joint = finder(name) if finder else next((j for j in spec.joints if j.name == name), None)
    if joint is None:
        raise ModelError(f"the FR5 URDF has no joint {name!r} after MuJoCo's import")
    return joint


def _set_scalar(element, field: str, value: float) -> None:
    """Set a joint's scalar property (an array of 3 in MuJoCo 4: value, then 0, 0)."""
    current = getattr(element, field)
    if np.ndim(current) == 0:
        setattr(element, field, float(value))
    else:
        array = np.zeros(np.shape(current))
        array[0] = value
        setattr(element, field, array)


def _quat(R: np.ndarray) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(R, dtype=float).ravel())
    return quat


def _scale_link_masses(spec: mujoco.MjSpec) -> None:
    """The manual's masses; each inertia tensor scaled by the mass ratio (see the plant doc)."""
    for name, mass in MANUAL_MASSES.items():
        body = _body(spec, name)
        ratio = mass / body.mass
        body.mass = mass
        body.fullinertia = np.asarray(body.fullinertia, dtype=float) * ratio
        body.inertia = np.asarray(body.inertia, dtype=float) * ratio


def _is_body(inertia: pin.Inertia) -> bool:
    """Whether ``inertia`` is a body's: positive mass, principal moments that MuJoCo takes."""
    if abs(inertia.mass) <= 1e-9:
        return True  # nothing left: the tip is the whole tool (a tiny body stands in)
    if inertia.mass < 0.0:
        return False
    moments = np.linalg.eigvalsh(np.array(inertia.inertia))
    a, b, c = sorted(moments)
    return a > 0.0 and a + b >= c


def _add_tool(
    spec: mujoco.MjSpec,
    tool: PolishingTool,
    tip_radius: float,
    tip_mass: float,
    stiffness: float,
    damping: float,
    timestep: float,
) -> None:
    """The tool below the flange: a rigid body and, below it, the sprung tip.

    The rigid body carries the sensor site, the ``tool_tip`` site and the sensors; the tip
    (``tip_mass`` of the pad, a sphere of ``tip_radius`` whose lowest point is the tool tip at
    rest) rides on a slide joint along the tool z with stiffness ``stiffness`` [N/m] and
    damping ``damping`` [N s/m], held at rest by a stop (joint range ``[-TIP_TRAVEL, 0]``), so
    it rests at the tip in the air and is pushed in by a contact. Both bodies together have
    the inertia of ``tool``, and ``gravcomp = 1`` (the controller knows its payload).
    """
    inertia = tool.inertia()
    z_tip = tool.offset - tip_radius

    def rest_without(mass: float) -> pin.Inertia:
        tip = pin.Inertia(mass, np.array([0.0, 0.0, z_tip]), np.eye(3) * 0.4 * mass * tip_radius**2)
        return inertia - tip

    if not _is_body(rest_without(tip_mass)):
        low, high = 0.0, tip_mass  # bisect for the largest tip the rest can give up
        for _ in range(40):
            mid = (low + high) / 2
            if _is_body(rest_without(mid)):
                low = mid
            else:
                high = mid
        raise InvalidParameter(
            "tip_mass",
            tip_mass,
            f"< {low:.3g} [kg]",
            f"the tip is part of the {tool.mass:g} kg tool (robot.tool_mass) at its far end: "
            "a heavier one leaves the rest of the tool no physical inertia",
        )
    rigid_inertia = rest_without(tip_mass)
    body = _body(spec, ARM_BODIES[-1]).add_body()
    body.name = "tool"
    body.pos = [0.0, 0.0, FLANGE_OFFSET]
    body.gravcomp = 1.0
    body.explicitinertial = True
    body.mass = max(rigid_inertia.mass, 1e-9)
    body.ipos = np.array(rigid_inertia.lever)
    tensor = np.array(rigid_inertia.inertia)  # about the centre of mass, flange axes
    if rigid_inertia.mass <= 1e-9:
        tensor = np.eye(3) * 1e-12
    body.fullinertia = [tensor[i, j] for i, j in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))]
    for part in tool.parts():
        geom = body.add_geom()
        geom.name = f"tool_{part.name}"
        geom.type = mujoco.mjtGeom.mjGEOM_CYLINDER
        geom.size = [part.radius, 0.5 * part.length, 0.0]
        geom.pos = [0.0, 0.0, part.z_center]
        geom.rgba = list(part.rgba)
        geom.contype = geom.conaffinity = 0
        geom.group = 1
    sensor_site = body.add_site()
    sensor_site.name = "ft_sensor"
    tip_site = body.add_site()
    tip_site.name = "tool_tip"
    tip_site.pos = [0.0, 0.0, tool.offset]
    for name, kind in (
        ("ft_force", mujoco.mjtSensor.mjSENS_FORCE),
        ("ft_torque", mujoco.mjtSensor.mjSENS_TORQUE),
    ):
        sensor = spec.add_sensor()
        sensor.name = name
        sensor.type = kind
        sensor.objtype = mujoco.mjtObj.mjOBJ_SITE
        sensor.objname = "ft_sensor"
    tip = body.add_body()
    tip.name = "tip"
    tip.pos = [0.0, 0.0, z_tip]
    tip.gravcomp = 1.0
    tip.explicitinertial = True
    tip.mass = tip_mass
    tip.ipos = [0.0, 0.0, 0.0]  # the sphere's centre (set: MuJoCo's default is not 0 here)
    tip.iquat = [1.0, 0.0, 0.0, 0.0]
    tip.inertia = [0.4 * tip_mass * tip_radius**2] * 3
    joint = tip.add_joint()
    joint.name = "tip_slide"
    joint.type = mujoco.mjtJoint.mjJNT_SLIDE
    joint.axis = [0.0, 0.0, 1.0]
    joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
    joint.range = [-TIP_TRAVEL, 0.0]
    joint.solref_limit = [max(CONTACT_TIMECONST, 2.0 * timestep), 1.0]
    _set_scalar(joint, "stiffness", stiffness)
    _set_scalar(joint, "damping", damping)
    sphere = tip.add_geom()
    sphere.name = "tool_tip_sphere"
    sphere.type = mujoco.mjtGeom.mjGEOM_SPHERE
    sphere.size = [tip_radius, 0.0, 0.0]
    sphere.contype = sphere.conaffinity = 0


def _plane_frame(surface: Surface) -> tuple[np.ndarray, np.ndarray]:
    """A frame on a flat surface: z its outward normal, x the part x projected onto it."""
    n = np.array(surface.normal_world(surface.p_world_part))
    x = surface.R_world_part[:, 0] - (surface.R_world_part[:, 0] @ n) * n
    x /= np.linalg.norm(x)
    return np.column_stack((x, np.cross(n, x), n)), np.array(surface.p_world_part)


def _region_of(surface: Surface, region: object) -> tuple[float, float, float, float]:
    if region is None:
        if isinstance(surface, HeightMap):
            return (surface._x0, surface._x1, surface._y0, surface._y1)
        return (-0.15, 0.15, -0.15, 0.15)
    values = np.asarray(region, dtype=float)
    if values.shape != (4,) or not np.all(np.isfinite(values)):
        raise InvalidParameter("region", region, "(x_min, x_max, y_min, y_max) [m], part frame")
    x0, x1, y0, y1 = values.tolist()
    if not (x1 > x0 and y1 > y0):
        raise InvalidParameter("region", region, "x_min < x_max and y_min < y_max [m]")
    return x0, x1, y0, y1


def add_workpiece(
    spec: mujoco.MjSpec,
    surface: Surface,
    region: tuple[float, float, float, float],
) -> bool:
    """Add the part to the world; return whether it is a moving contact patch.

    Flat parts (:class:`Plane`, :class:`InclinedPlane`): a static box whose top face is the
    surface over ``region``. Curved parts (cylinders, the paper's slope and sine under the
    path, height maps): a **contact patch**, a box on a mocap body that the plant lays, before
    every physics step, tangent to the real surface at the point nearest the tip sphere's
    centre (:func:`patch_pose`). The tip then meets the surface with its exact height and
    normal, to second order over the sphere's footprint, and MuJoCo's smooth sphere-box
    contact. Not a height field: measured on the paper's sine at 0.1 m/s, a height field
    dropped the contact for single physics steps at its cell seams (21 of 20,000 steps with a
    2 mm tip on 2 mm cells, more on finer cells) and gave contact normals off the surface's
    (the true force's axial part twice the spring's swing); not a mesh: MuJoCo collides
    meshes as their convex hulls, so troughs and waves would fill in.
    """
    x0, x1, y0, y1 = region
    flat = isinstance(surface, (Plane, InclinedPlane))
    if not flat:
        R, p = np.array(surface.R_world_part), np.array(surface.p_world_part)
        gx, gy = np.meshgrid(np.linspace(x0, x1, 5), np.linspace(y0, y1, 5))
        heights = np.asarray(surface.height(gx, gy), dtype=float)
        flat_height = float(heights.max() - heights.min()) < MIN_HEIGHT_RANGE
    geom_parent = spec.worldbody
    if not flat and not flat_height:
        patch = spec.worldbody.add_body()
        patch.name = "part_patch"
        patch.mocap = True
        geom_parent = patch
    geom = geom_parent.add_geom()
    geom.name = "part_geom"
    geom.contype = geom.conaffinity = 0
    geom.rgba = [0.55, 0.6, 0.65, 1.0]
    geom.type = mujoco.mjtGeom.mjGEOM_BOX
    if flat:
        R, p = _plane_frame(surface)
        corners = surface.point_world(np.array([x0, x1, x0, x1]), np.array([y0, y0, y1, y1]))
        uv = (corners - p) @ R[:, :2]
        (u0, v0), (u1, v1) = uv.min(axis=0), uv.max(axis=0)
        geom.size = [0.5 * (u1 - u0), 0.5 * (v1 - v0), 0.5 * PART_THICKNESS]
        local = np.array([0.5 * (u0 + u1), 0.5 * (v0 + v1), -0.5 * PART_THICKNESS])
    elif flat_height:
        geom.size = [0.5 * (x1 - x0), 0.5 * (y1 - y0), 0.5 * PART_THICKNESS]
        low = float(heights.min())
        local = np.array([0.5 * (x0 + x1), 0.5 * (y0 + y1), low - 0.5 * PART_THICKNESS])
    else:  # the patch: its frame is its top face's centre (placed by the plant)
        geom.size = [PATCH_HALF_SIZE, PATCH_HALF_SIZE, 0.5 * PART_THICKNESS]
        geom.pos = [0.0, 0.0, -0.5 * PART_THICKNESS]
        return True
    geom.pos = (p + R @ local).tolist()
    geom.quat = _quat(R).tolist()
    return False


def patch_pose(surface: Surface, centre: tuple[float, float, float]) -> tuple[tuple, tuple]:
    """The contact patch's pose for the tip sphere at ``centre``: ``(position, quaternion)``.

    Its top face's centre at the surface point nearest ``centre``, its z along the outward
    normal there (the shortest rotation from world z; MuJoCo's ``w, x, y, z`` order).
    """
    x, y, z = centre
    d, nx, ny, nz = surface.distance_normal_xyz(x, y, z)
    w = 1.0 + nz
    if w < 1e-9:  # the normal points straight down: half a turn about x
        return (x - d * nx, y - d * ny, z - d * nz), (0.0, 1.0, 0.0, 0.0)
    scale = 1.0 / math.sqrt(w * w + ny * ny + nx * nx)
    return (x - d * nx, y - d * ny, z - d * nz), (w * scale, -ny * scale, nx * scale, 0.0)


def contact_timeconst(timestep: float) -> float:
    """The tip-part contact's time constant [s] (MuJoCo's ``solref``) at ``timestep`` [s]."""
    return max(CONTACT_TIMECONST, 2.0 * timestep)


def contact_compliance(model: mujoco.MjModel, index: ModelIndex, timestep: float) -> float:
    """The compliance [m/N] of the tip-part contact itself, along its normal.

    MuJoCo's soft contact (``solref = (tc, 1)``, a flat impedance ``d``) settles where its
    reference acceleration ``-k d r`` (``k = 1 / (d tc)^2``) balances the regulariser
    ``R = (1 - d) / d * A0`` times the force (``A0``: the tip body's ``invweight0``, MuJoCo's
    constant approximation of the contact's inverse mass; the patch is a mocap body, 0):
    ``r = (1 - d) A0 tc^2 f``. The plant sets the tip's spring so that spring and contact in
    series are the stiffness asked for.
    """
    tc, d = contact_timeconst(timestep), CONTACT_IMPEDANCE
    return (1.0 - d) * float(model.body_invweight0[index.tip_body, 0]) * tc * tc


def build_model(
    urdf: str,
    *,
    timestep: float,
    inertia: str,
    armature: tuple[float, ...],
    torque_limits: bool,
    tool: PolishingTool,
    tip_radius: float,
    surface: Surface,
    region: object,
    tip_mass: float,
    stiffness: float,
    damping: float,
) -> tuple[mujoco.MjModel, ModelIndex]:
    """Compile the plant's model (see the module doc); return it and where things are."""
    spec = mujoco.MjSpec.from_file(str(urdf))
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    if inertia == "manual":
        _scale_link_masses(spec)
    for geom in spec.geoms:  # the arm's own shapes are drawn, never collide
        geom.contype = geom.conaffinity = 0
    for name in ARM_BODIES:
        _body(spec, name).gravcomp = 1.0
    for name, value in zip(ARM_JOINTS, armature, strict=True):
        joint = _joint(spec, name)
        joint.armature = float(value)
        if not torque_limits:
            joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
        actuator = spec.add_actuator()
        actuator.name = f"servo_{name}"
        actuator.target = name
        actuator.trntype = mujoco.mjtTrn.mjTRN_JOINT
        actuator.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        actuator.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        gain = np.zeros(np.shape(actuator.gainprm))
        gain[0] = 1.0  # placeholders: the plant sets kp, kv per reset (lag_gains)
        bias = np.zeros(np.shape(actuator.biasprm))
        bias[1], bias[2] = -1.0, -0.1
        actuator.gainprm, actuator.biasprm = gain, bias
        actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
    _add_tool(spec, tool, tip_radius, tip_mass, stiffness, damping, timestep)
    patched = add_workpiece(spec, surface, _region_of(surface, region))
    pair = spec.add_pair()
    pair.name = "tool_part"
    pair.geomname1 = "tool_tip_sphere"
    pair.geomname2 = "part_geom"
    pair.condim = 1  # frictionless: the plant applies Coulomb friction itself (see there)
    solref = np.zeros(np.shape(pair.solref))
    solref[:2] = (contact_timeconst(timestep), 1.0)
    pair.solref = solref
    pair.solimp = np.array(CONTACT_SOLIMP)
    try:
        model = spec.compile()
    except ValueError as error:  # MuJoCo's compiler errors
        raise ModelError(f"MuJoCo could not compile the plant model: {error}") from None
    joint_ids = [model.joint(name).id for name in ARM_JOINTS]
    tip_joint = model.joint("tip_slide").id
    index = ModelIndex(
        arm_qpos=np.array([model.jnt_qposadr[j] for j in joint_ids], dtype=int),
        arm_dof=np.array([model.jnt_dofadr[j] for j in joint_ids], dtype=int),
        tip_joint=tip_joint,
        tip_qpos=int(model.jnt_qposadr[tip_joint]),
        tip_body=model.body("tip").id,
        tip_geom=model.geom("tool_tip_sphere").id,
        part_geom=model.geom("part_geom").id,
        sensor_site=model.site("ft_sensor").id,
        tip_site=model.site("tool_tip").id,
        patch_mocap=int(model.body_mocapid[model.body("part_patch").id]) if patched else None,
        force_adr=int(model.sensor_adr[model.sensor("ft_force").id]),
        torque_adr=int(model.sensor_adr[model.sensor("ft_torque").id]),
    )
    return model, index
