"""The labs: specs, reference solutions, templates, classic mistakes, messages and the CLI."""

import dataclasses
import io
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from classic_mistakes import CLASSIC_MISTAKES
from lab_reports import reference_report

from sandbox import labs
from sandbox.grading.checks import FUNCTION_CHECKS, InProcessSubmission, run_checks
from sandbox.grading.protocol import CallResult, describe_failure
from sandbox.labs import LabError, load_lab, load_solution, parse_lab
from sandbox.runner import GIVE_UP_AT_REST, RunResult

ROOT = Path(__file__).resolve().parent.parent
MISTAKES = Path(__file__).resolve().parent / "mistakes"
LAB_NUMBERS = (1, 2, 3, 4, 5, 6)


@pytest.fixture(scope="module")
def template_reports():
    return {n: run_checks(n, load_lab(n).template_path) for n in LAB_NUMBERS}


# --- specs ---------------------------------------------------------------------------------------


def test_six_labs_in_order():
    found = labs.list_labs()
    assert [lab.number for lab in found] == list(LAB_NUMBERS)
    assert [lab.slug for lab in found] == ["lab1_fk_odometry", "lab2_ik_three_command", "lab3_feedback",
                                           "lab4_waypoints", "lab5_obstacles", "lab6_shortest_paths"]
    for lab in found:
        for path in (lab.readme_path, lab.template_path, lab.solution_path):
            assert path.is_file(), path
        assert load_lab(lab.slug) == lab and load_lab(str(lab.number)) == lab and load_lab(lab.directory) == lab


@pytest.mark.parametrize("number", LAB_NUMBERS)
def test_readme_names_every_test_and_its_points(number):
    lab = load_lab(number)
    text = lab.readme()
    for spec in lab.tests:
        assert f"`{spec.name}`" in text, spec.name
        row = next(line for line in text.splitlines() if line.startswith(f"| `{spec.name}`"))
        assert row.rstrip().endswith(f"| {spec.points:g} |"), row
    for name in lab.functions + lab.classes:
        assert name in text
    assert "import" in text and "sandbox" in text  # the "do not import sandbox" rule


@pytest.mark.parametrize("number", LAB_NUMBERS)
def test_solutions_and_templates_are_standalone(number):
    lab = load_lab(number)
    for path in (lab.solution_path, lab.template_path):
        source = path.read_text(encoding="utf-8")
        assert "import sandbox" not in source and "from sandbox" not in source
        module = load_solution(path)
        for name in lab.functions + lab.classes:
            assert callable(getattr(module, name)), (path.name, name)


@pytest.mark.parametrize("text, field", [
    ("title = 'x'", "courses: missing; this field is required"),
    ("number = 'one'\ntitle = 'x'\nstudent = {}\ncourses = {}\ntests = []", "number: expected a whole number"),
    ("number = 1\ntitle = 'x'\nstudent = {}\ncourses = {}\ntests = []", "student: expected at least one of"),
    ("number = 1\ntitle = 'x'\nstudent = { functions = ['f'] }\ncourses = []\ntests = []", "courses: expected"),
    ("number = 1\ntitle = 'x'\nrobot = 'roomba'\nstudent = {}\ncourses = {}\ntests = []", "robot: "),
    ("number = 1\ntitle = [", "TOML: expected valid TOML"),
])
def test_spec_errors_are_one_line_naming_the_field(text, field):
    with pytest.raises(LabError) as info:
        parse_lab(text, ROOT / "labs" / "lab1_fk_odometry", source="bad.toml")
    message = str(info.value)
    assert "\n" not in message and message.startswith("bad.toml: ") and field in message


def _spec_with(replace_from: str, replace_to: str) -> str:
    text = (ROOT / "labs" / "lab3_feedback" / "lab.toml").read_text(encoding="utf-8")
    assert replace_from in text
    return text.replace(replace_from, replace_to, 1)


