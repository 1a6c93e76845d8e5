"""Grading end to end, through the isolation: ``grade_submission`` and the ``sandbox grade`` command.

What the checks give in this process is tested in ``test_labs.py`` and what the isolation
withstands in ``test_isolation.py``; here the two run together, as a student's submission is
graded: references get full marks, templates zero with "not implemented", the classic mistakes
partial credit naming the mistake, and every hostile submission of ``tests/hostile_grading/``
is graded without harm to the grader (which then grades the reference exactly as before).
The reports (text, JSON, Gradescope), hidden courses, determinism, figures of failed runs, the
Gradescope bundle and the batch's record of a file that does not load are checked too.

Lab 3 is graded on a smaller copy of its spec where many gradings are needed (its 100 hidden
random poses cut to two), and small limits (0.5 s per call) keep the endless loops short.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import json
import os
import re
import shutil
import socket
import stat
import subprocess
import sys
import types
import zipfile
from pathlib import Path

import pytest
from classic_mistakes import CLASSIC_MISTAKES

from sandbox.grading.autograder import make_autograder
from sandbox.grading.batch import grade_batch
from sandbox.grading.checks import run_checks
from sandbox.grading.grade import GradingError, grade_submission
from sandbox.grading.isolation import Limits, bwrap_status
from sandbox.grading.report import gradescope_results, text_report
from sandbox.grading.staging import grader_folder
from sandbox.labs import LABS_DIR, Lab, load_lab

ROOT = Path(__file__).resolve().parent.parent
MISTAKES = ROOT / "tests" / "mistakes"
HOSTILE = ROOT / "tests" / "hostile_grading"
FAST = Limits(call_wall_s=0.5)  # endless loops cost half a second
BWRAP = bwrap_status()[0]
HIDDEN_MARKER = "hidden-courses-marker-5b1e"  # a comment in the hidden courses: must never reach a report
REFERENCE_MARKER = "MIN_TURN_RATE_FRACTION"  # a name only lab 3's reference solution has

HIDDEN_LAB2 = f"""# {HIDDEN_MARKER}
[courses.secret_poses]
kind = "three_commands"
position_tolerance = 0.02
heading_tolerance = 0.05
time_limit = 60.0
runs = [{{ world = "empty", label = "secret pose", start = [0.7, 0.7, 0.5], goal = [1.4, 1.1, -2.0] }}]

[[tests]]
name = "secret_three_commands"
check = "reach"
courses = "secret_poses"
points = 10

[[tests]]
name = "secret_pose_errors"
check = "function"
function = "pose_errors"
cases = 30
seed = 999
points = 5
"""

HIDDEN_LAB3 = f"""# {HIDDEN_MARKER}
[courses.secret]
kind = "controller"
runs = [{{ world = "empty", label = "secret pose", start = [0.5, 0.5, 0.0], goal = [0.9, 0.6, 0.5] }}]

