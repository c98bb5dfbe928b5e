"""A meshcat scene for polishing: the arm, the workpiece, paths, the force arrow, a tool triad.

:class:`PolishScene` takes arrays, not simulator objects: joint configurations [rad], points in
the world frame [m], forces in the world frame [N]. The arm is drawn by Pinocchio's
``MeshcatVisualizer`` (node ``robot/visuals/<geometry name>``); animation frames write the
same nodes, so a replay and a live view look the same.
"""

from __future__ import annotations

import math
from pathlib import Path

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
from meshcat.animation import Animation
from pinocchio.visualize import MeshcatVisualizer

from .._checks import finite_array, positive
from ..errors import InvalidParameter
from ..robot.model import RobotModel
from .arrow import ArrowGeometry
from .colormap import diverging_colors, rgb_int
from .html import ColorLegend, export_scene_html
from .tube import tube_mesh

__all__ = [
    "DEFAULT_ARROW_SCALE",
    "DEFAULT_CAMERA_DIRECTION",
    "DEFAULT_FORCE_ERROR_CLIM",
    "PolishScene",
    "frame_samples",
    "set_camera",
    "triad_on_top",
]

#: Force arrow length per newton [m/N]: 10 mm per N, so a 10 N setpoint draws 0.1 m.
DEFAULT_ARROW_SCALE = 0.01
#: Force error at the ends of the arrow's colour map before an executed path sets the legend [N].
DEFAULT_FORCE_ERROR_CLIM = 2.0
#: Direction from the scene's centre to the default camera (world frame, unnormalised).
DEFAULT_CAMERA_DIRECTION = (1.0, -1.3, 0.8)
#: Vertical field of view of meshcat's default camera [deg] (meshcat viewer source).
MESHCAT_CAMERA_FOV_DEG = 75.0
#: Camera distance over the distance at which the scene's bounding sphere just fits.
CAMERA_MARGIN = 1.25
#: Bounds padding around the arm's geometry origins, which sit inside the links [m].
ARM_PADDING = 0.08

WORKPIECE_COLOR = (0.62, 0.45, 0.82)  # lavender: apart from the arm's whites, blues, tool amber
PLANNED_PATH_COLOR = (0.10, 0.65, 0.20)
TRIAD_LENGTH = 0.06  # [m]
PATH_TUBE_RADIUS = 0.0015  # [m]
MAX_TUBE_POINTS = 4000  # path vertices drawn at most; a 1 kHz minute is thinned 15x

ROBOT_NODE = "robot"
WORKPIECE_PATH = "polish/workpiece"
PLANNED_PATH = "polish/planned_path"
EXECUTED_PATH = "polish/executed_path"
FORCE_PATH = "polish/force"
TOOL_FRAME_PATH = "polish/tool_frame"


def set_camera(visualizer: meshcat.Visualizer, target: np.ndarray, position: np.ndarray) -> None:
    """Point meshcat's default camera from ``position`` at ``target`` (world frame [m]).

    The orbit controls turn about ``target``: it is the origin of ``/Cameras/default``, and
    the camera sits in the child frame ``rotated``, which is y-up (three.js), hence the swap.
    """
    target = np.asarray(target, dtype=float)
    offset = np.asarray(position, dtype=float) - target
    T = np.eye(4)
    T[:3, 3] = target
    visualizer["/Cameras/default"].set_transform(T)
    local = [float(offset[0]), float(offset[2]), float(-offset[1])]
    visualizer["/Cameras/default/rotated/<object>"].set_property("position", local)


