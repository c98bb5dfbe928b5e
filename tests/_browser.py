"""Headless Chromium for tests: find it, and screenshot a local HTML file with no network."""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

CHROMIUM_MISSING = "chromium not installed (CI installs it: apt-get install chromium)"

# Software WebGL (SwiftShader) and no background traffic: this machine has no network, and
# the page must render from the file alone.
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--enable-webgl",
    "--ignore-gpu-blocklist",
    "--hide-scrollbars",
    # Any request that leaves the machine fails at once (loopback bypasses the proxy):
    # an exported page that renders used nothing but itself.
    "--proxy-server=http://127.0.0.1:9",
]


def find_chromium() -> str | None:
    """Return the path of a Chromium binary, or None."""
    for candidate in (
        "/usr/bin/chromium",
        shutil.which("chromium"),
        shutil.which("chromium-browser"),
    ):
        if candidate and Path(candidate).is_file() and os.access(candidate, os.X_OK):
            return candidate
    return None


def screenshot(
    page: Path | str,
    out: Path,
    size: tuple[int, int] = (800, 600),
    budget_ms: int = 4000,
    timeout_s: float = 120.0,
) -> Path:
    """Render ``page`` (a local file, or a loopback URL) headless and write a PNG screenshot."""
    chromium = find_chromium()
    if chromium is None:
        raise FileNotFoundError(CHROMIUM_MISSING)
    with tempfile.TemporaryDirectory(prefix="chromium-profile-") as profile:
        args = [
            chromium,
            *CHROMIUM_FLAGS,
            f"--user-data-dir={profile}",
            f"--window-size={size[0]},{size[1]}",
            f"--virtual-time-budget={budget_ms}",
            f"--screenshot={out}",
            page if isinstance(page, str) else Path(page).resolve().as_uri(),
        ]
        result = subprocess.run(args, capture_output=True, timeout=timeout_s, check=False)
    if not out.is_file():
        raise RuntimeError(
            f"chromium wrote no screenshot (exit {result.returncode}): "
            + result.stderr.decode(errors="replace")[-2000:]
        )
    return out
