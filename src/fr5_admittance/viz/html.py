"""One self-contained HTML file from a meshcat scene: viewer JS inlined, commands in order.

meshcat's server answers ``get_scene`` with an HTML page that inlines ``main.min.js`` and
replays the scene as ``fetch("data:...")`` promises, the animation first (the tree's root is
walked first). Promises give no order guarantee, and an animation bound before its objects
exist animates placeholders. So the commands are decoded here and replayed synchronously,
objects first and animations last. The page needs no network: everything is inline.
"""

from __future__ import annotations

import base64
import json
import re
from dataclasses import dataclass
from pathlib import Path

import meshcat
import umsgpack

from .colormap import DIVERGING_STOPS, hex_color

__all__ = ["ColorLegend", "export_scene_html", "scene_commands"]

_COMMAND_RE = re.compile(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]*)"\)')
_VIEWER_RE = re.compile(
    r"(<script>\s*var viewer = new MeshCat\.Viewer\([^;]*\);)(.*?)(</script>)", re.S
)


@dataclass(frozen=True)
class ColorLegend:
    """A colour bar drawn over the 3-D view.

    Attributes:
        title: the quantity and unit, e.g. ``"force error [N]"``.
        low: the value at the map's low end.
        high: the value at the map's high end.
    """

    title: str
    low: float
    high: float

    def html(self) -> str:
        """Return the legend as an absolutely positioned ``<div>``."""
        stops = ", ".join(hex_color(c) for c in DIVERGING_STOPS)
        return (
            '<div id="fr5-legend" style="position:absolute;left:12px;bottom:12px;'
            "padding:6px 8px;background:rgba(255,255,255,0.85);border-radius:4px;"
            'font:12px sans-serif;color:#222;z-index:10">'
            f"<div>{_escape(self.title)}</div>"
            f'<div style="width:180px;height:12px;margin:4px 0;'
            f'background:linear-gradient(to right, {stops})"></div>'
            '<div style="display:flex;justify-content:space-between;width:180px">'
            f"<span>{self.low:+.3g}</span><span>0</span><span>{self.high:+.3g}</span></div>"
            "</div>"
        )


def scene_commands(html: str) -> list[bytes]:
    """Return the msgpack-encoded meshcat commands embedded in a meshcat static HTML page."""
    return [base64.b64decode(b64) for b64 in _COMMAND_RE.findall(html)]


def export_scene_html(
    visualizer: meshcat.Visualizer,
    path: str | Path,
    title: str = "fr5-admittance",
    legend: ColorLegend | None = None,
) -> Path:
    """Write the visualizer's current scene to one HTML file that opens offline.

    Args:
        visualizer: a visualizer connected to a meshcat server (which holds the scene).
        path: the output file; parent folders are created.
        title: the page title.
        legend: an optional colour bar drawn over the view.

    Returns:
        The path written.
    """
    page = visualizer.static_html()
    match = _VIEWER_RE.search(page)
    if match is None:
        raise RuntimeError("meshcat's static HTML has an unexpected layout (no viewer script)")
    commands = scene_commands(match.group(2))
    is_animation = [umsgpack.unpackb(c).get("type") == "set_animation" for c in commands]
    ordered = [c for c, a in zip(commands, is_animation, strict=True) if not a]
    ordered += [c for c, a in zip(commands, is_animation, strict=True) if a]
    payload = json.dumps([base64.b64encode(c).decode("ascii") for c in ordered])
    replay = (
        f"\nvar fr5Commands = {payload};\n"
        "for (var i = 0; i < fr5Commands.length; i++) {\n"
        "  var raw = atob(fr5Commands[i]);\n"
        "  var bytes = new Uint8Array(raw.length);\n"
        "  for (var j = 0; j < raw.length; j++) { bytes[j] = raw.charCodeAt(j); }\n"
        "  viewer.handle_command_bytearray(bytes);\n"
        "}\n"
    )
    page = page[: match.start(2)] + replay + page[match.end(2) :]
    page = page.replace("<title>MeshCat</title>", f"<title>{_escape(title)}</title>", 1)
    if legend is not None:
        page = page.replace("</body>", legend.html() + "\n</body>", 1)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(page, encoding="utf-8")
    return out


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
