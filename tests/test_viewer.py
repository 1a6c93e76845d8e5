"""The viewer page's data and commands, without a browser (tests/test_viewer_browser.py drives one)."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from sandbox.cli import main
from sandbox.controllers.feedback import GoToPose
from sandbox.controllers.openloop import run_open_loop
from sandbox.geometry import Pose
from sandbox.render.analysis import error_series
from sandbox.render.viewer import ViewerError, viewer_data, viewer_html, write_viewer
from sandbox.runner import run_controller
from sandbox.trajectory import OPTIONAL_COLUMNS, Trajectory
from sandbox.world import load_world


@pytest.fixture(scope="module")
def goal_run():
    world = load_world("empty")
    controller = GoToPose(world.robot, Pose(0.9, 0.8, math.pi / 2))
    return world, run_controller(world, controller, time_limit=4.0).trajectory


def _page_data(page: str) -> dict:
    match = re.search(r'<script id="run-data" type="application/json">(.*?)</script>', page, re.S)
    assert match, "the page carries its data inline"
    return json.loads(match.group(1))


def test_the_page_is_self_contained_and_carries_every_row(goal_run, tmp_path):
    world, trajectory = goal_run
    page = write_viewer(trajectory, tmp_path / "run.html", world=world).read_text(encoding="utf-8")
    assert not re.search(r'\b(src|href)="(?!data:)', page), "nothing is loaded from anywhere"
    assert "http://" not in page.replace('xmlns="http://www.w3.org/2000/svg"', "").replace("http://www.w3.org/2000/svg", "")
    assert "https://" not in page
    data = _page_data(page)
    run = data["run"]
    assert len(run["t"]) == len(trajectory)
    assert run["pose"][17] == trajectory.pose[17].tolist()
    assert run["errors"][17][0] == error_series(world, trajectory)[17, 0]
    assert set(run["phase"]) <= {"", "turn", "drive", "align", "done"} and "drive" in run["phase"]
    limit = world.robot.max_wheel_speed
    short = np.abs(trajectory.applied - np.clip(trajectory.requested, -limit, limit)) > 1e-9
    assert np.array_equal(np.array(run["accel_limited"], dtype=bool)[:-1], short[:-1]) and short.any(), \
        "a wheel that ends a tick short of its request was held by the acceleration limit"


def test_text_from_the_run_cannot_end_the_script_element(goal_run):
    world, trajectory = goal_run
    page = viewer_html(viewer_data(world, trajectory, title="</script><script>alert(1)</script>"))
    assert page.count("</script>") == 2  # the data's and the code's own
    assert _page_data(page)["title"] == "</script><script>alert(1)</script>"


def test_an_open_loop_drive_aims_at_nothing(tmp_path):
    world = load_world("empty")
    trajectory = run_open_loop(world, [(3.0, 3.0, 1.0), (-2.0, 2.0, 0.5)])
    data = viewer_data(world, trajectory)
    assert data["aims"] is False and data["outcome"] == "open loop: no goal"
    assert all(e == [None, None, None] for e in data["run"]["errors"])
    assert data["commands"] == [[3.0, 3.0, 1.0], [-2.0, 2.0, 0.5]]
    assert data["run"]["phase"][1] == "command 1/2" and data["run"]["phase"][-2] == "command 2/2"


def test_a_file_from_before_the_new_columns_still_loads_and_shows(goal_run, tmp_path):
    world, trajectory = goal_run
    path = trajectory.save(tmp_path / "new.npz")
    with np.load(path) as data:
        old = {k: data[k] for k in data.files if k not in OPTIONAL_COLUMNS}
    np.savez_compressed(tmp_path / "old.npz", **old)
    loaded = Trajectory.load(tmp_path / "old.npz")
    assert not loaded.accel_limited.any() and set(loaded.phase.tolist()) == {""}
    assert np.array_equal(loaded.pose, trajectory.pose)
    assert Trajectory.load(path).equals(trajectory)
    page = write_viewer(loaded, tmp_path / "old.html")  # the world from the metadata
    assert _page_data(page.read_text(encoding="utf-8"))["run"]["phase"][5] == ""


def test_view_command_writes_a_page_and_answers_bad_input(goal_run, tmp_path, capsys):
    _, trajectory = goal_run
    run = trajectory.save(tmp_path / "run.npz")
    assert main(["view", str(run)]) == 0
    assert (tmp_path / "run.html").exists() and "viewer:" in capsys.readouterr().out
    assert main(["view", str(tmp_path / "run.txt")]) == 2
    assert "expected a saved trajectory (.npz)" in capsys.readouterr().err
    assert main(["view", str(run), "--out", str(tmp_path / "x.png")]) == 2
    assert "--out" in capsys.readouterr().err
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    assert main(["view", str(tmp_path / "junk.npz")]) == 2
    assert "cannot read a trajectory" in capsys.readouterr().err


def test_a_run_without_its_world_asks_for_one(goal_run, tmp_path):
    _, trajectory = goal_run
    orphan = Trajectory(**{**trajectory.__dict__, "meta": {}})
    with pytest.raises(ViewerError, match="--world"):
        write_viewer(orphan, tmp_path / "x.html")
    assert main(["view", str(orphan.save(tmp_path / "orphan.npz")), "--world", "empty"]) == 0


def test_lab_run_view_shows_the_students_functions(tmp_path, capsys):
    page = tmp_path / "lab1.html"
    assert main(["lab", "run", "1", "--view", str(page)]) == 0
    data = _page_data(page.read_text(encoding="utf-8"))
    assert set(data["estimates"]) == {"odometry_from_encoders", "update_odometry"}
    assert len(data["estimates"]["update_odometry"]) == len(data["run"]["t"])
    assert len(data["commands"]) == 8 and data["aims"] is False
    assert main(["lab", "run", "1", "--view", str(tmp_path / "lab1.png")]) == 2
    assert "expected a .html file" in capsys.readouterr().err


def test_lab_run_bare_view_writes_the_default_page(tmp_path, monkeypatch, capsys):
    """`lab run N --view` with no file (as the READMEs show it) writes renders/labN-reference.html."""
    monkeypatch.chdir(tmp_path)
    assert main(["lab", "run", "1", "--view"]) == 0
    assert "viewer: renders/lab1-reference.html" in capsys.readouterr().out
    assert _page_data((tmp_path / "renders" / "lab1-reference.html").read_text(encoding="utf-8"))["run"]["t"]


def test_the_same_run_gives_the_same_page(goal_run, tmp_path):
    world, trajectory = goal_run
    first = write_viewer(trajectory, tmp_path / "a.html", world=world).read_bytes()
    assert write_viewer(Trajectory.load(trajectory.save(tmp_path / "r.npz")), tmp_path / "b.html",
                        world=world).read_bytes() == first
