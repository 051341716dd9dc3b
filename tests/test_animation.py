"""Meshcat export: the scene in the file, offline, and rendered in headless Chromium."""

import base64
import os
import re
import subprocess
import sys

import matplotlib.image
import numpy as np
import pytest

from satrise_drake.assembly import load_scenario
from satrise_drake.outputs.animation import export_run_html
from satrise_drake.outputs.browser import find_chromium, screenshot_html
from satrise_drake.runs import simulate


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    scenario = load_scenario()
    run = simulate(scenario, "pid-antiwindup", duration_s=1.5)  # saturates at the start
    path = tmp_path_factory.mktemp("html") / "arm.html"
    export = export_run_html(run, scenario.model, str(path), scenario.torque_limits_nm, fps=20)
    return export, path.read_text()


def embedded_commands(html: str) -> list[bytes]:
    """The viewer commands StaticHtml embedded (msgpack, base64 data: URIs)."""
    return [base64.b64decode(m) for m in
            re.findall(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"\)', html)]


def test_file_holds_the_arm_the_ghost_and_the_saturation_markers(exported):
    export, html = exported
    assert export.frames == 31 and export.fps == 20
    assert export.size_bytes == len(html.encode())
    blob = b"".join(embedded_commands(html))
    for path in (b"/drake/visualizer/two_link_arm/link1", b"/drake/visualizer/two_link_arm/link2",
                 b"/drake/visualizer/desired/two_link_arm/link1",
                 b"/drake/visualizer/desired/two_link_arm/link2",
                 b"two_link_arm/link1/saturated_joint1", b"two_link_arm/link2/saturated_joint2"):
        assert path in blob, path
    assert b"set_animation" in blob
    assert b"visible" in blob


def test_file_works_offline(exported):
    _, html = exported
    assert not re.search(r"<script[^>]+src=", html)
    assert not re.search(r"<link[^>]+href=[\"']?https?:", html)
    fetched = re.findall(r'fetch\("([^"]{0,40})', html)
    assert fetched and all(url.startswith("data:") for url in fetched)


def require_chromium():
    if find_chromium() is None:
        if os.environ.get("CI"):
            pytest.fail("Chromium is required in CI (apt-get install chromium)")
        pytest.skip("Chromium is not installed")


def colour_pixels(image, rgb, tolerance=0.12):
    return int(np.sum(np.all(np.abs(image[..., :3] - np.asarray(rgb)) < tolerance, axis=-1)))


def test_chromium_renders_a_scene_with_arm_and_ghost(exported, tmp_path):
    require_chromium()
    export, _ = exported
    png = screenshot_html(export.path, str(tmp_path / "shot.png"), at_s=0.3)
    image = matplotlib.image.imread(png)
    assert image.shape[:2] == (700, 1000)
    assert np.std(image[..., :3]) > 0.05                       # not a blank page
    assert colour_pixels(image, (0.25, 0.50, 0.85)) > 500       # link 1, blue
    assert colour_pixels(image, (0.95, 0.70, 0.30), 0.15) > 500  # link 2, orange
    green = (image[..., 1] > image[..., 0] + 0.12) & (image[..., 1] > image[..., 2] + 0.08)
    assert int(np.sum(green)) > 500                             # the translucent green ghost
    red = (image[..., 0] > 0.7) & (image[..., 1] < 0.3) & (image[..., 2] < 0.3)
    assert int(np.sum(red)) > 200                               # saturated joints marked


def test_blank_page_is_detected(tmp_path):
    require_chromium()
    page = tmp_path / "blank.html"
    page.write_text("<html><body style='background:#fff'></body></html>")
    image = matplotlib.image.imread(screenshot_html(str(page), str(tmp_path / "b.png"), at_s=0.1))
    assert np.std(image[..., :3]) < 0.01


@pytest.mark.slow
def test_cli_html_leaves_no_server_behind(tmp_path):
    """The command, in a session of its own, leaves no process of that session behind (its
    Meshcat server is in-process and stops with it). Other processes' servers on the machine
    do not matter, so the test looks at the session, not at the ports."""
    out = tmp_path / "run"
    process = subprocess.Popen(
        [sys.executable, "-m", "satrise_drake.cli", "simulate", "--duration", "0.5", "--steady-from", "0.2", "--out",
         str(out), "--html", str(out / "arm.html"), "--quiet"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL,
        start_new_session=True)
    _, err = process.communicate(timeout=300)
    assert process.returncode == 0, err
    assert (out / "arm.html").stat().st_size > 1_000_000
    assert (out / "summary.json").exists()
    with pytest.raises(ProcessLookupError):
        os.killpg(process.pid, 0)  # no process of its session is left
