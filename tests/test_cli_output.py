"""What the `sandbox` command prints and writes, read as a newcomer reads it: step marks and their
legend, demo --no-render --out, ROS maps given --start/--goal, show's columns and numbers, one
short isolation line, report files that follow the umask. In-process where it can be."""

from __future__ import annotations

import math
import os
import re
from pathlib import Path

import pytest

from sandbox.cli import main
from sandbox.geometry import Pose

ROOT = Path(__file__).resolve().parent.parent


def run(argv, capsys) -> tuple[int, str, str]:
    try:
        status = main([str(a) for a in argv])
    except SystemExit as exc:
        status = int(exc.code or 0)
    out, err = capsys.readouterr()
    return status, out, err


# --- lab run --step ------------------------------------------------------------------------------


def tick(requested, applied, accel_limited, limit=6.28):
    from sandbox.labs import TickInfo

    saturated = tuple(abs(v) > limit for v in requested)
    return TickInfo(tick=1, t=0.05, pose=Pose(1.0, 0.5, 0.05), estimate=None, target=Pose(1.0, 1.5, math.pi),
                    rho=1.0, alpha=1.5, eta=3.0, requested=requested, applied=applied, saturated=saturated,
                    bumped=False, accel_limited=accel_limited)


def test_step_marks_the_speed_limit_and_the_acceleration_limit():
    from sandbox.cli_lab import format_tick

    free = format_tick(tick((-2.0, 2.0), (-2.0, 2.0), (False, False)))
    assert "*" not in free and "~" not in free and "ACCELERATION LIMIT" not in free
    held = format_tick(tick((-5.98, 5.98), (-3.0, 3.0), (True, True)))  # below the speed limit, still speeding up
    assert "*" not in held and held.count("~") == 2 and "ACCELERATION LIMIT" in held
    clipped = format_tick(tick((-9.0, 2.0), (-6.28, 2.0), (False, False)))  # beyond the speed limit, reached it
    assert clipped.count("*") == 1 and "~" not in clipped and "SATURATED" in clipped
    both = format_tick(tick((-9.0, 2.0), (-3.0, 2.0), (True, False)))  # beyond the speed limit, still speeding up
    assert both.count("*") == 1 and both.count("~") == 1


def test_the_step_view_marks_the_ticks_the_record_marks():
    """The step view's flags are the trajectory's: speed limit (saturated) and acceleration limit."""
    from sandbox import labs

    infos = []
    run = labs.run_lab_course(3, on_tick=infos.append)
    trajectory = run.result.trajectory
    rows = trajectory.accel_limited[:len(infos)]  # row k: the state the k-th command was issued in, and its flags
    assert [info.accel_limited for info in infos] == [tuple(map(bool, row)) for row in rows]
    assert any(any(info.accel_limited) for info in infos) and not all(any(info.accel_limited) for info in infos)
    assert [info.saturated for info in infos] == [tuple(map(bool, r)) for r in trajectory.saturated[:len(infos)]]


def test_step_prints_a_legend_of_its_columns_first(capsys, monkeypatch):
    import io
    import sys

    monkeypatch.setattr(sys, "stdin", io.StringIO("c\n"))
    status, out, _ = run(["lab", "run", "3", "--step"], capsys)
    lines = out.splitlines()
    assert status == 0 and lines[1].startswith("t ")
    legend = lines[0]
    for word in ("time", "pose", "ρ", "α", "η", "requested", "applied", "*", "~"):
        assert word in legend, word


def test_lab_run_says_the_outcome_once(capsys):
    status, out, _ = run(["lab", "run", "3"], capsys)
    outcome = next(line for line in out.splitlines() if "outcome" in line)
    assert status == 0 and "reached the goal" in outcome and "reached: reached" not in outcome


# --- demo ---------------------------------------------------------------------------------------


def test_demo_no_render_writes_the_trajectory_and_says_so(tmp_path, capsys):
    status, out, err = run(["demo", "--world", "empty", "--no-render", "--out", tmp_path], capsys)
    assert status == 0, err
    assert [p.name for p in tmp_path.iterdir()] == ["demo-empty.npz"]
    assert f"trajectory: {tmp_path / 'demo-empty.npz'}" in out
    assert "render" not in out.splitlines()[0] and "video" not in out
    from sandbox.trajectory import Trajectory

    assert len(Trajectory.load(tmp_path / "demo-empty.npz")) > 10