@pytest.mark.parametrize("old, new, expected", [
    ('check = "reach"', 'check = "reached"', "tests[0] 'reaches_goal'.check: expected one of function"),
    ('courses = "poses"\ndescription', 'courses = "nowhere"\ndescription', "tests[0] 'reaches_goal'.courses"),
    ("points = 40", "points = -1", "tests[0] 'reaches_goal'.points: expected a positive number"),
    ('kind = "controller"', 'kind = "joystick"', "courses.poses.kind: expected one of open_loop"),
    ('world = "empty", label = "across', 'world = "atlantis", label = "across', "courses.poses.runs[0].world"),
    ("goal = [1.7, 1.6, 1.5708]", "goal = [1.7, 1.6]", "courses.poses.runs[0].goal: expected [x, y, theta]"),
    ("goal = [1.7, 1.6, 1.5708]", "goal = [2.5, 1.6, 0.0]", "courses.poses.runs[0]: expected poses clear"),
    ("time_limit = 60.0           # [s]", "time_limit = 'long'", "courses.poses.time_limit"),
    ("hidden = true", "hidden = 'yes'", "hidden: expected true or false"),
])
def test_bad_lab3_spec_names_file_and_field(old, new, expected):
    with pytest.raises(LabError) as info:
        parse_lab(_spec_with(old, new), ROOT / "labs" / "lab3_feedback", source="lab3/lab.toml")
    assert str(info.value).startswith("lab3/lab.toml: ") and expected in str(info.value)
    assert "\n" not in str(info.value)


def test_unknown_lab_is_a_lab_error():
    with pytest.raises(LabError, match="unknown lab '9'"):
        load_lab(9)


def test_random_courses_are_seeded_and_inside_the_arena():
    lab = load_lab(3)
    runs = lab.course_set("random30").runs
    assert len(runs) == 30 and load_lab(3).course_set("random30").runs == runs
    for course in runs:
        for pose in (course.start, course.goal):
            assert 0.2 <= pose.x <= 1.8 and 0.2 <= pose.y <= 1.8 and -math.pi < pose.theta <= math.pi


# --- reference solutions and templates ---------------------------------------------------------


@pytest.mark.parametrize("number", LAB_NUMBERS)
def test_reference_solution_gets_full_marks_hidden_tests_included(number):
    report = reference_report(number)
    assert report.load_error is None
    assert report.passed, report.summary()
    assert report.score == report.max_score == load_lab(number).points == 100


@pytest.mark.parametrize("number", LAB_NUMBERS)
def test_template_fails_every_test_with_the_not_implemented_hint(template_reports, number):
    report = template_reports[number]
    assert report.load_error is None and report.score == 0 and not report.passed
    assert {t.name for t in report.tests} == {s.name for s in load_lab(number).tests if not s.hidden}
    for test in report.tests:
        assert not test.passed and test.score == 0
        assert "not implemented" in test.feedback, test.feedback
        assert "NotImplementedError" in test.hint, test.hint
        assert "template.py, line " in test.feedback


def test_lab_check_leaves_hidden_tests_out(template_reports):
    report = template_reports[3]
    assert "random_poses" not in {t.name for t in report.tests}
    assert [s.name for s in report.skipped_hidden] == ["random_poses"]
    assert "1 hidden test(s) worth 35 points" in report.summary()


def test_hidden_dir_adds_hidden_tests(tmp_path):
    (tmp_path / "lab3_feedback.toml").write_text(
        '[courses.extra]\nkind = "controller"\nruns = [{ world = "empty", start = [0.5, 0.5, 0.0], '
        'goal = [0.9, 0.6, 0.5] }]\n\n[[tests]]\nname = "extra_pose"\ncheck = "reach"\ncourses = "extra"\n'
        'points = 5\n', encoding="utf-8")
    lab = labs.with_hidden(load_lab(3), tmp_path)
    assert lab.test("extra_pose").hidden and lab.points == 105 and "extra" in lab.course_sets
    public = run_checks(3, load_lab(3).solution_path, hidden_dir=tmp_path)
    assert "extra_pose" in {s.name for s in public.skipped_hidden}
    only_extra = dataclasses.replace(lab, tests=(lab.test("extra_pose"),))  # skip the 30 random poses
    report = run_checks(only_extra, lab.solution_path, include_hidden=True)
    assert report.result("extra_pose").passed and report.max_score == 5


# --- classic mistakes -----------------------------------------------------------------------------


@pytest.mark.parametrize("number, name, test, mistake, words", CLASSIC_MISTAKES)
def test_mistake_gets_partial_credit_and_a_named_hint(number, name, test, mistake, words):
    report = run_checks(number, MISTAKES / f"{name}.py")
    assert 0 < report.score < report.max_score, report.summary()
    result = report.result(test)
    assert not result.passed
    assert result.mistakes[0] == mistake, result.feedback
    assert words in result.hint
    assert f"recognised mistake: {mistake}" in result.feedback
    assert "returned" in result.feedback and "expected" in result.feedback  # one failing input shown