class PolishScene:
    """The 3-D view of a polishing run on meshcat.

    Args:
        robot: the arm; its visual geometry model is drawn (it must have one).
        visualizer: a meshcat visualizer; ``None`` starts a local meshcat server
            (zmq and web on 127.0.0.1), which :meth:`close` stops.
        tool_frame: the frame the force arrow and the triad sit at.
        arrow_scale: force arrow length per newton [m/N].
        arrow_anchor: ``"tail"`` draws the arrow from the tool tip along the force,
            ``"head"`` ends it at the tool tip (a pressing force then stays above the part).
        arm_color: RGBA in [0, 1] for every primitive of the arm; ``None`` keeps the model's.
    """

    def __init__(
        self,
        robot: RobotModel,
        visualizer: meshcat.Visualizer | None = None,
        tool_frame: str = "tool_tip",
        arrow_scale: float = DEFAULT_ARROW_SCALE,
        arrow_anchor: str = "tail",
        arm_color: tuple[float, float, float, float] | None = None,
    ) -> None:
        if robot.visual_model is None:
            raise InvalidParameter("robot.visual_model", None, "a pinocchio GeometryModel")
        if arrow_anchor not in ("tail", "head"):
            raise InvalidParameter("arrow_anchor", arrow_anchor, "'tail' or 'head'")
        self.robot = robot
        self.tool_frame_id = robot.frame_id(tool_frame)
        self.arrow = ArrowGeometry(positive("arrow_scale", arrow_scale, "m/N"), arrow_anchor)
        self._owns_server = visualizer is None
        self.vis = meshcat.Visualizer() if visualizer is None else visualizer
        # Our own data: drawing never disturbs the caller's kinematics cache.
        self._viz = MeshcatVisualizer(robot.model, None, robot.visual_model)
        self._viz.initViewer(viewer=self.vis)
        self._viz.loadViewerModel(rootNodeName=ROBOT_NODE, visual_color=arm_color)
        self._geometry_nodes = [
            self._viz.getViewerNodeName(g, pin.GeometryType.VISUAL)
            for g in robot.visual_model.geometryObjects
        ]
        self.vis[TOOL_FRAME_PATH].set_object(triad_on_top(TRIAD_LENGTH))
        self.arrow.load(self.vis[FORCE_PATH])
        self.legend: ColorLegend | None = None
        self.camera: tuple[np.ndarray, np.ndarray] | None = None
        self._camera_fixed = False
        self._bounds: dict[str, np.ndarray] = {}
        self.set_state(robot.home, np.zeros(3), 0.0)

    @property
    def geometry_nodes(self) -> list[str]:
        """The meshcat paths of the arm's visual geometries, in geometry-model order."""
        return list(self._geometry_nodes)

    def add_workpiece(
        self,
        vertices: np.ndarray,
        faces: np.ndarray,
        color: tuple[float, float, float] = WORKPIECE_COLOR,
    ) -> None:
        """Draw the workpiece as a shaded mesh.

        Args:
            vertices: (V, 3) vertex positions in the world frame [m].
            faces: (F, 3) vertex indices per triangle.
            color: RGB in [0, 1].
        """
        vertices = _points("vertices", vertices)
        faces = np.asarray(faces)
        if faces.ndim != 2 or faces.shape[1] != 3 or not np.issubdtype(faces.dtype, np.integer):
            raise InvalidParameter("faces", faces.shape, "an (F, 3) integer array")
        if faces.size and (faces.min() < 0 or faces.max() >= len(vertices)):
            raise InvalidParameter("faces", int(faces.max()), f"indices in [0, {len(vertices)})")
        # Pushed back in depth so that paths lying exactly on the surface draw over it.
        material = mg.MeshLambertMaterial(
            color=rgb_int(color),
            polygonOffset=True,
            polygonOffsetFactor=1.0,
            polygonOffsetUnits=1.0,
        )
        self.vis[WORKPIECE_PATH].set_object(mg.TriangularMeshGeometry(vertices, faces), material)
        self._include("workpiece", vertices)

    def add_planned_path(
        self, points: np.ndarray, color: tuple[float, float, float] = PLANNED_PATH_COLOR
    ) -> None:
        """Draw the planned tool-tip path as a line; ``points`` (N, 3) world frame [m]."""
        points = _points("points", points)
        material = mg.LineBasicMaterial(color=rgb_int(color))
        geometry = mg.PointsGeometry(points.T.astype(np.float32))
        self.vis[PLANNED_PATH].set_object(mg.Line(geometry, material))
        self._include("planned_path", points)

    def add_executed_path(
        self, points: np.ndarray, force_error: np.ndarray, clim: float | None = None
    ) -> np.ndarray:
        """Draw the executed tool-tip path as a tube coloured by force error (diverging map).

        Long logs are thinned to at most ``MAX_TUBE_POINTS`` vertices for drawing.

        Args:
            points: (N, 3) tool-tip positions in the world frame [m].
            force_error: (N,) measured minus desired force [N].
            clim: the error magnitude at the ends of the map [N]; default max |error|.

        Returns:
            The (N, 3) RGB vertex colours used.
        """
        points = _points("points", points)
        error = finite_array("force_error", force_error, (len(points),))
        clim = _default_clim(error) if clim is None else positive("clim", clim, "N")
        colors = diverging_colors(error, clim)
        step = max(1, math.ceil(len(points) / MAX_TUBE_POINTS))
        keep = np.unique(np.append(np.arange(0, len(points), step), len(points) - 1))
        tube_vertices, tube_faces, tube_colors = tube_mesh(
            points[keep], PATH_TUBE_RADIUS, colors=colors[keep]
        )
        geometry = mg.TriangularMeshGeometry(tube_vertices, tube_faces, color=tube_colors)
        self.vis[EXECUTED_PATH].set_object(geometry, mg.MeshBasicMaterial(vertexColors=True))
        self.legend = ColorLegend("force error F - F_d [N]", -clim, clim)
        self._include("executed_path", points)
        return colors

    def set_state(
        self,
        q: np.ndarray,
        force_world: np.ndarray | None = None,
        force_error: float = 0.0,
    ) -> None:
        """Show one instant: arm pose, force arrow at the tool frame, tool triad.

        Args:
            q: joint configuration [rad].
            force_world: (3,) contact force at the tool tip in the world frame [N].
            force_error: measured minus desired force [N]; colours the arrow.
        """
        q = finite_array("q", q, (self.robot.nq,))
        force = (
            np.zeros(3) if force_world is None else finite_array("force_world", force_world, (3,))
        )
        self._viz.display(q)
        T_world_tool = self._tool_pose()
        self.vis[TOOL_FRAME_PATH].set_transform(T_world_tool)
        self.arrow.show(
            self.vis[FORCE_PATH], T_world_tool[:3, 3], force, self._arrow_rgb(force_error)
        )
        # Only the first pose frames the arm: a live view must not move the camera each tick.
        self._include("arm", self._arm_points(), replace=False)

    def animate(
        self,
        t: np.ndarray,
        q: np.ndarray,
        force_world: np.ndarray,
        force_error: np.ndarray,
        fps: float = 30.0,
        play: bool = True,
    ) -> int:
        """Send a meshcat animation (time slider under "Animations") of a run.

        Samples are taken at ``fps`` frames per second of run time (the last sample at or
        before each frame time), so a 1 kHz log becomes a light replay.

        Args:
            t: (N,) sample times [s], non-decreasing.
            q: (N, nq) joint configurations [rad].
            force_world: (N, 3) contact force at the tool tip, world frame [N].
            force_error: (N,) measured minus desired force [N].
            fps: frames per second of run time.
            play: start playing when the page opens.

        Returns:
            The number of animation frames.
        """
        t = finite_array("t", t)
        n = len(t)
        if t.ndim != 1 or n == 0:
            raise InvalidParameter("t", t.shape, "a non-empty (N,) array of times [s]")
        if np.any(np.diff(t) < 0.0):
            raise InvalidParameter("t", "decreasing", "non-decreasing times [s]")
        q = finite_array("q", q, (n, self.robot.nq))
        force_world = finite_array("force_world", force_world, (n, 3))
        force_error = finite_array("force_error", force_error, (n,))
        fps = positive("fps", fps, "1/s")
        samples = frame_samples(t, fps)
        arm_points = []
        animation = Animation(default_framerate=fps)
        model, data = self._viz.model, self._viz.data
        geometry_model, geometry_data = self._viz.visual_model, self._viz.visual_data
        for frame, k in enumerate(samples):
            pin.forwardKinematics(model, data, q[k])
            pin.updateGeometryPlacements(model, data, geometry_model, geometry_data)
            with animation.at_frame(self.vis, frame) as at:
                for gid, node in enumerate(self._geometry_nodes):
                    # Position and rotation only: the static transform keeps the mesh scale.
                    at[node].set_transform(geometry_data.oMg[gid].homogeneous)
                arm_points.append(self._arm_points())
                T_world_tool = self._tool_pose()
                at[TOOL_FRAME_PATH].set_transform(T_world_tool)
                self.arrow.key(
                    at[FORCE_PATH],
                    T_world_tool[:3, 3],
                    force_world[k],
                    self._arrow_rgb(force_error[k]),
                )
        self.vis.set_animation(animation, play=play, repetitions=1)
        self._include("arm", np.vstack(arm_points), replace=True)
        self.set_state(q[0], force_world[0], float(force_error[0]))
        return len(samples)

    def set_camera(self, target: np.ndarray, position: np.ndarray) -> None:
        """Fix the camera: look from ``position`` at ``target`` (world frame [m])."""
        target = finite_array("target", target, (3,))
        position = finite_array("position", position, (3,))
        set_camera(self.vis, target, position)
        self.camera = (target, position)
        self._camera_fixed = True

    def export_html(self, path: str | Path) -> Path:
        """Write the scene (and animation, if any) to one HTML file that opens offline."""
        return export_scene_html(self.vis, path, title="fr5-admittance replay", legend=self.legend)

    def close(self) -> None:
        """Stop the meshcat server if this scene started it."""
        window = self.vis.window
        proc = getattr(window, "server_proc", None)
        if self._owns_server and proc is not None and proc.poll() is None:
            proc.kill()
            proc.wait()

    def __enter__(self) -> PolishScene:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- internals ---------------------------------------------------------------------------

    def _tool_pose(self) -> np.ndarray:
        """T_world_tool (4x4) from the viewer's own data after forward kinematics."""
        pin.updateFramePlacement(self._viz.model, self._viz.data, self.tool_frame_id)
        return self._viz.data.oMf[self.tool_frame_id].homogeneous

    def _arrow_rgb(self, force_error: float) -> np.ndarray:
        clim = self.legend.high if self.legend is not None else DEFAULT_FORCE_ERROR_CLIM
        return diverging_colors(np.array([float(force_error)]), clim)[0]

    def _arm_points(self) -> np.ndarray:
        placements = self._viz.visual_data.oMg
        points = [np.array(placements[i].translation) for i in range(len(placements))]
        points.append(np.zeros(3))
        points = np.array(points)
        return np.vstack([points - ARM_PADDING, points + ARM_PADDING])

    def _include(self, key: str, points: np.ndarray, replace: bool = True) -> None:
        if not replace and key in self._bounds:
            return
        self._bounds[key] = np.vstack([points.min(axis=0), points.max(axis=0)])
        self._frame_default_camera()

    def _frame_default_camera(self) -> None:
        if self._camera_fixed or not self._bounds:
            return
        box = np.vstack(list(self._bounds.values()))
        low, high = box.min(axis=0), box.max(axis=0)
        target = 0.5 * (low + high)
        radius = max(0.5 * float(np.linalg.norm(high - low)), 0.1)
        distance = CAMERA_MARGIN * radius / math.tan(math.radians(MESHCAT_CAMERA_FOV_DEG) / 2.0)
        direction = np.asarray(DEFAULT_CAMERA_DIRECTION, dtype=float)
        position = target + distance * direction / np.linalg.norm(direction)
        if self.camera is None or not np.allclose(self.camera[0], target):
            set_camera(self.vis, target, position)
            self.camera = (target, position)


