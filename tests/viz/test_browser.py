"""The viewer in a real browser (headless Chromium, from Debian; installed by
``.ci/install-browser.sh`` when missing; these tests fail, never skip, without it).

Screenshots must show the arm (enough pixels in the robot's colours, passive joint
highlights included), and those pixels must move between two animation times (the
offline replay page) or two configurations (the live page).  Every page is loaded with the
network blocked (``browser_util.FLAGS``), so the replay page is shown to work offline.
"""

from __future__ import annotations

import re
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from browser_util import (
    chromium,
    colour_masks,
    file_url,
    open_page,
    robot_mask,
    robot_pixel_counts,
    save_viewer_png,
    screenshot,
    wait_gone,
    write_result_npz,
)

from fsjf import viz

#: Lower bounds on pixels in a 1280x800 screenshot: the arm covers ~8000-15000 here.
MIN_ROBOT_PIXELS = 4000
MIN_PER_COLOUR = {"base": 800, "link": 800, "passive_joint": 50, "passive_link": 400}
MIN_MOVED_PIXELS = 2000


#: Chromium runs: 3-14 s a page alone, minutes when two heavy tests share the 2 cores, so
#: ``make test`` leaves them to ``make test-slow`` (which .ci/run runs too).
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def browser():
    return chromium()


@pytest.fixture(scope="module")
def replay_page(tmp_path_factory, ssrms_light):
    """The 40 s, 30 fps replay page of a synthetic swing with joint 4 passive."""
    folder = tmp_path_factory.mktemp("browser")
    result = write_result_npz(folder / "result.npz", ssrms_light, passive=(4,))
    html = viz.write_replay_html(ssrms_light, result, folder / "replay.html", fps=30)
    return result, html


def assert_arm_drawn(png) -> None:
    counts = robot_pixel_counts(png)
    assert sum(counts.values()) >= MIN_ROBOT_PIXELS, (png, counts)
    for name, least in MIN_PER_COLOUR.items():
        assert counts[name] >= least, (png, name, counts)


def moved_pixels(png_a, png_b) -> int:
    return int((robot_mask(png_a) ^ robot_mask(png_b)).sum())


def both(*jobs):
    """Run screenshot jobs (callables) side by side; each Chromium is its own process."""
    with ThreadPoolExecutor(max_workers=len(jobs)) as pool:
        return [f.result() for f in [pool.submit(job) for job in jobs]]


def test_replay_page_draws_the_arm_and_moves_between_times(browser, replay_page, tmp_path):
    _, html = replay_page
    shots = both(
        lambda: screenshot(file_url(html, "t=0&legend=0"), tmp_path / "t0.png"),
        lambda: screenshot(file_url(html, "t=12&legend=0"), tmp_path / "t12.png"),
    )
    for png in shots:
        assert_arm_drawn(png)
    assert moved_pixels(*shots) >= MIN_MOVED_PIXELS


def test_replay_page_autoplays_offline(browser, replay_page, tmp_path):
    """No time given: the animation plays by itself; 0.3 s and 1.5 s of virtual time differ.

    An autoplaying page draws every frame of its virtual time in software WebGL, so the wall
    time grows with the budget (here 1.8 s for 0.3 s, 3.2 s for 1.5 s, 6.7 s for 4 s at
    640x400).  A CI machine once took over 90 s, twice, for 4 s; 1.5 s still moves ~6100
    robot pixels at 1280x800 here, three times ``MIN_MOVED_PIXELS``."""
    _, html = replay_page
    shots = both(
        lambda: screenshot(file_url(html, "legend=0"), tmp_path / "early.png", budget_ms=300),
        lambda: screenshot(file_url(html, "legend=0"), tmp_path / "late.png", budget_ms=1500),
    )
    for png in shots:
        assert_arm_drawn(png)
    assert moved_pixels(*shots) >= MIN_MOVED_PIXELS


