"""The realistic submission corpus graded like a TA would: every expected mistake named (and
nothing else), every score in its band, the ranking right, a robot that does not move at 0.

Each file is checked once per module on the lab's public tests (`sandbox lab check`: lab 3's five
poses, lab 4's three obstacle courses and the doorway); the tests below read those reports.
"""

import json
from pathlib import Path

import pytest
from submission_corpus import CLOSED_LOOP, FUNCTIONS

from sandbox.grading.checks import run_checks
from sandbox.grading.diagnosis import DIAGNOSED_KINDS, NAMES, diagnose
from sandbox.labs import InProcessSubmission, load_lab

CORPUS = Path(__file__).resolve().parent / "corpus"
MISTAKES = Path(__file__).resolve().parent / "mistakes"
IDS = [c[1] for c in CLOSED_LOOP]


@pytest.fixture(scope="module")
def reports():
    cache: dict[Path, object] = {}

    def get(number: int, path: Path):
        if path not in cache:
            cache[path] = run_checks(number, path)
        return cache[path]
    return get


def corpus(number: int, name: str) -> Path:
    return load_lab(number).solution_path if name == "reference" else CORPUS / f"{name}.py"


def named(report) -> tuple[str, ...]:
    """Every mistake the report names, in the catalogue's order."""
    found = {m for t in report.tests for m in t.mistakes}
    return tuple(m for m in NAMES if m in found)


def test_every_corpus_file_is_listed_once():
    listed = [c[1] for c in CLOSED_LOOP] + [c[1] for c in FUNCTIONS]
    assert sorted(listed) == sorted(p.stem for p in CORPUS.glob("*.py"))
    for number in (3, 4):
        assert sum(1 for c in CLOSED_LOOP if c[0] == number) >= 8
    # every diagnosis the lab texts promise has a submission that shows it
    assert {m for c in CLOSED_LOOP for m in c[2]} == set(NAMES) - {"left_right", "no_scaling"}


@pytest.mark.parametrize("number, name, mistakes, rank, band", CLOSED_LOOP, ids=IDS)
def test_the_report_names_exactly_the_mistakes_made_and_scores_in_band(reports, number, name, mistakes, rank, band):
    report = reports(number, corpus(number, name))
    assert named(report) == tuple(m for m in NAMES if m in mistakes), report.summary()
    assert band[0] <= report.score <= band[1], report.summary()
    for test in report.tests:
        if test.mistakes:  # the hint leads with the first mistake named: what showed it, and the fix
            assert not test.passed or test.score < test.max_score
            assert "recognised mistake: " + ", ".join(test.mistakes) in test.feedback
            assert test.hint and test.hint.count(" — ") >= 1


@pytest.mark.parametrize("number, name, mistakes, rank, band", CLOSED_LOOP, ids=IDS)
def test_the_diagnosis_itself_holds_exactly_those_mistakes(reports, number, name, mistakes, rank, band):
    """Named in the report or not (a test that passed names nothing), the diagnosis of the whole
    submission finds these mistakes and no others — each with evidence and the lecture's fix."""
    report = reports(number, corpus(number, name))
    runs = list({id(run): run for t in report.tests for run in t.runs
                 if run.course_set.kind in DIAGNOSED_KINDS}.values())
    course_set = runs[0].course_set
    found = diagnose(InProcessSubmission(corpus(number, name)), course_set.entry, course_set.kind,
                     course_set.runs[0].robot, runs, course_set.tolerances_for(course_set.runs[0])[0])
    assert tuple(d.name for d in found) == tuple(m for m in NAMES if m in mistakes), \
        "\n".join(f"{d.name}: {d.evidence}" for d in found)
    for d in found:
        assert d.evidence and d.fix and d.mistake and d.evidence in d.hint and d.fix in d.hint


