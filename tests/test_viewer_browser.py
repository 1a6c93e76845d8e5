"""The viewer page in a real browser: headless Debian Chromium driven by Playwright.

One browser for the module; each test moves the page to the state it checks. Without Chromium or
Playwright the tests skip and say why (.ci/run installs Chromium when it can).
"""

from __future__ import annotations

import math
import re
import shutil
from pathlib import Path

import pytest

from sandbox.controllers.feedback import GoToPose
from sandbox.geometry import Pose
from sandbox.render.analysis import error_series
from sandbox.render.viewer import write_viewer
from sandbox.runner import run_controller
from sandbox.world import load_world

CHROMIUM = shutil.which("chromium") or ("/usr/bin/chromium" if Path("/usr/bin/chromium").exists() else None)
sync_api = pytest.importorskip("playwright.sync_api", reason="Playwright is not installed (pip install -e '.[test]')")
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="Debian chromium is not installed (apt-get install chromium); "
                                                         "the viewer's browser tests need it")


@pytest.fixture(scope="module")
def run():
    world = load_world("empty")
    goal = Pose(0.9, 0.8, math.pi / 2)
    result = run_controller(world, GoToPose(world.robot, goal), goal=goal, time_limit=12.0)
    assert result.outcome == "reached"
    return world, result.trajectory


@pytest.fixture(scope="module")
def page(run, tmp_path_factory):
    world, trajectory = run
    path = write_viewer(trajectory, tmp_path_factory.mktemp("viewer") / "run.html", world=world)
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=[
            "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-extensions"])
        tab = browser.new_page(viewport={"width": 1200, "height": 900})
        tab.problems, tab.requests = [], []
        tab.on("console", lambda m: tab.problems.append(f"console {m.type}: {m.text}") if m.type in ("error", "warning") else None)
        tab.on("pageerror", lambda e: tab.problems.append(f"page error: {e}"))
        tab.on("request", lambda r: tab.requests.append(r.url))
        tab.goto(path.as_uri())
        tab.wait_for_selector("body[data-ready='1']")
        tab.page_url = path.as_uri()
        yield tab
        browser.close()


def _slide_to(tab, k: int) -> None:
    tab.eval_on_selector("#slider", "(e, k) => { e.value = k; e.dispatchEvent(new Event('input')); }", k)


def _robot(tab) -> tuple[int, float, float, float]:
    """(tick, x [m], y [m], θ [deg]) of the robot as the page draws it."""
    transform = tab.get_attribute("#robot", "transform")
    x, y, deg = (float(v) for v in re.fullmatch(r"translate\((\S+) (\S+)\) rotate\((\S+)\)", transform).groups())
    return int(tab.get_attribute("#robot", "data-tick")), x, y, deg


def test_the_page_loads_with_no_error_and_no_request_but_itself(page):
    assert page.problems == []
    assert page.requests == [page.page_url]


def test_the_slider_puts_the_robot_where_the_trajectory_says(page, run):
    _, trajectory = run
    for k in (0, 37, len(trajectory) - 1):
        _slide_to(page, k)
        tick, x, y, deg = _robot(page)
        assert tick == k
        assert (x, y) == (trajectory.pose[k, 0], trajectory.pose[k, 1])
        assert math.radians(deg) == pytest.approx(trajectory.pose[k, 2], abs=1e-12)


def test_step_buttons_and_keys_move_one_tick(page):
    _slide_to(page, 20)
    page.click("#btn-next")
    assert _robot(page)[0] == 21
    page.click("#btn-prev")
    page.click("#btn-prev")
    assert _robot(page)[0] == 19
    page.focus("#slider")  # the slider would move on the arrow keys itself: still one tick
    page.keyboard.press("ArrowRight")
    assert _robot(page)[0] == 20
    page.keyboard.press("ArrowLeft")
    page.keyboard.press("ArrowLeft")
    assert _robot(page)[0] == 18
    page.keyboard.press(" ")
    assert "pause" in page.text_content("#btn-play")
    page.keyboard.press(" ")
    assert "play" in page.text_content("#btn-play")


def test_the_readouts_match_the_trajectory(page, run):
    world, trajectory = run
    errors = error_series(world, trajectory)
    k = 40
    _slide_to(page, k)
    x, y, theta = trajectory.pose[k]
    rho, alpha, eta = errors[k]
    text = page.text_content
    assert text("#ro-tick") == f"{k} / {len(trajectory) - 1}"
    assert text("#ro-t") == f"{trajectory.t[k]:.3f} s"
    assert text("#ro-x") == f"{x:.4f} m" and float(page.get_attribute("#ro-x", "data-value")) == x
    assert text("#ro-y") == f"{y:.4f} m"
    assert float(page.get_attribute("#ro-theta", "data-value")) == theta
    assert text("#ro-rho") == f"{rho * 1000:.1f} mm"
    assert float(page.get_attribute("#ro-alpha", "data-value")) == alpha
    assert float(page.get_attribute("#ro-eta", "data-value")) == eta
    assert text("#ro-phase") == trajectory.phase[k]
    wheels = page.query_selector_all("#wheels .vals")
    for i, w in enumerate(wheels):
        assert float(w.get_attribute("data-requested")) == trajectory.requested[k, i]
        assert float(w.get_attribute("data-applied")) == trajectory.applied[k, i]


def test_a_click_on_a_plot_jumps_there(page, run):
    _, trajectory = run
    area = page.query_selector("#plot-rho .area")
    box = area.bounding_box()
    area.click(position={"x": box["width"] * 0.5, "y": box["height"] / 2})
    tick = _robot(page)[0]
    middle = (trajectory.t[0] + trajectory.t[-1]) / 2
    assert abs(trajectory.t[tick] - middle) <= trajectory.t[1] - trajectory.t[0]
    cursor = float(page.get_attribute("#plot-rho .cursor", "x1"))
    assert cursor == pytest.approx(500.0, abs=1000 * (trajectory.t[1] - trajectory.t[0]) / trajectory.duration)


def test_alpha_is_drawn_on_the_way_and_left_out_at_the_goal(page, run):
    _, trajectory = run
    _slide_to(page, 40)
    assert page.get_attribute("#alpha-arc", "d") and page.get_attribute("#eta-arc", "d")
    _slide_to(page, len(trajectory) - 1)
    assert page.text_content("#ro-alpha").startswith("—") and page.get_attribute("#ro-alpha", "data-value") == ""
    assert page.get_attribute("#alpha-arc", "d") == "" and page.get_attribute("#eta-arc", "d")
    assert page.text_content("#outcome") == "reached"