def triad_on_top(length: float) -> mg.LineSegments:
    """An x/y/z triad (red/green/blue) of ``length`` [m] drawn over the tool that hides it."""
    triad = mg.triad(length)
    triad.material = mg.LineBasicMaterial(vertexColors=True, depthTest=False, transparent=True)
    return triad


def frame_samples(t: np.ndarray, fps: float) -> np.ndarray:
    """Return, for each frame at ``t[0] + k / fps``, the index of the last sample at or before it.

    Args:
        t: (N,) non-decreasing sample times [s].
        fps: frames per second [1/s].
    """
    duration = float(t[-1] - t[0])
    n_frames = int(math.floor(duration * fps + 1e-9)) + 1
    frame_times = t[0] + np.arange(n_frames) / fps
    return np.searchsorted(t, frame_times + 1e-12, side="right") - 1


def _points(name: str, points: np.ndarray) -> np.ndarray:
    points = finite_array(name, points)
    if points.ndim != 2 or points.shape[1] != 3 or len(points) == 0:
        raise InvalidParameter(name, points.shape, "a non-empty (N, 3) array [m]")
    return points


def _default_clim(error: np.ndarray) -> float:
    peak = float(np.max(np.abs(error))) if error.size else 0.0
    return peak if peak > 0.0 else 1.0