def test_replay_page_legend_is_shown_by_default(browser, replay_page, tmp_path):
    _, html = replay_page
    png = screenshot(file_url(html, "t=0"), tmp_path / "legend.png", size=(640, 400))
    legend = colour_masks(png)["passive_joint"][8:130, 8:230]  # the legend box, top left
    assert legend.sum() >= 40


def test_live_page_draws_the_arm_and_follows_configurations(browser, replay_page, tmp_path):
    result, _ = replay_page
    replay = viz.load_replay(result)
    robot = viz.robot_for_result(replay)
    scene = viz.ArmScene(robot, replay.joints("passive"), replay.joints("locked"))
    with viz.LiveViewer() as viewer:
        scene.draw(viewer.vis, replay)
        shots = []
        for k, name in ((0, "live_a.png"), (360, "live_b.png")):  # t = 0 s and 12 s
            scene.show(viewer.vis, replay.q[k])
            shots.append(screenshot(viewer.url, tmp_path / name, budget_ms=2000))
        pid, port = viewer.pid, viewer.port
    for png in shots:
        assert_arm_drawn(png)
    assert moved_pixels(*shots) >= MIN_MOVED_PIXELS
    wait_gone(pid, port, timeout_s=1.0)


def test_fsjf_view_waits_for_a_browser_then_plays_and_exits(browser, replay_page):
    """``fsjf view`` (no --no-wait) starts playing when a browser opens its page, then exits."""
    result, _ = replay_page
    proc = subprocess.Popen(
        [sys.executable, "-m", "fsjf", "view", str(result), "--exit-after-play", "--speed", "40"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = proc.stdout.readline()
        match = re.search(r"at (http://127\.0\.0\.1:(\d+)/static/) \(server pid (\d+)\)", line)
        assert match, line
        assert "waiting for a browser" in proc.stdout.readline()
        time.sleep(1.0)
        assert proc.poll() is None  # still waiting
        with open_page(match.group(1)):
            out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    assert "played 40 s" in out
    wait_gone(int(match.group(3)), int(match.group(2)), timeout_s=1.0)


def test_save_viewer_png_makes_a_small_picture(browser, replay_page, tmp_path):
    result, _ = replay_page
    png = save_viewer_png(result, tmp_path / "readme.png", time_s=12.0, size=(640, 400))
    from PIL import Image

    with Image.open(png) as image:
        assert image.size == (640, 400)
    assert png.stat().st_size < 300_000
    assert int(np.sum(robot_mask(png))) >= MIN_ROBOT_PIXELS // 4


def test_replay_page_colours_follow_joint_mode_events(browser, ssrms_light, tmp_path):
    """Joint 3 active until 12 s, then free (red housing, orange link), locked from 25 s."""
    active = {str(k): "active" for k in range(1, 8)}
    segments = [
        [0.0, 12.0, active],
        [12.0, 25.0, {**active, "3": "free"}],
        [25.0, 40.0, {**active, "3": "locked"}],
    ]
    result = write_result_npz(
        tmp_path / "events.npz", ssrms_light, passive=(), metadata={"mode_segments": segments}
    )
    html = viz.write_replay_html(ssrms_light, result, tmp_path / "events.html", fps=30)
    assert "event at t = 12 s: joint 3 free" in html.read_text()
    shots = both(
        *(
            lambda t=t: screenshot(file_url(html, f"t={t}&legend=0"), tmp_path / f"t{t}.png")
            for t in (5, 18, 30)
        )
    )
    red = [robot_pixel_counts(png) for png in shots]
    # active: no passive highlight; free: the highlight; locked: gone again (a dark housing)
    assert red[0]["passive_joint"] + red[0]["passive_link"] < 20, red
    assert red[1]["passive_joint"] >= 50 and red[1]["passive_link"] >= 400, red
    assert red[2]["passive_joint"] + red[2]["passive_link"] < 20, red
