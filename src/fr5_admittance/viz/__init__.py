"""3-D view on meshcat: the arm, the workpiece, paths, force arrow; live or as an HTML replay."""

from .colormap import diverging_colors
from .html import ColorLegend, export_scene_html
from .live import DEFAULT_LIVE_PERIOD, LiveView
from .replay import REPLAY_KEYS, replay
from .scene import DEFAULT_ARROW_SCALE, PolishScene, frame_samples, set_camera

__all__ = [
    "DEFAULT_ARROW_SCALE",
    "DEFAULT_LIVE_PERIOD",
    "REPLAY_KEYS",
    "ColorLegend",
    "LiveView",
    "PolishScene",
    "diverging_colors",
    "export_scene_html",
    "frame_samples",
    "replay",
    "set_camera",
]