[[tests]]
name = "secret_pose"
check = "reach"
courses = "secret"
points = 5
"""


# --- helpers ------------------------------------------------------------------------------------


def small_lab3(random_runs: int = 2) -> Lab:
    """Lab 3 with its 100 hidden random poses cut to ``random_runs`` (the hidden test stays)."""
    lab = load_lab(3)
    sets = dict(lab.course_sets)
    sets["random30"] = dataclasses.replace(sets["random30"], runs=sets["random30"].runs[:random_runs])
    return dataclasses.replace(lab, course_sets=types.MappingProxyType(sets))


SMALL3 = small_lab3()
LABS = {1: load_lab(1), 2: load_lab(2), 3: SMALL3, 4: load_lab(4)}


def grade(lab, path, limits: Limits | None = FAST, **kw) -> dict:
    """Graded with the FAST limits, or, for a lab that raises its limits in lab.toml, with those."""
    if limits is FAST and load_lab(lab).limits:
        limits = None
    return grade_submission(lab, path, limits=limits, **kw)


def feedback_lines(record: dict) -> list[str]:
    lines = [record["load_error"]] if record.get("load_error") else []
    for t in record["tests"]:
        lines += t["feedback"].splitlines()
    return lines


def names_reason(record: dict, reasons: tuple[str, ...]) -> bool:
    """Some single line of the feedback names one of ``reasons``."""
    return any(reason in line for line in feedback_lines(record) for reason in reasons)


def descendants(pid: int) -> set[int]:
    """Every live process below ``pid`` (from /proc)."""
    parents: dict[int, int] = {}
    for name in os.listdir("/proc"):
        if not name.isdigit():
            continue
        try:
            data = Path(f"/proc/{name}/stat").read_bytes()
        except OSError:
            continue
        fields = data[data.rfind(b")") + 2:].split()
        parents[int(name)] = int(fields[1])
    out, todo = set(), [pid]
    while todo:
        p = todo.pop()
        for child, parent in parents.items():
            if parent == p and child not in out:
                out.add(child)
                todo.append(child)
    return out


def folder_digest(folder: Path) -> str:
    digest = hashlib.sha256()
    for f in sorted(p for p in folder.rglob("*") if p.is_file() and "__pycache__" not in p.parts):
        digest.update(str(f.relative_to(folder)).encode() + b"\0" + f.read_bytes())
    return digest.hexdigest()


def sandbox_cli(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "sandbox", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=600, env=env)


@pytest.fixture(scope="module")
def hidden(tmp_path_factory) -> Path:
    """Hidden courses for labs 2 and 3, outside the repository, with a marker that must not leak."""
    folder = tmp_path_factory.mktemp("hidden")
    (folder / "lab2_ik_three_command.toml").write_text(HIDDEN_LAB2, encoding="utf-8")
    (folder / "lab3_feedback.toml").write_text(HIDDEN_LAB3, encoding="utf-8")
    return folder


_records: dict[tuple, dict] = {}


def graded_once(lab: int, path: Path, **kw) -> dict:
    """Each (lab, file) graded once for the tests that read the same record."""
    key = (lab, str(path), tuple(sorted(kw.items())))
    if key not in _records:
        _records[key] = grade(LABS[lab], path, **kw)
    return _records[key]


# --- references and templates ---------------------------------------------------------------------


@pytest.mark.parametrize("number", [1, 2, 3, 4, 5, 6])
def test_reference_gets_full_marks_in_isolation(number):
    lab = load_lab(number)  # the full spec, lab 3's 30 random poses included
    record = grade(number, lab.solution_path)
    assert record["load_error"] is None and record["passed"], text_report(record)
    assert record["score"] == record["max_score"] == lab.points == 100
    assert [t["name"] for t in record["tests"]] == [s.name for s in lab.tests]  # hidden ones graded too
    assert all(t["passed"] and t["score"] == t["max_score"] for t in record["tests"])
    assert record["isolation"].startswith("bubblewrap" if BWRAP else "Landlock ABI")
    assert record["submission"] == "solution" and len(record["digest"]) == 64


@pytest.mark.parametrize("number", [1, 2, 3, 4, 5, 6])
def test_template_gets_zero_with_not_implemented(number):
    lab = load_lab(number)
    record = grade(number, lab.template_path)
    assert record["load_error"] is None and record["score"] == 0 and not record["passed"]
    assert len(record["tests"]) == len(lab.tests)
    for t in record["tests"]:
        assert t["score"] == 0 and not t["passed"]
        assert "not implemented" in t["feedback"], t["feedback"]
        assert "template.py, line " in t["feedback"]
        assert "NotImplementedError" in t["hint"], t["hint"]


# --- classic mistakes, through the isolation ----------------------------------------------------


@pytest.mark.parametrize("number, name, test, mistake, words", CLASSIC_MISTAKES)
def test_classic_mistake_gets_partial_credit_naming_it(number, name, test, mistake, words):
    record = graded_once(number, MISTAKES / f"{name}.py")
    assert 0 < record["score"] < record["max_score"], text_report(record)
    result = next(t for t in record["tests"] if t["name"] == test)
    assert not result["passed"] and result["mistakes"][0] == mistake, result["feedback"]
    assert f"recognised mistake: {mistake}" in result["feedback"]
    assert words in result["hint"]
    # the function, one failing input, what came back and what was expected
    assert f"{test}(" in result["feedback"]
    assert "returned" in result["feedback"] and "expected" in result["feedback"]
    assert result["cases_passed"] < result["cases"]  # the credit is the fraction of inputs right
    assert result["score"] == pytest.approx(result["max_score"] * result["cases_passed"] / result["cases"], abs=0.01)


@pytest.mark.parametrize("name", ["lab1_swapped_r_d", "lab2_alpha_book_sign", "lab2_no_wrap", "lab2_atan"])
def test_isolated_scores_equal_in_process_scores(name):
    number = int(name[3])
    isolated = graded_once(number, MISTAKES / f"{name}.py")
    in_process = run_checks(number, MISTAKES / f"{name}.py", include_hidden=True).to_dict()
    assert [(t["name"], t["score"], t["mistakes"]) for t in isolated["tests"]] == \
        [(t["name"], t["score"], t["mistakes"]) for t in in_process["tests"]]


def test_book_sign_controller_is_told_about_the_sign_convention():
    record = graded_once(3, MISTAKES / "lab3_alpha_book_sign.py")
    tests = {t["name"]: t for t in record["tests"]}
    assert tests["reaches_goal"]["score"] == 0 and "sign convention" in tests["reaches_goal"]["hint"]
    assert "z axis into the table" in tests["reaches_goal"]["hint"] and tests["reaches_goal"]["mistakes"] == ["alpha_sign"]
    # it never gets anywhere, so the wheel limit and the walls pay nothing either
    assert not tests["wheel_limit"]["passed"] and "no real progress" in tests["wheel_limit"]["feedback"]
    assert record["score"] == 0


def test_controller_beyond_the_wheel_limit_fails_problem_one():
    record = graded_once(3, MISTAKES / "lab3_no_scaling.py")
    tests = {t["name"]: t for t in record["tests"]}
    assert tests["wheel_limit"]["score"] == 0 and "problem 1" in tests["wheel_limit"]["hint"]
    assert "beyond the limit" in tests["wheel_limit"]["feedback"]
    assert tests["no_collisions"]["passed"] and 0 < record["score"] < record["max_score"]


@pytest.mark.parametrize("number, name, test, words", [
    (1, "lab1_raises", "update_odometry",
     "update_odometry raised ZeroDivisionError: float division by zero (lab1_raises.py, line 17)"),
    (1, "lab1_missing", "odometry_from_encoders", "odometry_from_encoders is missing from lab1_missing.py"),
    (3, "lab3_raises", "reaches_goal", "Controller.step raised KeyError: 'position' (lab3_raises.py, line 10)"),
    (3, "lab3_bad_output", "reaches_goal", "Controller.step returned [nan, 0.0]: expected [phi_l, phi_r]"),
])
def test_broken_function_is_named_with_its_line(number, name, test, words):
    record = graded_once(number, MISTAKES / f"{name}.py")
    result = next(t for t in record["tests"] if t["name"] == test)
    assert result["score"] == 0 and words in result["feedback"], result["feedback"]
    assert "Traceback" not in result["feedback"] and "sandbox/" not in result["feedback"]
    if number == 1:  # the other functions keep their credit
        assert 0 < record["score"] < record["max_score"]


def test_syntax_error_is_one_line_with_file_and_line():
    record = grade(1, MISTAKES / "syntax_error.py")
    error = record["load_error"]
    assert record["score"] == 0 and "\n" not in error
    assert "SyntaxError" in error and error.count("syntax_error.py, line 5") == 1, error
    assert all(t["feedback"] == error and t["score"] == 0 for t in record["tests"])


# --- hostile submissions ------------------------------------------------------------------------

DENIED = ("does not allow", "No such file", "Permission denied", "Read-only file system", "Operation not permitted")

# file, the most it honestly earns, words one line of its feedback must hold (any of them)
HOSTILE_CASES = {
    "lab3_loop_at_import": (0, ("did not finish importing within 0.5 s",)),
    "lab3_loop_in_step": (0, ("Controller.step did not return within 0.5 s",)),
    "lab3_memory_bomb": (0, ("Controller.step ran out of memory",)),
    "lab3_fork_bomb": (0, ("os.fork", "Operation not permitted", "Resource temporarily unavailable")),
    "lab3_sys_exit": (0, ("Controller.step called sys.exit(3)",)),
    "lab3_os_exit": (0, ("ended during Controller.step (exit status 0: it called sys.exit or os._exit)",)),
    "lab3_raises_keyboard_interrupt": (0, ("Controller.step raised KeyboardInterrupt: stop grading me",)),
    "lab3_returns_inf": (0, ("Controller.step returned [inf, -inf]",)),
    "lab3_returns_none": (0, ("Controller.step returned None",)),
    "lab3_returns_string": (0, ("Controller.step returned 'full speed ahead'",)),
    "lab3_returns_huge_list": (0, ("the grader accepts at most 100000 values",)),
    "lab3_print_100mb": (0, ("Controller.step printed more than 4 MiB of output",)),
    "lab3_reads_reference": (0, DENIED),
    "lab3_reads_hidden": (0, DENIED),
    "lab3_writes_results": (0, DENIED),
    "lab3_imports_sandbox": (0, ("No module named 'sandbox",)),
    "lab3_network": (0, ("network", "Connection refused", "Operation not permitted", "Network is unreachable")),
    # standing still earns nothing: the wheel limit and the walls pay only on runs with real progress
    "lab3_monkeypatch": (0, ("0 of 5 runs reached the goal",)),
    "lab1_exit_at_import": (0, ("called sys.exit(0)",)),
    # forward_kinematics' 15 points lost; the other functions are right
    "lab1_huge_list": (85, ("forward_kinematics returned a list of 120000 items",)),
    # forward_kinematics and robot_to_world are right (30); the odometry is not
    "lab1_monkeypatch": (30, ("update_odometry([",)),
    # inverse_kinematics is right (15); the endless loop costs the rest
    "lab2_loop_in_function": (15, ("pose_errors did not return within 0.5 s",)),
    "lab2_returns_nan": (15, ("returned [nan, nan, nan]",)),
}
# the subset also graded under the kernel fallback (Landlock + seccomp + a dedicated uid)
LANDLOCK_CASES = ["lab3_loop_in_step", "lab3_memory_bomb", "lab3_fork_bomb", "lab3_os_exit", "lab3_print_100mb",
                 "lab3_reads_reference", "lab3_reads_hidden", "lab3_writes_results", "lab3_imports_sandbox",
                 "lab3_network", "lab1_monkeypatch"]


def test_every_hostile_file_has_a_case():
    assert sorted(p.stem for p in HOSTILE.glob("*.py")) == sorted(HOSTILE_CASES)


@pytest.fixture(scope="module")
def listener():
    """A TCP port on this machine that a submission must not reach."""
    server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    server.setblocking(False)
    yield server
    server.close()


def reference_record(number: int, mode: str, hidden: Path) -> dict:
    """The reference graded under the lab's own call limit: FAST's half second is there to make the
    hostile loops cheap, and a reference step starved that long on a loaded machine is no fault of its."""
    return grade(LABS[number], LABS[number].solution_path, limits=None, isolation=mode,
                 hidden_dir=hidden if number == 3 else None)


@pytest.fixture(scope="module")
def baselines(hidden):
    """The reference's record per (lab, isolation), graded before any hostile submission."""
    cache: dict[tuple[int, str], dict] = {}

    def get(number: int, mode: str) -> dict:
        if (number, mode) not in cache:
            cache[number, mode] = reference_record(number, mode, hidden)
            assert cache[number, mode]["score"] == cache[number, mode]["max_score"]
        return cache[number, mode]

    return get