def test_partial_credit_is_the_fraction_of_inputs():
    report = run_checks(2, MISTAKES / "lab2_no_wrap.py")
    result = report.result("pose_errors")
    assert 0 < result.cases_passed < result.cases == 200
    assert result.score == pytest.approx(25 * result.cases_passed / 200, abs=0.01)
    assert report.result("inverse_kinematics").passed and report.result("three_commands_physics").passed


def test_book_sign_controller_is_told_about_the_sign_convention():
    report = run_checks(3, MISTAKES / "lab3_alpha_book_sign.py")
    reach = report.result("reaches_goal")
    assert reach.score == 0 and "sign convention" in reach.hint and "z axis into the table" in reach.hint
    assert reach.mistakes == ("alpha_sign",)
    # it never gets anywhere, so the wheel limit and the walls pay nothing either
    limit = report.result("wheel_limit")
    assert not limit.passed and "no real progress" in limit.feedback and report.score == 0
    assert reach.runs and all(isinstance(run.result, RunResult) for run in reach.runs)  # kept for figures


def test_controller_beyond_the_wheel_limit_fails_problem_one():
    report = run_checks(3, MISTAKES / "lab3_no_scaling.py")
    limit = report.result("wheel_limit")
    assert limit.score == 0 and "scale *both* wheels" in limit.hint and "problem 1" in limit.hint
    assert "beyond the limit" in limit.feedback and "limit 6.28" in limit.feedback
    assert report.result("no_collisions").passed


def test_checks_are_deterministic():
    first = run_checks(2, MISTAKES / "lab2_atan.py").to_dict()
    second = run_checks(2, MISTAKES / "lab2_atan.py").to_dict()
    assert first == second
    json.dumps(first)  # JSON-able, for the grader


# --- messages for broken files ----------------------------------------------------------------


def test_syntax_error_names_file_and_line():
    with pytest.raises(LabError) as info:
        load_solution(MISTAKES / "syntax_error.py")
    assert str(info.value) == "syntax_error.py could not be compiled: SyntaxError: expected ':' (syntax_error.py, line 5)"
    report = run_checks(1, MISTAKES / "syntax_error.py")
    assert report.load_error == str(info.value) and report.score == 0
    assert all(t.feedback == report.load_error for t in report.tests)


def test_error_at_import_names_the_line(tmp_path):
    path = tmp_path / "solution.py"
    path.write_text("import math\n\nSPEED = math.sqrt(-1)\n", encoding="utf-8")
    with pytest.raises(LabError) as info:
        load_solution(path)
    assert str(info.value) == "importing solution.py raised ValueError: math domain error (solution.py, line 3)"


def test_raising_function_names_function_exception_and_line():
    report = run_checks(1, MISTAKES / "lab1_raises.py")
    result = report.result("update_odometry")
    assert result.score == 0
    assert "update_odometry raised ZeroDivisionError: float division by zero (lab1_raises.py, line 17)" in result.feedback
    assert "Traceback" not in result.feedback and "sandbox/" not in result.feedback
    assert report.result("forward_kinematics").passed and report.result("odometry_drive").passed
    assert "line 17" in report.result("euler_drive").feedback


def test_missing_function_is_named():
    report = run_checks(1, MISTAKES / "lab1_missing.py")
    result = report.result("odometry_from_encoders")
    assert result.feedback == "odometry_from_encoders is missing from lab1_missing.py"
    assert "odometry_from_encoders(pose, delta_ticks_l, delta_ticks_r, ticks_per_rev, r, d)" in result.hint
    assert report.result("euler_drive").passed


def test_controller_errors_name_the_method_and_line():
    raises = run_checks(3, MISTAKES / "lab3_raises.py").result("reaches_goal")
    assert "Controller.step raised KeyError: 'position' (lab3_raises.py, line 10)" in raises.feedback
    bad = run_checks(3, MISTAKES / "lab3_bad_output.py").result("reaches_goal")
    assert "Controller.step returned [nan, 0.0]: expected [phi_l, phi_r], two finite wheel speeds" in bad.feedback


def test_run_lab_raises_a_one_line_lab_error_for_student_failures():
    with pytest.raises(LabError) as info:
        labs.run_lab(3, load_lab(3).template_path)
    assert str(info.value) == ("Controller.step is not implemented yet: it raises NotImplementedError "
                               "(template.py, line 39)")