def test_demo_refuses_video_options_it_would_not_use(capsys):
    status, _, err = run(["demo", "--no-render", "--fps", "10"], capsys)
    assert status == 2 and "--fps" in err and "--no-render" in err and len(err.strip().splitlines()) == 1


# --- a ROS map without a sandbox: block -----------------------------------------------------------


@pytest.fixture
def bare_map(tmp_path) -> Path:
    """rosmap_demo without its 'sandbox:' mapping: a plain map_server map."""
    text = (ROOT / "worlds" / "rosmap_demo.yaml").read_text()
    (tmp_path / "bare.yaml").write_text(text.split("\nsandbox:")[0])
    (tmp_path / "rosmap_demo.pgm").write_bytes((ROOT / "worlds" / "rosmap_demo.pgm").read_bytes())
    return tmp_path / "bare.yaml"


def test_a_bare_ros_map_asks_for_start_and_goal(bare_map, capsys):
    status, _, err = run(["show", bare_map], capsys)
    assert status == 2 and "--start X,Y,HEADING_DEG" in err and len(err.strip().splitlines()) == 1


def test_a_bare_ros_map_takes_start_and_goal(bare_map, capsys):
    poses = ["--start", "0.25,0.2,90", "--goal", "1.25,0.45,-90"]
    status, out, err = run(["show", bare_map, *poses], capsys)
    assert status == 0, err
    assert "start:      (0.250 m, 0.200 m, 90.0°)" in out and "goal:       (1.250 m, 0.450 m, -90.0°)" in out
    status, out, err = run(["plan", bare_map, *poses, "--no-picture"], capsys)
    assert status == 0 and "waypoint" in out, err
    status, _, err = run(["show", bare_map, "--start", "0.25,0.2,90", "--goal", "1.0,0.45,0"], capsys)
    assert status == 2 and "goal" in err and "overlaps" in err  # a goal inside a wall is refused


def test_start_and_goal_replace_a_world_file_s(capsys):
    status, out, err = run(["show", "empty", "--goal", "1,1,45"], capsys)
    assert status == 0 and "goal:       (1.000 m, 1.000 m, 45.0°)" in out, err


# --- show ---------------------------------------------------------------------------------------


def test_show_keeps_its_columns_and_prints_sane_numbers(capsys):
    status, out, _ = run(["show", "rosmap_demo"], capsys)  # labels like 'map rows 12-38 cols 19-20'
    rows = [line for line in out.splitlines() if line.startswith("    obstacles[")]
    assert status == 0 and len({line.index(" rect ") for line in rows}) == 1
    status, out, _ = run(["show", "maze", "--robot", "sparki"], capsys)  # a scaled course
    assert status == 0 and "-0.00" not in out
    assert re.search(r"time limit \d+ s\n", out) and re.search(r"tolerance: +\d+(\.\d)? mm", out), out


def test_worlds_lists_the_ros_map_too(capsys):
    status, out, _ = run(["worlds"], capsys)
    assert status == 0 and "rosmap_demo" in out and "maze" in out


# --- grade reports ------------------------------------------------------------------------------


def test_a_report_has_one_short_isolation_line():
    from sandbox.grading.report import text_report

    detail = "bubblewrap 0.8.0 (" + "namespaces, no network, " * 30 + ")"
    record = {"lab": 3, "title": "Feedback", "submission": "ada", "isolation": detail, "tests": [],
              "score": 0, "max_score": 10}
    line = next(line for line in text_report(record).splitlines() if "isolation" in line)
    assert line.strip() == "isolation: bubblewrap 0.8.0" and detail in text_report(record, verbose=True)


@pytest.mark.parametrize("flags", [["--json", "{blocked}/r.json"], ["--figures", "{blocked}/figs"],
                                   ["--gradescope", "--out", "{blocked}/results.json"]])