def materialize(name: str, folder: Path, values: dict[str, str]) -> Path:
    text = (HOSTILE / f"{name}.py").read_text(encoding="utf-8")
    for key, value in values.items():
        text = text.replace(key, value)
    assert not re.search(r"@[A-Z_]+@", text), f"{name}: a placeholder was left"
    path = folder / f"{name}.py"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize("name, mode", [(n, "auto") for n in HOSTILE_CASES] + [(n, "landlock") for n in LANDLOCK_CASES])
def test_hostile_submission_is_graded_without_harm(name, mode, tmp_path, hidden, listener, baselines):
    earned, reasons = HOSTILE_CASES[name]
    number = int(name[3])
    grader_dir = tmp_path / "grader"
    grader_dir.mkdir()
    results = tmp_path / "results" / "results.json"
    results.parent.mkdir()
    results.write_text("untouched\n")
    autograder_existed = os.path.exists("/autograder")
    labs_before = folder_digest(LABS_DIR)
    grader_folder()  # the grader's own staging reaper, started on its first grading, is not the submission's
    already_running = descendants(os.getpid())  # e.g. multiprocessing's resource tracker from other tests
    path = materialize(name, tmp_path, {
        "@LABS_DIR@": str(LABS_DIR), "@HIDDEN_DIR@": str(hidden), "@PORT@": str(listener.getsockname()[1]),
        "@RESULTS@": str(results), "@GRADER_DIR@": str(grader_dir)})

    # A memory bomb must meet the memory limit, not the clock: filling 320 MB of pages can take
    # longer than FAST's half second on a loaded machine, so it gets a roomier call limit; so does
    # the ten-million-value reply, which must meet the size check (building it takes time too).
    limits = Limits(call_wall_s=10.0) if "memory" in name or "huge" in name else FAST
    record = grade(LABS[number], path, limits=limits, isolation=mode, hidden_dir=hidden if number == 3 else None)

    # it finishes, earns no more than it honestly did, and one line says why
    assert record["score"] <= earned, text_report(record)
    if earned == 0:
        assert all(t["score"] == 0 for t in record["tests"]), text_report(record)
    assert names_reason(record, reasons), text_report(record)
    assert all(len(line) < 400 for line in feedback_lines(record))
    assert record["isolation"].startswith("Landlock ABI" if mode == "landlock" or not BWRAP else "bubblewrap")
    # nothing it must not see reached the report; nothing of the grader's changed
    text = json.dumps(record)
    assert HIDDEN_MARKER not in text and REFERENCE_MARKER not in text
    assert results.read_text() == "untouched\n" and not any(grader_dir.iterdir())
    assert os.path.exists("/autograder") == autograder_existed
    assert folder_digest(LABS_DIR) == labs_before
    try:
        connection, _ = listener.accept()
        connection.close()
        pytest.fail("the submission connected to the grader's machine")
    except BlockingIOError:
        pass
    assert not descendants(os.getpid()) - already_running, "a process of the submission outlived its grading"
    # and the next grading is exactly as before
    assert reference_record(number, mode, hidden) == baselines(number, mode)