@pytest.mark.parametrize("number", [3, 4])
def test_the_ranking_is_a_ta_s(reports, number):
    """reference > good but slow (reaches, in more than twice the time) > position only >
    never gets anywhere (0); the reference gets every point."""
    score = {}
    for rank in ("good_but_slow", "position_only", "nowhere"):
        names = [c[1] for c in CLOSED_LOOP if c[0] == number and c[3] == rank]
        score[rank] = [reports(number, corpus(number, n)).score for n in names]
    reference = reports(number, corpus(number, "reference"))
    assert reference.score == reference.max_score and not named(reference)
    assert reference.score > max(score["good_but_slow"])
    assert min(score["good_but_slow"]) > max(score["position_only"])
    assert min(score["position_only"]) > max(score["nowhere"]) == 0
    slow = reports(number, corpus(number, next(c[1] for c in CLOSED_LOOP if c[0] == number and c[3] == "good_but_slow")))
    slow_runs, reference_runs = _reach_runs(slow), _reach_runs(reference)
    assert all(run.result.reached for run in slow_runs)
    assert sum(run.result.time for run in slow_runs) > 2 * sum(run.result.time for run in reference_runs)


def _reach_runs(report):
    return next(t for t in report.tests if t.check == "reach").runs


def test_wheel_limit_pays_a_clipping_controller_but_its_feedback_names_the_clipping(reports):
    """The test's rule is "never command beyond max_wheel_speed", which clipping keeps: full marks,
    yet the feedback says each wheel is clipped on its own and what that does to the turn."""
    report = reports(3, corpus(3, "lab3_clip_capped"))
    limit = next(t for t in report.tests if t.check == "wheel_limit")
    assert limit.score == limit.max_score and not limit.mistakes
    assert "noted, though it costs no points here: clipping — " in limit.feedback
    assert "φ̇_R/φ̇_L goes from" in limit.feedback
    reference = next(t for t in reports(3, corpus(3, "reference")).tests if t.check == "wheel_limit")
    assert "noted" not in reference.feedback


def test_a_failed_call_is_named_once_in_the_evidence():
    """An isolated submission's message says who raised; an in-process one starts with the exception."""
    from sandbox.grading.diagnosis import _failure
    isolated = "Controller.step raised ZeroDivisionError: float division by zero (atan.py, line 22)"
    assert _failure(isolated) == isolated
    assert _failure("ZeroDivisionError: float division by zero") == "step raised ZeroDivisionError: float division by zero"
    assert _failure("did not return two finite numbers") == "did not return two finite numbers"


@pytest.mark.parametrize("number, name", [(3, "lab3_never_moves"), (4, "lab4_never_moves"),
                                          (3, MISTAKES / "syntax_error.py")])
def test_a_robot_that_does_not_move_or_a_file_that_does_not_load_scores_zero_everywhere(reports, number, name):
    report = reports(number, name if isinstance(name, Path) else corpus(number, name))
    closed = [t for t in report.tests if t.check != "function"]
    assert closed and all(t.score == 0 for t in closed), report.summary()


def test_the_same_file_graded_twice_gives_the_same_report(reports):
    path = corpus(3, "lab3_rocking")
    first = json.dumps(reports(3, path).to_dict(), sort_keys=True)
    again = json.dumps(run_checks(3, path).to_dict(), sort_keys=True)
    assert first == again


@pytest.mark.parametrize("name", ["lab3_raises", "lab3_bad_output"])
def test_a_controller_that_fails_gets_no_invented_mistake(reports, name):
    report = reports(3, MISTAKES / f"{name}.py")
    assert report.score == 0 and not named(report)


@pytest.mark.parametrize("number, name, expected, band", FUNCTIONS, ids=[c[1] for c in FUNCTIONS])
def test_function_labs_name_each_mistake_on_its_test(reports, number, name, expected, band):
    report = reports(number, CORPUS / f"{name}.py")
    assert band[0] <= report.score <= band[1], report.summary()
    for result in report.tests:
        if result.check != "function":
            continue
        if result.name in expected:
            assert not result.passed and result.mistakes[:1] == (expected[result.name],), result.feedback
            assert f"recognised mistake: {expected[result.name]}" in result.feedback
        else:
            assert result.passed, result.feedback
