"""The meshcat scene without a browser: arm nodes, animation frames, colours, HTML export."""

from __future__ import annotations

import re

import meshcat
import numpy as np
import pinocchio as pin
import pytest
import umsgpack

from fr5_admittance.errors import InvalidParameter
from fr5_admittance.robot import load_example_robot, load_fr5
from fr5_admittance.robot.fr5 import fr5_tool_down_configuration
from fr5_admittance.viz import (
    REPLAY_KEYS,
    LiveView,
    PolishScene,
    diverging_colors,
    frame_samples,
    replay,
)
from fr5_admittance.viz.arrow import ArrowGeometry
from fr5_admittance.viz.html import scene_commands
from fr5_admittance.viz.tube import tube_mesh

TOOL_LENGTH = 0.18  # [m] flange -> tip of the default tool


@pytest.fixture(scope="module")
def visualizer():
    vis = meshcat.Visualizer()  # one local server for the module (127.0.0.1)
    yield vis
    vis.window.server_proc.kill()
    vis.window.server_proc.wait()


@pytest.fixture()
def vis(visualizer):
    visualizer.delete()
    return visualizer


@pytest.fixture(scope="module")
def fr5():
    return load_fr5()


def plate(z: float = 0.25, n: int = 4):
    """A flat square plate of (n+1)^2 vertices around (0.45, 0) at height z [m]."""
    gx, gy = np.meshgrid(np.linspace(0.25, 0.65, n + 1), np.linspace(-0.2, 0.2, n + 1))
    vertices = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, z)])
    faces = []
    for i in range(n):
        for j in range(n):
            a = i * (n + 1) + j
            faces += [[a, a + 1, a + n + 2], [a, a + n + 2, a + n + 1]]
    return vertices, np.array(faces)


def fr5_run(robot, n: int = 200, duration: float = 2.0):
    """A synthetic log: the tool tip sweeping over the plate at z = 0.25 m."""
    t = np.linspace(0.0, duration, n)
    tip = np.column_stack([0.45 + 0.1 * np.sin(np.pi * t), -0.1 + 0.1 * t, np.full(n, 0.25)])
    q = np.array([fr5_tool_down_configuration(p + [0.0, 0.0, TOOL_LENGTH]) for p in tip])
    error = 2.0 * np.sin(2.0 * np.pi * t)
    force = np.column_stack([np.zeros(n), np.zeros(n), 10.0 + error])
    return {
        "t": t,
        "q": q,
        "p_tip": tip,
        "p_tip_planned": tip,
        "force_world": force,
        "force_error": error,
    }


def decoded_commands(html: str) -> list[dict]:
    return [umsgpack.unpackb(c) for c in commands_in(html)]


def commands_in(html: str) -> list[bytes]:
    import base64
    import json

    payload = re.search(r"var fr5Commands = (\[.*?\]);", html, re.S)
    assert payload is not None
    return [base64.b64decode(c) for c in json.loads(payload.group(1))]


@pytest.mark.parametrize("name", ["fr5", "ur5"])
def test_scene_builds_with_one_node_per_visual_geometry(vis, fr5, name):
    robot = fr5 if name == "fr5" else load_example_robot("ur5")
    tool = "tool_tip" if name == "fr5" else "tool0"
    scene = PolishScene(robot, vis, tool_frame=tool)
    nodes = scene.geometry_nodes
    assert len(nodes) == len(robot.visual_model.geometryObjects) > 0
    assert all(node.startswith("robot/visuals/") for node in nodes)
    scene.set_state(robot.home, np.array([0.0, 0.0, 5.0]), 0.5)
    assert scene.camera is not None


def test_frame_samples_pick_the_last_sample_at_or_before_each_frame():
    t = np.arange(2001) * 1e-3  # 2 s at 1 kHz
    samples = frame_samples(t, 30.0)
    assert len(samples) == 61  # frames at 0, 1/30, ..., 2 s
    frame_times = np.arange(61) / 30.0
    assert np.all(t[samples] <= frame_times + 1e-12)
    assert np.all(t[samples] > frame_times - 1e-3)
    # A log sparser than the frame rate holds its samples.
    sparse = frame_samples(np.array([0.0, 0.5, 1.0]), 4.0)
    assert sparse.tolist() == [0, 0, 1, 1, 2]