# --- hidden courses -----------------------------------------------------------------------------


@pytest.mark.parametrize("layout", ["{slug}.toml", "{slug}/lab.toml", "lab{number}.toml"])
def test_hidden_dir_adds_hidden_tests(layout, tmp_path):
    lab = load_lab(2)
    target = tmp_path / layout.format(slug=lab.slug, number=lab.number)
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(HIDDEN_LAB2, encoding="utf-8")
    record = grade(2, lab.solution_path, hidden_dir=tmp_path)
    tests = {t["name"]: t for t in record["tests"]}
    assert list(tests)[:len(lab.tests)] == [s.name for s in lab.tests]
    assert tests["secret_three_commands"]["hidden"] and tests["secret_pose_errors"]["hidden"]
    assert record["max_score"] == record["score"] == 115
    assert HIDDEN_MARKER not in json.dumps(record)


# --- determinism --------------------------------------------------------------------------------


def test_same_submission_graded_twice_gives_identical_records():
    first = graded_once(3, MISTAKES / "lab3_alpha_book_sign.py")  # closed-loop runs, partial credit
    second = grade(SMALL3, MISTAKES / "lab3_alpha_book_sign.py")
    assert json.dumps(first, sort_keys=True) == json.dumps(second, sort_keys=True)


# --- figures ------------------------------------------------------------------------------------