def test_describe_failure_names_the_inner_function():
    result = CallResult(False, None, "NotImplementedError: copy yours", "exception", 19, function="pose_errors")
    assert describe_failure("Controller.step", result, "template.py") == (
        "Controller.step is not implemented yet: it raises NotImplementedError (template.py, line 19, in pose_errors)")


# --- the in-process submission ---------------------------------------------------------------


def test_in_process_submission_behaves_like_an_isolated_one(tmp_path):
    path = tmp_path / "student.py"
    path.write_text(
        "import numpy as np\n"
        "def mutate(pose):\n    pose.append(99)\n    print('hello from the student')\n    return (np.float64(1.5), np.arange(2))\n"
        "def forever():\n    while True:\n        pass\n"
        "def odd():\n    return {1, 2}\n"
        "class Counter:\n    def __init__(self, start):\n        self.n = start\n"
        "    def step(self, obs):\n        self.n += 1\n        return self.n\n", encoding="utf-8")
    sub = InProcessSubmission(path, call_timeout=0.2)
    pose = [0.0, 0.0, 0.0]
    result = sub.call("mutate", pose)
    assert result.ok and result.value == [1.5, [0, 1]] and pose == [0.0, 0.0, 0.0]
    assert "hello from the student" in result.stdout_tail
    assert sub.call("forever").kind == "timeout"
    assert sub.call("odd").kind == "bad_output"
    missing = sub.call("nothing")
    assert missing.kind == "missing" and not sub.has("nothing")
    created = sub.create("Counter", 5)
    assert created.ok
    assert [sub.call_method(created.value, "step", {}).value for _ in range(2)] == [6, 7]
    assert sub.call_method(created.value, "jump").kind == "missing"


# --- running from Python -------------------------------------------------------------------------


def test_run_lab_from_python_gives_the_trajectory():
    result = labs.run_lab(3)
    assert isinstance(result, RunResult) and result.reached
    assert result.trajectory.pose.shape[1] == 3 and len(result.trajectory) > 10
    other = labs.run_lab(3, world="empty")
    assert other.reached and other.trajectory.meta["course"] == "empty"


def test_run_lab_course_keeps_estimates_commands_and_plan():
    drive = labs.run_lab_course(1)
    est = drive.estimates["odometry_from_encoders"]
    assert est.shape == drive.trajectory.pose.shape and np.all(np.isfinite(est))
    assert np.hypot(*(est[-1, :2] - drive.trajectory.pose[-1, :2])) < 0.005
    three = labs.run_lab_course(2)
    assert len(three.commands) == 3 and three.result.reached
    follow = labs.run_lab_course(4)
    assert follow.plan.solved and follow.waypoints[-1] == follow.course.goal
    assert follow.result.reached and follow.trajectory.meta["planned_length"] == follow.plan.length


def test_pose_is_withheld_after_the_first_tick_on_odometry_courses(tmp_path):
    path = tmp_path / "spy.py"
    path.write_text(
        "SEEN = []\nclass WaypointController:\n    def __init__(self, robot, waypoints):\n        pass\n"
        "    def step(self, obs):\n        SEEN.append(obs['pose'])\n        return [0.0, 0.0]\n", encoding="utf-8")
    sub = InProcessSubmission(path)
    lab = load_lab(4)
    course_set = lab.course_set("odometry")
    run = labs.run_course(lab, course_set, 0, sub, strict=False)
    seen = sub.module.SEEN
    assert seen[0] == list(course_set.runs[0].start) and all(p is None for p in seen[1:]) and len(seen) > 20
    # a robot at rest outside the goal is a decided run: it ends after GIVE_UP_AT_REST, not at the limit
    assert run.result.outcome == "stalled" and run.trajectory.duration == pytest.approx(GIVE_UP_AT_REST)


def test_on_tick_gets_rho_alpha_eta_and_wheel_speeds():
    ticks = []
    labs.run_lab(3, on_tick=ticks.append)
    first = ticks[0]
    assert first.tick == 1 and first.t == pytest.approx(0.05)
    assert first.rho == pytest.approx(1.0, abs=0.01) and first.alpha > 1.0  # goal to the left
    assert abs(first.requested[0]) > abs(first.applied[0])  # the motors are still speeding up
    assert not any(first.saturated)


