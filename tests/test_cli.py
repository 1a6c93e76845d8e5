"""The `sandbox` command end to end: demo, plan, render, and their answers to bad input."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent


def sandbox(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "sandbox", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd or ROOT)


def test_demo_plans_follows_and_renders(tmp_path):
    result = sandbox("demo", "--out", tmp_path, "--speedup", "16")
    assert result.returncode == 0, result.stderr
    assert "reached the goal" in result.stdout and "0 collision(s)" in result.stdout
    for name in ("demo-cluttered.mp4", "demo-cluttered-summary.png", "demo-cluttered.npz"):
        assert (tmp_path / name).stat().st_size > 1000
    assert "leaked" not in result.stderr  # OMPL's nanobind exit noise stays away from users


def test_plan_prints_waypoints_and_draws_them(tmp_path):
    out = tmp_path / "maze.png"
    result = sandbox("plan", "maze", "--planner", "RRTstar", "--seed", "2", "--out", out)
    assert result.returncode == 0, result.stderr
    assert "waypoint" in result.stdout and out.stat().st_size > 1000
    assert "leaked" not in result.stderr and "Random number generation" not in result.stderr


def test_impossible_plan_is_one_line_and_exit_2(tmp_path):
    walled = tmp_path / "walled.toml"
    walled.write_text("""
bounds = [0.0, 0.0, 1.0, 1.0]
start = { x = 0.2, y = 0.5, heading_deg = 0 }
goal = { x = 0.8, y = 0.5, heading_deg = 0 }
[[obstacles]]
type = "wall"
from = [0.5, 0.0]
to = [0.5, 1.0]
thickness = 0.02
""")
    result = sandbox("plan", walled, "--time", "0.2", "--no-picture")
    assert result.returncode == 2
    assert len(result.stderr.strip().splitlines()) == 1 and "walled.toml" in result.stderr
    assert "no path" in result.stderr and "Traceback" not in result.stderr


def test_render_a_solution_and_the_reference(tmp_path):
    png = tmp_path / "run.png"
    result = sandbox("render", "empty", "--solution", "labs/lab3_feedback/solution.py", "--out", png)
    assert result.returncode == 0, result.stderr
    assert png.stat().st_size > 1000
    gif = tmp_path / "slalom.gif"
    result = sandbox("render", "slalom", "--out", gif, "--speedup", "16", "--size", "320x240", "--frames", tmp_path / "f")
    assert result.returncode == 0, result.stderr
    from PIL import Image

    with Image.open(gif) as image:
        assert image.size == (320, 240) and image.n_frames > 10
    frames = sorted((tmp_path / "f").glob("*.png"))
    assert len(frames) > 10
    assert np.asarray(Image.open(frames[0])).shape == (240, 320, 3)


@pytest.mark.parametrize("args, message", [
    # bad option values are checked by the parser: tests/test_cli_options.py walks every one of them
    (["render", "empty", "--solution", "labs/lab3_feedback/template.py", "--out", "t.png"], "not implemented"),
])
def test_bad_input_gets_one_line_and_exit_2(args, message, tmp_path):
    result = sandbox(*args, cwd=tmp_path) if "x.avi" in args else sandbox(*args)
    assert result.returncode == 2, result.stdout + result.stderr
    assert message in result.stderr and "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