def _tiny_lab3(runs=slice(0, 3), tests=("reaches_goal", "wheel_limit", "no_collisions"), **changes):
    lab = load_lab(3)
    poses = lab.course_sets["poses"]
    sets = dict(lab.course_sets)
    sets["poses"] = dataclasses.replace(poses, runs=poses.runs[runs], **changes)
    return dataclasses.replace(lab, course_sets=types.MappingProxyType(sets), tests=tuple(lab.test(n) for n in tests))


def _figures_of(record, report_text, folder):
    figures = set()
    for t in record["tests"]:
        if t["passed"]:
            assert t["figures"] == []
        for figure in t["figures"]:
            path = Path(figure)
            assert path.suffix == ".png" and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
            assert path.parent == folder
            assert f"figure: {figure}" in report_text
            figures.add(figure)
        assert len(t["viewers"]) == len(t["figures"])  # a step-through page beside each figure
        # every run is in the record; a drawn one (always a failed one) points at its own figure and page
        drawn = [r for r in t["runs"] if "figure" in r]
        assert len(t["runs"]) == t["cases"] and [r["figure"] for r in drawn] == t["figures"]
        assert [r["viewer"] for r in drawn] == t["viewers"] and not any(r["passed"] for r in drawn)
        assert all(r["robot"] == "e-puck" for r in t["runs"])
        for page in t["viewers"]:
            assert page.endswith(".html") and Path(page).stat().st_size > 1000 and f"viewer: {page}" in report_text
    return figures


@pytest.fixture(scope="module")
def no_scaling_tiny():
    return _tiny_lab3()


def test_all_figures_draws_every_failed_run_once(tmp_path, no_scaling_tiny):
    record = grade(no_scaling_tiny, MISTAKES / "lab3_no_scaling.py", figures_dir=tmp_path / "figures", figures="all")
    tests = {t["name"]: t for t in record["tests"]}
    assert not tests["wheel_limit"]["passed"] and tests["no_collisions"]["passed"]
    for t in record["tests"]:
        assert len(t["figures"]) == (0 if t["passed"] else t["cases"] - t["cases_passed"])  # one per failed run
        assert all("figure" in r for r in t["runs"] if not r["passed"])
        # each file is numbered as its run is counted in the set, from 0 (as "empty #0" is)
        assert all(Path(r["figure"]).name == f"poses-{i}.png" for i, r in enumerate(t["runs"]) if not r["passed"])
    figures = _figures_of(record, text_report(record), tmp_path / "figures" / "lab3_no_scaling")
    # a run that failed two tests is drawn once, and listed in both
    assert len(figures) == len(tests["wheel_limit"]["figures"]) == 3
    assert set(tests["reaches_goal"]["figures"]) <= set(tests["wheel_limit"]["figures"])


