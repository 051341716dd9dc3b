"""Rendering an exported HTML page in headless Chromium and saving a PNG screenshot."""

import os
import shutil
import subprocess
import tempfile

from satrise_drake.assembly.limits import LIMITS
from satrise_drake.outputs.files import atomic_file, check_output_file

CHROMIUM_CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "chrome")

# Root needs --no-sandbox; this machine's closed network needs the rest (no background
# fetches). WebGL without a GPU comes from SwiftShader.
CHROMIUM_FLAGS = (
    "--headless=new", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic",
    "--hide-scrollbars", "--mute-audio",
)


def find_chromium() -> str | None:
    """The Chromium executable (``$CHROMIUM`` first), or None."""
    explicit = os.environ.get("CHROMIUM")
    if explicit:
        return explicit if shutil.which(explicit) else None
    for name in CHROMIUM_CANDIDATES:
        path = shutil.which(name)
        if path:
            return path
    return None


# Chromium's time for a page: this much, and this much per megabyte of it (an exported
# page embeds its meshes and its recording: a published arm's 10 s run is tens of MB, which
# Chromium parses before it draws).
TIMEOUT_BASE_S = 60.0
TIMEOUT_PER_MB_S = 3.0


def default_timeout(html_path: str) -> float:
    """How long Chromium may take on ``html_path`` by default, by its size [s]."""
    size_mb = os.path.getsize(html_path) / 1e6 if os.path.isfile(html_path) else 0.0
    return TIMEOUT_BASE_S + TIMEOUT_PER_MB_S * size_mb


def screenshot_html(html_path: str, png_path: str, *, at_s: float = 1.0,
                    size: tuple[int, int] = (1000, 700),
                    timeout_s: float | None = None) -> str:
    """Opens ``html_path`` in headless Chromium and saves a screenshot to ``png_path``.

    The animation plays in Chromium's virtual time, so the picture shows it ``at_s``
    seconds in (roughly: the page needs a few frames to load). ``timeout_s``: how long
    Chromium may take (default ``default_timeout``, by the page's size).

    Raises:
        ValueError: no Chromium, no such page, or Chromium failed (with its first line).
    """
    if not os.path.isfile(html_path):
        raise ValueError(f"no such HTML file: {html_path!r}")
    timeout_s = default_timeout(html_path) if timeout_s is None else timeout_s
    if not 0 <= at_s <= LIMITS.screenshot_s:
        raise ValueError(f"the screenshot's time must be within 0 to {LIMITS.screenshot_s:g} s "
                         f"of animation; got {at_s:g}")
    out = check_output_file(png_path, "PNG file")
    chromium = find_chromium()
    if chromium is None:
        raise ValueError("headless screenshot needs Chromium: apt-get install chromium "
                         "(or set CHROMIUM to the executable)")
    with tempfile.TemporaryDirectory(prefix="satrise-chromium-") as profile:
        tmp_png = os.path.join(profile, "shot.png")
        command = [chromium, *CHROMIUM_FLAGS, f"--user-data-dir={profile}",
                   f"--window-size={size[0]},{size[1]}",
                   f"--virtual-time-budget={round(1000 * at_s)}",
                   f"--screenshot={tmp_png}", "file://" + os.path.abspath(html_path)]
        try:
            result = subprocess.run(command, capture_output=True, text=True, timeout=timeout_s,
                                    stdin=subprocess.DEVNULL, check=False)
        except subprocess.TimeoutExpired:
            raise ValueError(f"Chromium did not finish within {timeout_s:g} s") from None
        if result.returncode != 0 or not os.path.isfile(tmp_png):
            lines = (result.stderr or result.stdout or "no output").strip().splitlines()
            raise ValueError(f"Chromium failed (exit {result.returncode}): {lines[-1] if lines else ''}")
        with atomic_file(out) as tmp, open(tmp_png, "rb") as source, open(tmp, "wb") as target:
            shutil.copyfileobj(source, target)
    return out
