"""The instructor's courses: ``--hidden DIR``, paths in a spec, ``sandbox lab validate`` and grading
that refuses a course the lab's own reference cannot pass (the spec's fault, never a student's)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from instructor_courses import RUSHED_LAB2, sandbox_cli

from sandbox.grading.batch import grade_batch
from sandbox.grading.grade import InstructorError
from sandbox.grading.validate import validate_lab
from sandbox.labs import load_lab

ROOT = Path(__file__).resolve().parent.parent





@pytest.fixture
def rushed(tmp_path) -> Path:
    folder = tmp_path / "hidden"
    folder.mkdir()
    (folder / "lab2_ik_three_command.toml").write_text(RUSHED_LAB2)
    return folder


def test_lab_validate_names_the_course_the_reference_cannot_pass(rushed):
    result = validate_lab(2, rushed)
    assert not result.ok and [p.tests for p in result.problems] == [("rushed",)]
    assert "course set 'rushed', run 1 (too little time" in str(result.problems[0])
    run = sandbox_cli("lab", "validate", "2", "--hidden", str(rushed))
    assert run.returncode == 3, run.stderr
    assert "cannot pass 1 course(s)" in run.stdout and "too little time" in run.stdout and "(fails rushed)" in run.stdout
    fair = sandbox_cli("lab", "validate", "2")
    assert fair.returncode == 0 and "the spec is fair" in fair.stdout


def test_grade_batch_refuses_an_unfair_spec_before_grading_anyone(rushed, tmp_path):
    folder = tmp_path / "class"
    folder.mkdir()
    shutil.copy(load_lab(2).solution_path, folder / "ada.py")
    with pytest.raises(InstructorError, match="course set 'rushed', run 1 .*no student could"):
        grade_batch(2, folder, tmp_path / "out", jobs=1, hidden_dir=rushed, figures=False, progress=False)
    assert not (tmp_path / "out" / "reports").exists()


# --- --hidden DIR -----------------------------------------------------------------------------------

ABOUT_TURN = """
name = "about-turn"
bounds = [0.0, 0.0, 0.6, 0.3]
start = { x = 0.1, y = 0.15, heading_deg = 180 }
goal = { x = 0.5, y = 0.15, heading_deg = 180 }
"""

WALLED = """
name = "walled"
description = "the goal sealed off by a wall from side to side"
bounds = [0.0, 0.0, 1.0, 0.6]
start = { x = 0.2, y = 0.3, heading_deg = 0 }
goal = { x = 0.8, y = 0.3, heading_deg = 0 }
[[obstacles]]
type = "wall"
from = [0.5, 0.0]
to = [0.5, 0.6]
thickness = 0.02
"""

SLOT = """
name = "slot"
bounds = [0.0, 0.0, 0.8, 0.5]
start = { x = 0.15, y = 0.25, heading_deg = 0 }
goal = { x = 0.65, y = 0.25, heading_deg = 90 }
"""


def folder(tmp_path: Path, name: str, files: dict[str, str]) -> Path:
    base = tmp_path / name
    base.mkdir()
    for relative, text in files.items():
        (base / relative).parent.mkdir(parents=True, exist_ok=True)
        (base / relative).write_text(text)
    return base


def test_a_folder_of_world_files_is_graded_as_hidden_courses(tmp_path):
    hidden = folder(tmp_path, "hidden", {"about-turn.toml": ABOUT_TURN, "slot.toml": SLOT,
                                         "lab3_feedback.toml": RUSHED_LAB2.replace("three_commands", "controller")})
    run = sandbox_cli("grade", "4", str(load_lab(4).solution_path), "--hidden", str(hidden), "--no-figures",
                      "--json", str(tmp_path / "r.json"))
    assert run.returncode == 0, run.stdout + run.stderr
    import json

    record = json.loads((tmp_path / "r.json").read_text())
    maze = next(t for t in record["tests"] if t["name"] == "maze")
    assert maze["hidden"] and maze["cases"] == 3 and maze["passed"]
    assert [(r["label"], r["robot"], r["outcome"]) for r in maze["runs"]] == [
        ("maze", "e-puck", "reached"), ("about-turn", "e-puck", "reached"), ("slot", "e-puck", "reached")]
    assert all(r["rho"] < 0.01 and r["time"] > 0 for r in maze["runs"])
    check = sandbox_cli("lab", "check", "4", "--hidden-dir", str(hidden), "--json")
    assert check.returncode == 0, check.stderr
    checked = next(t for t in json.loads(check.stdout)["tests"] if t["name"] == "maze")
    assert [r["label"] for r in checked["runs"]] == ["maze", "about-turn", "slot"]


@pytest.mark.parametrize("command", [["lab", "check", "{lab}", "--hidden-dir", "{dir}"],
                                     ["grade", "{lab}", "{solution}", "--hidden", "{dir}", "--no-figures"]])
def test_a_hidden_folder_that_cannot_be_used_is_one_line_and_exit_2(command, tmp_path, capsys):
    from sandbox.cli import main

    cases = {
        "empty": (4, {}, "found none"),
        "notes": (4, {"about-turn.toml": ABOUT_TURN, "notes.txt": "mine\n"}, "got a .txt file"),
        "neither": (4, {"odd.toml": 'name = "odd"\n'}, "expected a world file (with bounds) or a lab spec"),
        "no_closed_loop": (2, {"about-turn.toml": ABOUT_TURN}, "lab 2 has no closed-loop tests"),
        "nameless_spec": (4, {"extra.toml": RUSHED_LAB2}, "expected a lab spec named lab4_waypoints.toml"),
    }
    for name, (lab, files, words) in cases.items():
        base = folder(tmp_path, name, files)
        argv = [w.format(lab=lab, dir=base, solution=load_lab(lab).solution_path) for w in command]
        assert main(argv) == 2, name
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and words in err and str(base) in err, (name, err)
    assert main([w.format(lab=4, dir=tmp_path / "nowhere", solution="x.py") for w in command]) == 2
    assert "nowhere" in capsys.readouterr().err


def test_a_hidden_spec_adds_tests_and_replaces_the_one_of_its_name(tmp_path):
    from sandbox.labs import with_hidden

    replacing = RUSHED_LAB2 + '\n[[tests]]\nname = "pose_errors"\ncheck = "function"\nfunction = "pose_errors"\n' \
                              'cases = 20\nseed = 5\npoints = 7\n'
    hidden = folder(tmp_path, "hidden", {"lab2.toml": replacing, "lab3_feedback.toml": "tests = 1\n"})
    lab = with_hidden(load_lab(2), hidden)
    names = [t.name for t in lab.tests]
    assert names == [t.name for t in load_lab(2).tests] + ["rushed"]
    replaced = lab.test("pose_errors")
    assert replaced.hidden and replaced.points == 7 and replaced.cases == 20


def test_paths_in_a_spec_resolve_from_its_own_folder(tmp_path):
    """A lab folder outside the repository whose spec names a world file beside it, graded from
    another directory; and a hidden spec in a lab-named sub-folder with its world beside it."""
    lab_dir = tmp_path / "mylab"
    shutil.copytree(load_lab(2).directory, lab_dir)
    (lab_dir / "arena.toml").write_text(SLOT)
    spec = lab_dir / "lab.toml"
    spec.write_text(spec.read_text().replace(
        'runs = [\n  { world = "empty", label = "ahead, to the left"',
        'runs = [\n  { world = "arena.toml", label = "my arena" },\n  { world = "empty", label = "ahead, to the left"'))
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    run = sandbox_cli("lab", "check", str(lab_dir), "--json", cwd=elsewhere)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "my arena" in run.stdout
    from sandbox.labs import SpecError, with_hidden

    hidden = folder(tmp_path, "hidden", {"lab2_ik_three_command/lab.toml": RUSHED_LAB2.replace('"empty"', '"wide.toml"'),
                                         "lab2_ik_three_command/wide.toml": SLOT.replace("0.8, 0.5]", "2.0, 2.0]")})
    assert with_hidden(load_lab(2), hidden).course_set("rushed").runs[0].world.name == "slot"
    (hidden / "lab2_ik_three_command" / "wide.toml").unlink()
    with pytest.raises(SpecError, match=r"wide\.toml \(paths are relative to the spec's folder\)"):
        with_hidden(load_lab(2), hidden)


def test_an_unsolvable_course_is_refused_by_validate_and_by_grading(tmp_path):
    import json

    hidden = folder(tmp_path, "hidden", {"walled.toml": WALLED})
    validate = sandbox_cli("lab", "validate", "4", "--hidden", str(hidden))
    assert validate.returncode == 3 and "walled" in validate.stdout and "no path" in validate.stdout, validate.stdout
    out = tmp_path / "results.json"
    run = sandbox_cli("grade", "4", str(load_lab(4).solution_path), "--hidden", str(hidden), "--no-figures",
                      "--gradescope", "--out", str(out))
    assert run.returncode == 3, run.stdout + run.stderr
    line = run.stderr.strip()
    assert line.count("\n") == 0 and "'walled'" in line and "no student could" in line
    results = json.loads(out.read_text())
    assert results["score"] == 0 and "no fault of yours" in results["output"]
    assert [t["visibility"] for t in results["tests"]] == ["hidden"] and "walled" in results["tests"][0]["output"]
    check = sandbox_cli("lab", "check", "4", "--hidden-dir", str(hidden))
    assert check.returncode == 3 and "'walled'" in check.stderr


# --- --robot --------------------------------------------------------------------------------------


def test_robot_fits_the_course_the_same_way_on_run_check_and_grade(tmp_path):
    import json

    import dataclasses

    from sandbox.geometry import Pose
    from sandbox.labs import fit_lab
    from sandbox.world import load_world

    # robot = "sparki" in lab 3's spec fits its course as --robot does (one function)
    spec_fitted = load_lab(3).course_set("poses").runs[4]  # { robot = "sparki", start = [0.8, 0.8, 0.0], … }
    placed = dataclasses.replace(load_world("empty"), start=Pose(0.8, 0.8, 0.0), goal=Pose(1.1, 1.05, -1.0))
    assert spec_fitted.world == placed.fitted_to("sparki")
    assert spec_fitted.robot.name == "sparki" and spec_fitted.world.scale > 1
    assert load_lab(3).course_set("poses").time_limit_for(spec_fitted) > 60.0
    fitted = fit_lab(load_lab(3), "sparki").course_set("poses").runs[0]
    assert fitted.world == load_lab(3).course_set("poses").runs[0].world.fitted_to("sparki")

    run = sandbox_cli("lab", "run", "3", "--robot", "sparki")
    assert run.returncode == 0 and ", sparki, " in run.stdout and "reached the goal" in run.stdout, run.stderr
    check = sandbox_cli("lab", "check", "1", "--robot", "sparki", "--json")  # lab 1: short open-loop runs
    assert check.returncode == 0, check.stdout + check.stderr
    robots = {r["robot"] for t in json.loads(check.stdout)["tests"] for r in t["runs"]}
    assert robots == {"sparki"}
    grade = sandbox_cli("grade", "1", str(load_lab(1).solution_path), "--robot", "turtlebot3", "--no-figures",
                        "--json", str(tmp_path / "r.json"))
    assert grade.returncode == 0, grade.stdout + grade.stderr
    record = json.loads((tmp_path / "r.json").read_text())
    assert {r["robot"] for t in record["tests"] for r in t["runs"]} == {"turtlebot3-burger"}


# --- one loader -------------------------------------------------------------------------------------


def test_lab_check_and_grade_load_a_file_the_same_way(tmp_path):
    from sandbox.grading.checks import run_checks
    from sandbox.grading.grade import grade_submission

    files = {"broken.py": "def forward_kinematics(a, b, r, d)\n    return 0\n",
             "raises.py": "import math\nSPEED = math.sqrt(-1)\n",
             "uses_sandbox.py": "import sandbox.sim\n\ndef forward_kinematics(a, b, r, d):\n    return [0, 0, 0]\n"}
    for name, text in files.items():
        (tmp_path / name).write_text(text)
        checked = run_checks(1, tmp_path / name).load_error
        graded = grade_submission(1, tmp_path / name)["load_error"]
        assert checked and checked == graded, (name, checked, graded)
    assert "No module named 'sandbox'" in checked