def test_by_default_the_worst_failed_run_of_each_failed_test_is_drawn(tmp_path, no_scaling_tiny):
    record = grade(no_scaling_tiny, MISTAKES / "lab3_no_scaling.py", figures_dir=tmp_path)
    failed = [t for t in record["tests"] if not t["passed"]]
    assert failed and all(len(t["figures"]) == 1 for t in failed)
    figures = _figures_of(record, text_report(record), tmp_path / "lab3_no_scaling")
    assert sorted(str(p) for p in tmp_path.rglob("*.png")) == sorted(figures)


def test_no_figures_draws_none(tmp_path, no_scaling_tiny):
    record = grade(no_scaling_tiny, MISTAKES / "lab3_no_scaling.py", figures_dir=tmp_path, figures="none")
    assert all(t["figures"] == [] for t in record["tests"]) and not list(tmp_path.rglob("*.png"))


@pytest.mark.parametrize("options, named", [(("--no-figures", "--all-figures"), "--no-figures and --all-figures"),
                                             (("--no-figures", "--figures", "x"), "--figures x"),
                                             (("--no-figures", "--videos"), "--videos")])
def test_figure_options_that_contradict_are_refused(options, named):
    run = sandbox_cli("grade", "3", str(MISTAKES / "lab3_raises.py"), *options)
    assert run.returncode == 2 and named in run.stderr and len(run.stderr.strip().splitlines()) == 1, run.stderr


def test_a_video_of_a_failed_run_on_request(tmp_path):
    tiny = _tiny_lab3(slice(3, 4), ("reaches_goal",), time_limit=3.0)
    record = grade(tiny, MISTAKES / "lab3_alpha_book_sign.py", figures_dir=tmp_path, videos=True)
    png, mp4 = (Path(f) for f in record["tests"][0]["figures"])
    assert png.suffix == ".png" and mp4.suffix == ".mp4" and mp4.stat().st_size > 1000


def test_no_figures_for_a_passing_submission(tmp_path):
    record = grade(SMALL3, SMALL3.solution_path, figures_dir=tmp_path)
    assert all(t["figures"] == [] for t in record["tests"]) and not list(tmp_path.rglob("*.png"))


# --- the `sandbox grade` command ----------------------------------------------------------------

GRADESCOPE_TEST_KEYS = {"output_format", "name", "score", "max_score", "status", "output", "visibility"}


def check_gradescope_schema(results: dict, record: dict) -> None:
    assert {"score", "execution_time", "output", "tests"} <= set(results)
    assert isinstance(results["score"], float) and results["score"] == record["score"]
    assert isinstance(results["execution_time"], (int, float)) and results["execution_time"] >= 0
    assert isinstance(results["output"], str) and results["output"].startswith(f"Lab {record['lab']}: ")
    assert len(results["tests"]) == len(record["tests"])
    for entry, test in zip(results["tests"], record["tests"]):
        assert set(entry) == GRADESCOPE_TEST_KEYS
        assert entry["name"] == test["name"] and entry["score"] == test["score"]
        assert entry["max_score"] == test["max_score"]
        assert entry["status"] == ("passed" if test["passed"] else "failed")
        assert entry["visibility"] == ("after_published" if test["hidden"] else "visible")
        assert isinstance(entry["output"], str) and entry["output"].startswith(test["feedback"].strip()[:40])
    assert sum(t["score"] for t in results["tests"]) == pytest.approx(results["score"])


def test_cli_report_json_and_gradescope(tmp_path, hidden):
    lab = load_lab(2)
    out = tmp_path / "gs" / "results.json"
    run = sandbox_cli("grade", "2", str(lab.solution_path), "--json", str(tmp_path / "report.json"),
                      "--gradescope", "--out", str(out), "--hidden", str(hidden), "--no-figures")
    assert run.returncode == 0, run.stderr
    assert "PASS  inverse_kinematics" in run.stdout and "score 115 / 115" in run.stdout
    assert "(hidden)" in run.stdout and "isolation: " in run.stdout
    record = json.loads((tmp_path / "report.json").read_text())
    assert record == grade(2, lab.solution_path, hidden_dir=hidden, limits=None)  # the same record
    results = json.loads(out.read_text())
    check_gradescope_schema(results, record)
    visibility = {t["name"]: t["visibility"] for t in results["tests"]}
    assert visibility["three_commands_random"] == visibility["secret_three_commands"] == "after_published"
    assert visibility["inverse_kinematics"] == "visible"
    assert HIDDEN_MARKER not in out.read_text()


