"""The realistic submission corpus: every expected mistake named (and nothing else), from evidence.

Closed-loop files run on the lab's public course set (lab 3: five poses; lab 4: the three
obstacle courses) once per module; the diagnosis reads those runs and probes fresh controllers.
"""

from pathlib import Path

import pytest
from submission_corpus import CLOSED_LOOP, FUNCTIONS

from sandbox.grading.checks import InProcessSubmission, run_checks
from sandbox.grading.diagnosis import NAMES, diagnose
from sandbox.labs import load_lab, run_course

CORPUS = Path(__file__).resolve().parent / "corpus"
MISTAKES = Path(__file__).resolve().parent / "mistakes"
COURSES = {3: "poses", 4: "courses"}


def _diagnosed(path: Path, number: int):
    lab = load_lab(number)
    course_set = lab.course_set(COURSES[number])
    submission = InProcessSubmission(path)
    runs = [run_course(lab, course_set, course, submission, strict=False) for course in course_set.runs]
    tolerance = course_set.tolerances_for(course_set.runs[0])[0]
    return runs, diagnose(submission, course_set.entry, course_set.kind, course_set.runs[0].robot, runs, tolerance)


@pytest.fixture(scope="module")
def diagnosed():
    cache: dict[str, tuple] = {}

    def get(number: int, name: str, folder: Path = CORPUS):
        if name not in cache:
            cache[name] = _diagnosed(folder / f"{name}.py", number)
        return cache[name]
    return get


def test_every_corpus_file_is_listed_once():
    listed = [name for _, name, _, _ in CLOSED_LOOP] + [name for _, name, _ in FUNCTIONS]
    assert sorted(listed) == sorted(p.stem for p in CORPUS.glob("*.py"))
    for number in (3, 4):
        assert sum(1 for lab, *_ in CLOSED_LOOP if lab == number) >= 8
    assert {m for _, _, mistakes, _ in CLOSED_LOOP for m in mistakes} == set(NAMES) - {"left_right", "no_scaling"}


@pytest.mark.parametrize("number, name, mistakes, rank", CLOSED_LOOP, ids=[c[1] for c in CLOSED_LOOP])
def test_the_diagnosis_names_exactly_the_mistakes_made(diagnosed, number, name, mistakes, rank):
    runs, found = diagnosed(number, name)
    assert tuple(d.name for d in found) == tuple(m for m in NAMES if m in mistakes), \
        "\n".join(f"{d.name}: {d.evidence}" for d in found)
    for d in found:
        assert d.evidence and d.fix and d.mistake
        assert d.fix in d.hint and d.evidence in d.hint


@pytest.mark.parametrize("number", [3, 4])
def test_the_reference_gets_no_diagnosis(diagnosed, number):
    runs, found = diagnosed(number, "solution", load_lab(number).directory)
    assert all(run.result.reached for run in runs) and found == ()


def test_the_diagnosis_is_deterministic(diagnosed):
    first = diagnosed(3, "lab3_rocking")[1]
    again = _diagnosed(CORPUS / "lab3_rocking.py", 3)[1]
    assert first == again


@pytest.mark.parametrize("name", ["lab3_raises", "lab3_bad_output"])
def test_a_controller_that_fails_gets_no_invented_diagnosis(diagnosed, name):
    runs, found = diagnosed(3, name, MISTAKES)
    assert all(run.error for run in runs) and found == ()


@pytest.mark.parametrize("number, name, expected", FUNCTIONS, ids=[c[1] for c in FUNCTIONS])
def test_function_labs_name_each_mistake_on_its_test(number, name, expected):
    report = run_checks(number, CORPUS / f"{name}.py")
    for result in report.tests:
        if result.check != "function":
            continue
        if result.name in expected:
            assert not result.passed and result.mistakes[:1] == (expected[result.name],), result.feedback
            assert f"recognised mistake: {expected[result.name]}" in result.feedback
        else:
            assert result.passed, result.feedback