def test_animation_has_one_key_per_frame_at_the_geometry_placements(vis, fr5, tmp_path):
    log = fr5_run(fr5)
    scene = PolishScene(fr5, vis)
    frames = scene.animate(log["t"], log["q"], log["force_world"], log["force_error"], fps=30)
    assert frames == 61

    html = scene.export_html(tmp_path / "replay.html").read_text()
    animations = [c for c in decoded_commands(html) if c["type"] == "set_animation"]
    assert len(animations) == 1
    clips = {a["path"]: a["clip"] for a in animations[0]["animations"]}
    # Geometry index 3, frame 10: its position key is the FK placement at that sample.
    gid, frame = 3, 10
    clip = clips["/meshcat/" + scene.geometry_nodes[gid]]
    position = next(track for track in clip["tracks"] if track["name"] == ".position")
    assert len(position["keys"]) == frames
    k = frame_samples(log["t"], 30.0)[frame]
    data = fr5.model.createData()
    geometry_data = pin.GeometryData(fr5.visual_model)
    pin.forwardKinematics(fr5.model, data, log["q"][k])
    pin.updateGeometryPlacements(fr5.model, data, fr5.visual_model, geometry_data)
    expected = geometry_data.oMg[gid].translation
    np.testing.assert_allclose(position["keys"][frame]["value"], expected, atol=1e-9)
    assert position["keys"][frame]["time"] == frame
    # The force arrow and the tool triad are animated too.
    assert "/meshcat/polish/force" in clips and "/meshcat/polish/tool_frame" in clips


def test_animation_is_replayed_after_the_objects_it_moves(vis, fr5, tmp_path):
    log = fr5_run(fr5, n=20)
    scene = PolishScene(fr5, vis)
    scene.animate(log["t"], log["q"], log["force_world"], log["force_error"])
    types = [
        c["type"] for c in decoded_commands(scene.export_html(tmp_path / "a.html").read_text())
    ]
    assert types[-1] == "set_animation"
    assert types.index("set_object") < types.index("set_animation")


def test_diverging_colors_map_sign_and_saturate():
    colors = diverging_colors(np.array([-5.0, -2.0, 0.0, 2.0, 5.0]), clim=2.0)
    np.testing.assert_allclose(colors[2], [0.969, 0.969, 0.969], atol=1e-9)  # zero is white
    assert colors[1][2] > colors[1][0]  # below the setpoint: blue
    assert colors[3][0] > colors[3][2]  # above the setpoint: red
    np.testing.assert_allclose(colors[0], colors[1])  # saturated beyond clim
    np.testing.assert_allclose(colors[4], colors[3])
    ramp = diverging_colors(np.linspace(-1.0, 1.0, 41), clim=1.0)
    assert np.all(np.diff(ramp[:, 2][21:]) <= 1e-12)  # blue fades as the error grows


def test_executed_path_is_coloured_by_force_error(vis, fr5):
    scene = PolishScene(fr5, vis)
    points = np.column_stack([np.linspace(0.3, 0.6, 5), np.zeros(5), np.full(5, 0.25)])
    error = np.array([-3.0, -1.0, 0.0, 1.0, 3.0])
    colors = scene.add_executed_path(points, error, clim=3.0)
    np.testing.assert_allclose(colors, diverging_colors(error, 3.0))
    assert scene.legend is not None and (scene.legend.low, scene.legend.high) == (-3.0, 3.0)