def test_results_that_could_not_be_written_are_refused_before_grading(tmp_path, capsys, flags):
    blocked = tmp_path / "a-file"
    blocked.write_text("not a folder\n")
    argv = ["grade", "3", str(ROOT / "tests" / "mistakes" / "syntax_error.py")] + [f.format(blocked=blocked)
                                                                                 for f in flags]
    status, out, err = run(argv, capsys)
    assert status == 2 and out == "" and err.count("\n") == 1, (out, err)
    flag = "--gradescope" if "--gradescope" in flags else flags[0]
    assert err.startswith(f"sandbox grade: {flag} {blocked}") and "expected a folder the results can be written to" in err


def test_a_file_that_does_not_load_is_explained_once_not_under_every_test():
    from sandbox.grading.report import text_report

    why = "solution.py could not be compiled: SyntaxError: expected ':' (solution.py, line 5)"
    tests = [{"name": name, "score": 0.0, "max_score": 10, "passed": False, "feedback": why,
              "hint": "fix this first: the file must import without errors"} for name in ("a", "b", "c")]
    record = {"lab": 3, "title": "Feedback", "submission": "ada", "load_error": why, "tests": tests,
              "score": 0, "max_score": 30}
    text = text_report(record)
    assert text.count("SyntaxError") == 1 and text.count("fix this first") == 1
    assert [line.split()[:2] for line in text.splitlines() if "/ 10" in line] == [["FAIL", n] for n in "abc"]


def test_a_hint_or_picture_shared_by_several_tests_is_printed_once():
    from sandbox.grading.report import text_report

    def failed(name, hint, figures):
        return {"name": name, "score": 0.0, "max_score": 10, "passed": False, "feedback": f"{name} failed",
                "hint": hint, "figures": figures, "viewers": [f.replace(".png", ".html") for f in figures]}

    long_hint = "η has its sign flipped (η = θ_r − θ_g) — " + "evidence " * 20
    tests = [failed("reach", long_hint, ["f/poses-0.png"]), failed("limit", long_hint, ["f/poses-0.png"]),
             failed("random", "another hint", ["f/random-0.png"])]
    text = text_report({"lab": 3, "title": "Feedback", "submission": "ada", "tests": tests, "score": 0,
                        "max_score": 30})
    assert text.count("η has its sign flipped") == 1 and "hint: as under reach" in text
    assert text.count("f/poses-0.png") == 1 and text.count("f/poses-0.html") == 1
    assert "figure and viewer: the same run as under reach" in text
    assert "hint: another hint" in text and "figure: f/random-0.png" in text and "viewer: f/random-0.html" in text


def test_report_files_follow_the_umask(tmp_path):
    from sandbox.grading.report import write_atomic

    old = os.umask(0o022)
    try:
        path = write_atomic(tmp_path / "r.txt", "text\n")
    finally:
        os.umask(old)
    assert path.stat().st_mode & 0o777 == 0o644  # readable by a TA, writable by the grader only


@pytest.mark.parametrize("argv, words", [
    (["grade", "--make-autograder", "3", "bundle.tar"], "expected the bundle's .zip path"),
    (["grade-batch", "3", ".", "--scheduler", "tcp://10.0.0.5:8786"], "only used with --backend dask"),
    (["grade", "--make-autograder", "3", "bundle.zip", "--json", "r.json"], "--json: not used with --make-autograder"),
    (["render", "empty", "--out", "run.png", "--fps", "10"], "--fps: not used for a .png file"),
])
def test_options_that_would_do_nothing_or_the_wrong_thing_are_refused(argv, words, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    status, _, err = run(argv, capsys)
    assert status == 2 and words in err and len(err.strip().splitlines()) == 1, err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("held", [(), ("notes.txt",), ("_draft.py", ".hidden.py", "README.md")])
def test_grade_batch_on_a_folder_with_nothing_to_grade_says_so_in_one_line(held, tmp_path, capsys):
    folder = tmp_path / "class"
    folder.mkdir()
    for name in held:
        (folder / name).write_text("x = 1\n")
    status, out, err = run(["grade-batch", "1", folder, "--out", tmp_path / "book", "--no-figures"], capsys)
    assert status == 2 and not out and len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert str(folder) in err and "expected one .py file or sub-folder per submission" in err, err
    assert ("it is empty" in err) == (not held) and all(name in err for name in held), err
    assert not (tmp_path / "book").exists()  # refused before anything is written