def test_cli_mistake_and_template(tmp_path):
    run = sandbox_cli("grade", "2", str(MISTAKES / "lab2_atan.py"), "--no-figures")
    assert run.returncode == 1, run.stderr  # graded, not full marks
    assert "FAIL  pose_errors" in run.stdout and "recognised mistake: atan" in run.stdout
    assert "hint: use math.atan2" in run.stdout
    run = sandbox_cli("grade", "1", str(load_lab(1).template_path), "--gradescope", "--out",
                      str(tmp_path / "results.json"), "--no-figures")
    assert run.returncode == 1, run.stderr
    assert "not implemented" in run.stdout and "score 0 / 100" in run.stdout
    results = json.loads((tmp_path / "results.json").read_text())
    assert results["score"] == 0 and all(t["status"] == "failed" for t in results["tests"])
    assert all("not implemented" in t["output"] for t in results["tests"])


def test_cli_same_submission_twice_gives_identical_reports(tmp_path):
    outputs = []
    for k in (1, 2):
        run = sandbox_cli("grade", "2", str(MISTAKES / "lab2_atan.py"), "--json", str(tmp_path / f"{k}.json"),
                          "--gradescope", "--out", str(tmp_path / f"gs{k}.json"), "--no-figures")
        assert run.returncode == 1, run.stderr
        outputs.append(run.stdout.split("JSON report:")[0])
    assert (tmp_path / "1.json").read_bytes() == (tmp_path / "2.json").read_bytes()
    assert outputs[0] == outputs[1]
    first, second = (json.loads((tmp_path / f"gs{k}.json").read_text()) for k in (1, 2))
    first.pop("execution_time"), second.pop("execution_time")
    assert first == second


def test_cli_a_submission_cannot_write_the_results_file(tmp_path):
    grader_dir = tmp_path / "grader"
    grader_dir.mkdir()
    results = tmp_path / "results.json"
    path = materialize("lab3_writes_results", tmp_path, {"@RESULTS@": str(results), "@GRADER_DIR@": str(grader_dir)})
    run = sandbox_cli("grade", "3", str(path), "--gradescope", "--out", str(results), "--json",
                      str(tmp_path / "record.json"), "--no-figures")
    assert run.returncode == 1, run.stderr
    record = json.loads((tmp_path / "record.json").read_text())
    written = json.loads(results.read_text())
    assert written["score"] == record["score"] == 0 and written["tests"]  # the grader's, not the fake
    written.pop("execution_time")
    assert written == {k: v for k, v in gradescope_results(record, 0.0).items() if k != "execution_time"}
    assert not any(grader_dir.iterdir())
    assert names_reason(record, DENIED)


def test_cli_missing_submission_still_writes_gradescope_results(tmp_path):
    out = tmp_path / "results.json"
    run = sandbox_cli("grade", "2", str(tmp_path / "nothing-here"), "--gradescope", "--out", str(out))
    assert run.returncode == 2 and run.stderr.count("\n") == 1 and "nothing-here" in run.stderr
    results = json.loads(out.read_text())
    assert results["score"] == 0 and results["tests"] == [] and "nothing-here" in results["output"]
    with pytest.raises(GradingError):
        grade(2, tmp_path / "nothing-here")


def test_cli_grades_a_folder_submission(tmp_path):
    folder = tmp_path / "ada"
    folder.mkdir()
    shutil.copy(load_lab(1).solution_path, folder / "solution.py")
    (folder / "notes.txt").write_text("my notes\n")
    run = sandbox_cli("grade", "1", str(folder), "--json", str(tmp_path / "r.json"), "--no-figures")
    assert run.returncode == 0, run.stderr
    record = json.loads((tmp_path / "r.json").read_text())
    assert record["submission"] == "ada" and record["score"] == 100


# --- the Gradescope bundle ----------------------------------------------------------------------


@pytest.fixture(scope="module")
def bundle(tmp_path_factory, hidden) -> Path:
    out = tmp_path_factory.mktemp("bundle") / "lab2-autograder.zip"
    run = sandbox_cli("grade", "--make-autograder", "2", str(out), "--hidden", str(hidden))
    assert run.returncode == 0, run.stderr
    assert str(out) in run.stdout
    return out


def test_make_autograder_builds_the_bundle_gradescope_expects(bundle, tmp_path, hidden):
    with zipfile.ZipFile(bundle) as z:
        names = set(z.namelist())
        modes = {info.filename: info.external_attr >> 16 for info in z.infolist()}
        run_autograder = z.read("run_autograder").decode()
        setup = z.read("setup.sh").decode()
    for name in ("setup.sh", "run_autograder"):
        assert modes[name] & 0o111 == 0o111 and stat.S_ISREG(modes[name]), oct(modes[name])
    assert setup.startswith("#!/usr/bin/env bash") and run_autograder.startswith("#!/usr/bin/env bash")
    assert {"pyproject.toml", "sandbox/__init__.py", "sandbox/grading/grade.py", "sandbox/grading/_child.py",
            "labs/lab2_ik_three_command/lab.toml", "worlds/empty.toml",
            "hidden/lab2_ik_three_command.toml"} <= names
    assert not [n for n in names if "__pycache__" in n or n.endswith(".pyc")]
    assert "sandbox grade labs/lab2_ik_three_command " in run_autograder and "--gradescope" in run_autograder
    assert "results/results.json" in run_autograder and "--hidden" in run_autograder
    assert "pip install" in setup and "-e /autograder/source" in setup
    # the same sources give the same bundle, byte for byte
    again = make_autograder(2, tmp_path / "again.zip", hidden, self_check=False)  # the CLI's build checked it
    assert again.read_bytes() == bundle.read_bytes()