def test_stepper_reads_lines_and_runs_to_the_end_at_eof():
    from sandbox.cli_lab import Stepper

    out = io.StringIO()
    stepper = Stepper("tick", stdin=io.StringIO("\n2\n"), out=out, interactive=False)
    result = labs.run_lab(3, on_tick=stepper)
    lines = out.getvalue().splitlines()
    assert result.reached
    assert [line.split()[1] for line in lines[:4]] == ["0.050", "0.100", "0.150", "0.200"]
    assert lines[4] == "(end of input: running to the end)" and len(lines) == 5
    assert "ρ" in lines[0] and "α" in lines[0] and "η" in lines[0] and "requested" in lines[0]


def test_stepper_by_waypoint_pauses_at_each_new_waypoint():
    from sandbox.cli_lab import Stepper

    out = io.StringIO()
    labs.run_lab(4, on_tick=Stepper("waypoint", stdin=io.StringIO("\n" * 100), out=out, interactive=False))
    numbers = [int(line.split("waypoint ")[1].split("/")[0]) for line in out.getvalue().splitlines()
               if "waypoint " in line]
    assert numbers == sorted(numbers) and numbers[0] == 1 and len(numbers) == len(set(numbers)) > 3


# --- the function checks themselves ---------------------------------------------------------


@pytest.mark.parametrize("name", sorted(FUNCTION_CHECKS))
def test_reference_functions_match_their_own_checks(name):
    check = FUNCTION_CHECKS[name]
    lab = next(lab for lab in labs.list_labs() if name in lab.functions)
    module = load_solution(lab.solution_path)
    rng = np.random.default_rng(5)
    look_alike = 0
    for _ in range(200):
        args = check.generate(rng)
        value = getattr(module, name)(*args)
        plain = json.loads(json.dumps(value))
        ok, expected = check.judge(args, plain)
        assert ok, (args, plain, expected)
        # a right answer can look like a mistake only in degenerate cases (θ = ±π: T = T⁻¹ on ẋ_R)
        look_alike += any(m.matches(args, plain) for m in check.mistakes)
    assert look_alike <= 10, (name, look_alike)


# --- the command line ------------------------------------------------------------------------------


def _sandbox(*args, stdin=""):
    return subprocess.run([sys.executable, "-m", "sandbox", "lab", *args], input=stdin, capture_output=True,
                          text=True, cwd=ROOT, timeout=120)


def test_cli_lab_run_3():
    done = _sandbox("run", "3")
    assert done.returncode == 0, done.stderr
    assert "reached" in done.stdout and "collisions       0" in done.stdout


def test_cli_lab_check_template_fails_with_hints():
    done = _sandbox("check", "3", "--solution", "labs/lab3_feedback/template.py")
    assert done.returncode == 1, done.stderr
    assert "FAIL  reaches_goal" in done.stdout and "not implemented" in done.stdout and "hint:" in done.stdout
    assert "Traceback" not in done.stdout + done.stderr


def test_cli_bad_input_exits_2_with_one_line():
    for args in (("run", "9"), ("run", "1", "--solution", "no/such/file.py")):
        done = _sandbox(*args)
        assert done.returncode == 2, (args, done.stdout, done.stderr)
        assert len(done.stderr.strip().splitlines()) == 1 and done.stderr.startswith(f"sandbox lab {args[0]}: ")
        assert "Traceback" not in done.stderr
    # a file that does not load is graded (0 points, the reason in the report): exit 1, as `grade`
    broken = _sandbox("check", "1", "--solution", "tests/mistakes/syntax_error.py")
    assert broken.returncode == 1 and "SyntaxError: expected ':' (syntax_error.py, line 5)" in broken.stdout, broken.stderr


def test_cli_list_show_and_step():
    listing = _sandbox("list")
    assert listing.returncode == 0 and listing.stdout.count("\n") == 6 and "lab6_shortest_paths" in listing.stdout
    show = _sandbox("show", "2")
    assert show.returncode == 0 and "sign-convention trap" in show.stdout and "three_commands_physics" in show.stdout
    step = _sandbox("run", "3", "--step", stdin="\n\nc\n")
    assert step.returncode == 0, step.stderr
    ticks = [line for line in step.stdout.splitlines() if line.startswith("t ")]
    assert len(ticks) == 3 and "requested" in ticks[0] and "reached" in step.stdout
    quit_ = _sandbox("run", "3", "--step", stdin="q\n")
    assert quit_.returncode == 0 and "stopped." in quit_.stdout
