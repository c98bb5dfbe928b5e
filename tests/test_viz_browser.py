"""The exported HTML replay renders in a real browser (headless Chromium, software WebGL).

The page is compared with the same kind of page holding an empty scene (same camera, same
background): enough pixels must change, and among them enough must have the workpiece's
colour and the arm's (the FR5's near-white links), so a blank or half-loaded page fails.
"""

from __future__ import annotations

import os

import meshcat
import numpy as np
import pytest

from _browser import CHROMIUM_MISSING, find_chromium, screenshot
from fr5_admittance.robot import load_fr5
from fr5_admittance.robot.fr5 import fr5_tool_down_configuration
from fr5_admittance.viz import LiveView, PolishScene, export_scene_html, set_camera

pytestmark = pytest.mark.browser

SIZE = (800, 600)  # screenshot [px]
WORKPIECE_RGB = (0.62, 0.45, 0.82)  # lavender, unlike the arm, the tool and the background
ARM_RGB = (0.92, 0.92, 0.94)  # the FR5 URDF's link colour
CHROMA_TOLERANCE = 0.03  # distance in normalised (r, g, b) / (r + g + b)
MIN_CHANGED = 0.05  # fraction of the image that differs from the empty scene
MIN_WORKPIECE = 0.02  # fraction of the image in the workpiece's colour
MIN_ARM = 0.01  # fraction of the image in the arm's colour
DIFF_LEVEL = 30  # per-channel difference [0-255] that counts as changed


@pytest.fixture(scope="module")
def chromium():
    path = find_chromium()
    if path is None:
        if os.environ.get("CI"):
            pytest.fail(CHROMIUM_MISSING)
        pytest.skip(CHROMIUM_MISSING)
    return path


def _chroma(rgb: np.ndarray) -> np.ndarray:
    rgb = np.asarray(rgb, dtype=float)
    return rgb / np.maximum(rgb.sum(axis=-1, keepdims=True), 1e-9)


def _pixels(png) -> np.ndarray:
    from PIL import Image

    with Image.open(png) as image:
        return np.asarray(image.convert("RGB"), dtype=float)


def test_exported_replay_shows_arm_and_workpiece(chromium, tmp_path):
    robot = load_fr5()
    vis = meshcat.Visualizer()
    try:
        scene = PolishScene(robot, vis)
        gx, gy = np.meshgrid(np.linspace(0.25, 0.65, 9), np.linspace(-0.2, 0.2, 9))
        vertices = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, 0.25)])
        faces = np.array(
            [
                tri
                for i in range(8)
                for j in range(8)
                for tri in (
                    [i * 9 + j, i * 9 + j + 1, i * 9 + j + 10],
                    [i * 9 + j, i * 9 + j + 10, i * 9 + j + 9],
                )
            ]
        )
        scene.add_workpiece(vertices, faces, color=WORKPIECE_RGB)
        t = np.linspace(0.0, 1.0, 31)
        tip = np.column_stack([0.4 + 0.1 * t, np.zeros_like(t), np.full_like(t, 0.25)])
        q = np.array([fr5_tool_down_configuration(p + [0.0, 0.0, 0.18]) for p in tip])
        scene.add_planned_path(tip)
        scene.add_executed_path(tip, np.sin(6 * t), clim=1.0)
        force = np.tile([0.0, 0.0, 10.0], (len(t), 1))
        scene.animate(t, q, force, np.sin(6 * t), play=False)
        full_html = scene.export_html(tmp_path / "scene.html")

        vis.delete()  # same server, empty scene, same camera
        set_camera(vis, *scene.camera)
        empty_html = export_scene_html(vis, tmp_path / "empty.html")
    finally:
        vis.window.server_proc.kill()
        vis.window.server_proc.wait()

    full = _pixels(screenshot(full_html, tmp_path / "scene.png", SIZE))
    empty = _pixels(screenshot(empty_html, tmp_path / "empty.png", SIZE))
    assert full.shape == empty.shape == (SIZE[1], SIZE[0], 3)

    changed = np.abs(full - empty).max(axis=-1) > DIFF_LEVEL
    chroma = _chroma(full)
    workpiece = changed & (
        np.linalg.norm(chroma - _chroma(WORKPIECE_RGB), axis=-1) < CHROMA_TOLERANCE
    )
    arm = (
        changed
        & (np.linalg.norm(chroma - _chroma(ARM_RGB), axis=-1) < CHROMA_TOLERANCE)
        & (full.mean(axis=-1) > 150)  # lit white links, not the dark tool housing
    )
    n = changed.size
    report = (
        f"changed {changed.sum() / n:.3f}, workpiece {workpiece.sum() / n:.3f}, "
        f"arm {arm.sum() / n:.3f} (screenshots in {tmp_path})"
    )
    assert changed.sum() / n > MIN_CHANGED, report
    assert workpiece.sum() / n > MIN_WORKPIECE, report
    assert arm.sum() / n > MIN_ARM, report


def test_live_view_draws_the_arm_in_the_servers_page(chromium, tmp_path):
    robot = load_fr5()
    with PolishScene(robot) as scene:  # starts and, on exit, stops a local meshcat server
        live = LiveView(scene)
        for k in range(100):  # 0.8 s of an 8 ms loop: 24 frames at 30 Hz
            q = robot.home.copy()
            q[0] += 0.5 * k * 0.008
            live.update(k * 0.008, q, np.array([0.0, 0.0, 10.0]), 0.0)
        assert live.frames_sent == 24
        shot = _pixels(screenshot(scene.vis.url(), tmp_path / "live.png", SIZE))
    chroma = _chroma(shot)
    arm = (np.linalg.norm(chroma - _chroma(ARM_RGB), axis=-1) < CHROMA_TOLERANCE) & (
        shot.mean(axis=-1) > 150
    )
    assert arm.mean() > MIN_ARM, f"arm {arm.mean():.3f} (screenshot in {tmp_path})"