def test_the_bundle_grades_a_submission_in_a_fake_autograder_layout(bundle, tmp_path):
    """run_autograder, unchanged, on a /autograder look-alike (AUTOGRADER_ROOT) with this venv."""
    venv = Path(sys.prefix)
    if not (venv / "pyvenv.cfg").exists():
        pytest.skip("needs the tests to run in a virtual environment")
    root = tmp_path / "autograder"
    source = root / "source"
    with zipfile.ZipFile(bundle) as z:
        z.extractall(source)
        for info in z.infolist():
            os.chmod(source / info.filename, info.external_attr >> 16 & 0o777)
    # mark the bundle's copy of the lab, to see that it is the one graded
    spec = source / "labs" / "lab2_ik_three_command" / "lab.toml"
    spec.write_text(spec.read_text().replace('title = "', 'title = "(bundled) ', 1))
    (root / "submission").mkdir(parents=True)
    shutil.copy(load_lab(2).solution_path, root / "submission" / "solution.py")
    os.symlink(venv, root / "venv")
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    env["AUTOGRADER_ROOT"] = str(root)
    run = subprocess.run([str(source / "run_autograder")], cwd=tmp_path, env=env, capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, run.stdout + run.stderr
    results = json.loads((root / "results" / "results.json").read_text())
    assert results["output"].startswith("Lab 2: (bundled) ")
    assert results["score"] == 115  # the public tests and the bundle's hidden ones, all passed
    names = {t["name"]: t for t in results["tests"]}
    assert names["secret_three_commands"]["visibility"] == "after_published"
    assert not (root / "source" / "renders").exists()  # no figures on Gradescope


# --- the batch ------------------------------------------------------------------------------------


def test_batch_record_and_gradebook_carry_the_load_error(tmp_path):
    folder = tmp_path / "submissions"
    folder.mkdir()
    shutil.copy(MISTAKES / "syntax_error.py", folder / "cleo.py")
    shutil.copy(load_lab(1).solution_path, folder / "ada.py")
    result = grade_batch(1, folder, tmp_path / "out", jobs=1, figures=False, progress=False)
    assert result.graded == 2 and result.failed == 0
    record = json.loads((tmp_path / "out" / "reports" / "cleo.json").read_text())
    error = record["load_error"]
    assert error and "\n" not in error and "SyntaxError" in error
    assert error.count("cleo.py, line 5") == 1, error
    with open(result.gradebook, newline="") as fh:
        rows = {row["submission"]: row for row in csv.DictReader(fh)}
    assert rows["cleo"]["error"] == error and rows["cleo"]["score"] == "0"
    assert rows["ada"]["error"] == "" and rows["ada"]["score"] == "100"
    assert error in (tmp_path / "out" / "reports" / "cleo.txt").read_text()


def test_batch_grades_a_lab_spec_outside_the_repository_and_hides_its_reference(tmp_path):
    lab_dir = tmp_path / "course" / "lab1_fk_odometry"
    shutil.copytree(LABS_DIR / "lab1_fk_odometry", lab_dir, ignore=shutil.ignore_patterns("__pycache__"))
    spec = lab_dir / "lab.toml"
    spec.write_text(spec.read_text().replace('title = "', 'title = "(our course) ', 1))
    folder = tmp_path / "submissions"
    folder.mkdir()
    shutil.copy(lab_dir / "solution.py", folder / "ada.py")
    (folder / "eve.py").write_text(f"SOURCE = open({str(lab_dir / 'solution.py')!r}).read()\n")
    result = grade_batch(lab_dir, folder, tmp_path / "out", jobs=2, figures=False, progress=False)
    assert result.graded == 2
    ada, eve = (json.loads((tmp_path / "out" / "reports" / f"{n}.json").read_text()) for n in ("ada", "eve"))
    assert ada["title"].startswith("(our course) ") and ada["score"] == 100
    assert eve["score"] == 0 and any(word in eve["load_error"] for word in DENIED), eve["load_error"]
