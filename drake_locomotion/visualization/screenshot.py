"""A screenshot of a self-contained Meshcat replay (`replay.html`) in headless Chromium,
for the tests and the benchmarks that check or show what a replay renders.

No --virtual-time-budget: the replay's animation autoplays, and under a virtual-time
budget Chromium renders every animation frame with SwiftShader at 1280 x 800 before it
takes the screenshot (measured here at 10-45 s for a 0.1-0.5 s budget, > 120 s for 8 s).
Without it the screenshot is taken once the page has loaded, which is after Meshcat has
applied the scene (13 of 13 renders showed the robot, 3.5-5.5 s each)."""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--window-size=1280,800",
)
# Width and height of the screenshot [px].
SCREENSHOT_SIZE = (1280, 800)


def chromium_path() -> str | None:
    """The `chromium` executable on PATH, or None (Debian: apt-get install chromium)."""
    return shutil.which("chromium")


def replay_screenshot(html: Path, png: Path, timeout: float = 600.0) -> str:
    """Renders `html` in headless Chromium (a fresh profile) into `png`, written whole
    (a temporary file renamed) or not at all. Returns Chromium's stderr, to say why when
    no screenshot was written. Raises FileNotFoundError without Chromium."""
    chromium = chromium_path()
    if chromium is None:
        raise FileNotFoundError("chromium not installed: apt-get install chromium")
    with tempfile.TemporaryDirectory() as tmp:
        shot = Path(tmp) / "shot.png"
        done = subprocess.run(
            [
                chromium,
                *CHROMIUM_FLAGS,
                f"--user-data-dir={tmp}/profile",
                f"--screenshot={shot}",
                Path(html).resolve().as_uri(),
            ],
            capture_output=True,
            text=True,
            timeout=timeout,
        )
        if shot.is_file():
            png = Path(png)
            png.parent.mkdir(parents=True, exist_ok=True)
            os.replace(shutil.copy(shot, png.with_suffix(".tmp")), png)
    return done.stderr
