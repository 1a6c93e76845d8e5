"""One exit contract for ``sandbox grade`` and ``sandbox lab check``: 0 every test passed; 1 graded,
not full marks (a file that does not load too); 2 the command could not run; 3 the instructor's
side is at fault. And the refusals around it: ``--gradescope`` outside Gradescope's layout, an
unreachable Dask scheduler, an autograder bundle that cannot grade its own reference."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest
from instructor_courses import RUSHED_LAB2, sandbox_cli

from sandbox.cli import main
from sandbox.grading.cli import gradescope_results_path
from sandbox.grading.grade import GradingError

ROOT = Path(__file__).resolve().parent.parent
MISTAKES = ROOT / "tests" / "mistakes"





def one_line(run: subprocess.CompletedProcess, command: str) -> str:
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"sandbox {command}: ") and "Traceback" not in run.stderr, run.stderr
    return lines[0]


def test_a_file_that_does_not_load_is_graded_zero_with_the_reason_exit_1(tmp_path):
    run = sandbox_cli("grade", "1", str(MISTAKES / "syntax_error.py"), "--no-figures", "--json", str(tmp_path / "r.json"))
    assert run.returncode == 1, run.stderr
    assert "cannot load the submission: " in run.stdout and "SyntaxError" in run.stdout
    record = json.loads((tmp_path / "r.json").read_text())
    assert record["score"] == 0 and not record["passed"] and "line 5" in record["load_error"]


def test_gradescope_writes_to_autograder_only_inside_its_layout(tmp_path):
    run = sandbox_cli("grade", "2", str(MISTAKES / "lab2_atan.py"), "--gradescope", cwd=tmp_path)
    assert run.returncode == 2 and "--out" in one_line(run, "grade")
    assert not list(tmp_path.iterdir())
    with pytest.raises(GradingError):
        gradescope_results_path(None, root=tmp_path)
    (tmp_path / "source").mkdir()
    (tmp_path / "submission").mkdir()
    assert gradescope_results_path(None, root=tmp_path) == tmp_path / "results" / "results.json"
    assert gradescope_results_path(str(tmp_path / "mine.json"), root=tmp_path) == tmp_path / "mine.json"
    unused = sandbox_cli("grade", "2", str(MISTAKES / "lab2_atan.py"), "--out", str(tmp_path / "x.json"))
    assert unused.returncode == 2 and "--gradescope" in one_line(unused, "grade")


def test_an_unreachable_dask_scheduler_is_one_line_and_exit_2(tmp_path, monkeypatch, capsys):
    pytest.importorskip("dask.distributed")
    from sandbox.grading import distributed

    monkeypatch.setattr(distributed, "CONNECT_TIMEOUT", 1.0)
    (tmp_path / "subs").mkdir()
    (tmp_path / "subs" / "ada.py").write_text("x = 1\n")
    status = main(["grade-batch", "2", str(tmp_path / "subs"), "--out", str(tmp_path / "out"), "--backend", "dask",
                   "--scheduler", "tcp://127.0.0.1:9"])
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1 and "tcp://127.0.0.1:9" in err and "Dask scheduler" in err
    assert main(["grade-batch", "2", str(tmp_path / "subs"), "--scheduler", "tcp://127.0.0.1:9"]) == 2
    assert "--backend dask" in capsys.readouterr().err


def test_a_bundle_that_cannot_grade_its_reference_is_not_written(tmp_path):
    hidden = tmp_path / "hidden"
    hidden.mkdir()
    (hidden / "lab2_ik_three_command.toml").write_text(RUSHED_LAB2)
    out = tmp_path / "lab2.zip"
    run = sandbox_cli("grade", "--make-autograder", "2", str(out), "--hidden", str(hidden))
    line = one_line(run, "grade")
    assert run.returncode == 3, run.stderr
    assert "not written" in line and "rushed" in line and "100 of 105" in line
    assert not out.exists() and not [p for p in tmp_path.iterdir() if p.name.startswith(".autograder-")]


def test_a_configuration_fault_at_grading_time_is_not_the_students(tmp_path):
    """A bundle whose hidden spec names a world file it does not carry (built unchecked, as an
    older bundle might be): the student reads it is not their fault, the instructor why, exit 3."""
    from sandbox.grading.autograder import make_autograder, try_bundle
    from sandbox.labs import load_lab

    hidden = tmp_path / "hidden"
    hidden.mkdir()
    (hidden / "lab2_ik_three_command.toml").write_text(RUSHED_LAB2.replace('world = "empty"', 'world = "gone.toml"'))
    bundle = make_autograder(2, tmp_path / "lab2.zip", hidden, self_check=False)
    run, results = try_bundle(bundle, tmp_path / "autograder", load_lab(2).solution_path)
    assert run.returncode == 3, run.stdout + run.stderr
    assert "instructor's side is at fault" in run.stderr and "gone.toml" in run.stderr
    assert results["score"] == 0 and "no fault of yours" in results["output"]
    (instructors,) = results["tests"]
    assert instructors["visibility"] == "hidden" and "gone.toml" in instructors["output"]