def test_html_export_is_self_contained_and_holds_the_scene(vis, fr5, tmp_path):
    log = fr5_run(fr5, n=50)
    vertices, faces = plate()
    out = replay(log, fr5, (vertices, faces), html_out=tmp_path / "run.html", visualizer=vis)
    html = (tmp_path / "run.html").read_text()
    assert out.legend is not None and 'id="fr5-legend"' in html
    assert "MeshCat.Viewer" in html and len(html) > 500_000  # main.min.js is inlined
    assert not re.search(r"<script[^>]*\bsrc\s*=", html, re.I)  # no script loaded from anywhere
    assert not re.search(r"""(src|href)\s*=\s*["']?https?://""", html, re.I)
    assert "fetch(" not in html.split("var fr5Commands")[1]  # commands replay synchronously
    paths = {c.get("path") for c in decoded_commands(html)}
    for node in ("workpiece", "planned_path", "executed_path", "force/shaft", "tool_frame"):
        assert f"/meshcat/polish/{node}" in paths
    assert any(p.startswith("/meshcat/robot/visuals/") for p in paths if p)
    assert scene_commands(html) == []  # the server's fetch() form was replaced


def test_arrow_length_follows_force_and_anchor():
    arrow = ArrowGeometry(scale=0.01, anchor="tail")
    point = np.array([0.4, 0.0, 0.25])
    T, parts = arrow.transforms(point, np.array([0.0, 0.0, 10.0]))
    np.testing.assert_allclose(T[:3, 3], point)
    np.testing.assert_allclose(T[:3, 1], [0.0, 0.0, 1.0], atol=1e-12)  # y axis along the force
    shaft_position, shaft_scale = parts["shaft"]
    head_position, head_scale = parts["head"]
    tip_of_head = head_position[1] + 0.5 * head_scale[1] * 0.02
    assert tip_of_head == pytest.approx(0.1)  # 10 N at 10 mm/N
    assert shaft_scale[1] == pytest.approx(0.08)
    head = ArrowGeometry(scale=0.01, anchor="head")
    T, _ = head.transforms(point, np.array([0.0, 0.0, -10.0]))
    np.testing.assert_allclose(T[:3, 3], point + [0.0, 0.0, 0.1])  # ends at the point
    _, hidden = arrow.transforms(point, np.zeros(3))
    assert max(hidden["shaft"][1]) < 1e-5 and max(hidden["head"][1]) < 1e-5


class _RecordingScene:
    def __init__(self):
        self.times = []

    def set_state(self, q, force_world, force_error):
        self.times.append(q)


def test_live_view_sends_at_the_requested_rate_of_run_time():
    scene = _RecordingScene()
    live = LiveView(scene, every_s=1.0 / 30.0)
    ticks = np.arange(1000) * 1e-3  # 1 s of a 1 kHz loop
    sent = [live.update(float(t), float(t)) for t in ticks]
    assert sum(sent) == 30 and live.frames_sent == 30
    assert np.all(np.diff(scene.times) < 1.0 / 30.0 + 1e-3)
    assert live.update(0.0, 0.0)  # time went back: a new run, sent at once


def test_tube_vertices_lie_at_the_radius_around_the_path():
    points = np.column_stack([np.linspace(0.0, 0.3, 7), np.zeros(7), np.zeros(7)])
    vertices, faces, colors = tube_mesh(points, 0.002, sides=6, colors=np.ones((7, 3)))
    assert vertices.shape == (42, 3) and faces.shape == (2 * 6 * 6, 3) and colors.shape == (42, 3)
    np.testing.assert_allclose(np.hypot(vertices[:, 1], vertices[:, 2]), 0.002)
    assert faces.max() < len(vertices)


def test_bad_inputs_raise_domain_errors(vis, fr5):
    scene = PolishScene(fr5, vis)
    vertices, faces = plate()
    with pytest.raises(InvalidParameter, match="faces"):
        scene.add_workpiece(vertices, faces + len(vertices))
    with pytest.raises(InvalidParameter, match="q"):
        scene.set_state(np.zeros(5))
    with pytest.raises(InvalidParameter, match="force_error"):
        scene.add_executed_path(vertices[:3], np.zeros(4))
    with pytest.raises(InvalidParameter, match="t"):
        scene.animate(np.array([1.0, 0.0]), np.zeros((2, 6)), np.zeros((2, 3)), np.zeros(2))
    with pytest.raises(InvalidParameter, match="log_arrays"):
        replay({"t": np.zeros(2)}, fr5, (vertices, faces), visualizer=vis)
    assert set(REPLAY_KEYS) == set(fr5_run(fr5, n=3))
