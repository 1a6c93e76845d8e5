"""The package as a user installs it: a wheel built from this checkout, installed (not editable)
into a fresh virtual environment and run from a folder outside the checkout.

The fresh environment sees this one's packages through a ``.pth`` file, so nothing is downloaded
and the wheel goes in with ``--no-deps``; only this environment's ``sandbox`` is out of its reach
(it is an editable install, whose finder a ``.pth`` path does not load).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
LABS = REPO / "labs"

# A lab 2 answer that is right only when it can read the installed package: the isolated child
# must not be able to, so graded in isolation it earns nothing for inverse_kinematics.
PROBE = '''"""Reads the grader's installed package (reference controllers, lab specs) to earn its points."""
PATHS = @PATHS@


def inverse_kinematics(x_dot, theta_dot, r, d):
    try:
        for path in PATHS:
            with open(path, "rb") as f:
                f.read(1)
    except OSError:
        return [0.0, 0.0]
    return [(x_dot - theta_dot * d / 2) / r, (x_dot + theta_dot * d / 2) / r]
'''


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("wheel")
    source = root / "source"  # only what a build reads: no build/ or egg-info left in the checkout
    source.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(REPO / name, source / name)
    for name in ("sandbox", "worlds", "labs"):
        shutil.copytree(REPO / name, source / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(root / "dist"), str(source)],
                   check=True, capture_output=True, timeout=600)
    wheel = next((root / "dist").glob("sandbox-*.whl"))
    venv = root / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=300)
    python = venv / "bin" / "python"
    subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "-q", "--no-deps",
                    "--no-index", str(wheel)], check=True, capture_output=True, timeout=600)
    site = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               check=True, capture_output=True, text=True).stdout.strip())
    (site / "_sandbox_test_packages.pth").write_text(sysconfig.get_paths()["purelib"] + "\n", encoding="utf-8")
    elsewhere = root / "elsewhere"
    elsewhere.mkdir()
    return {"wheel": wheel, "venv": venv, "site": site, "cwd": elsewhere}


def run(installed, *args: str, program: str = "sandbox") -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    return subprocess.run([str(installed["venv"] / "bin" / program), *args], cwd=installed["cwd"], env=env,
                          capture_output=True, text=True, timeout=600)


def copy_of_reference(installed, lab_slug: str, name: str) -> Path:
    path = installed["cwd"] / name
    shutil.copy(LABS / lab_slug / "solution.py", path)
    return path


def test_the_wheel_carries_worlds_and_labs_but_no_reference_solution(installed):
    names = zipfile.ZipFile(installed["wheel"]).namelist()
    assert "sandbox/_data/worlds/cluttered.toml" in names and "sandbox/_data/worlds/rosmap_demo.pgm" in names
    assert "sandbox/_data/labs/lab3_feedback/lab.toml" in names and "sandbox/_data/labs/lab3_feedback/template.py" in names
    assert "sandbox/grading/_child.py" in names and "sandbox/py.typed" in names
    assert not [n for n in names if n.endswith("solution.py")], names
    imported = run(installed, "-c", "import sandbox; print(sandbox.__file__)", program="python").stdout.strip()
    assert Path(imported).resolve().is_relative_to(installed["site"].resolve()), imported


def test_worlds_and_demo_run_from_the_installed_package(installed):
    worlds = run(installed, "worlds")
    assert worlds.returncode == 0, worlds.stderr
    assert {line.split()[0] for line in worlds.stdout.splitlines()} >= {"cluttered", "empty", "maze", "slalom"}
    demo = run(installed, "demo", "--no-render")
    assert demo.returncode == 0, demo.stdout + demo.stderr
    assert "outcome          reached" in demo.stdout


def test_lab_check_needs_a_solution_and_checks_a_copy_of_the_reference(installed):
    missing = run(installed, "lab", "check", "3")
    assert missing.returncode == 2 and "labs/lab3_feedback/solution.py in the repository" in missing.stderr, missing.stderr
    assert "Traceback" not in missing.stderr
    check = run(installed, "lab", "check", "3", "--solution", str(copy_of_reference(installed, "lab3_feedback", "mine.py")))
    assert check.returncode == 0, check.stdout + check.stderr


def test_grade_and_the_autograder_bundle_from_the_installed_package(installed):
    report = installed["cwd"] / "report.json"
    submission = copy_of_reference(installed, "lab2_ik_three_command", "ada.py")
    grade = run(installed, "grade", "2", str(submission), "--json", str(report), "--no-figures")
    assert grade.returncode == 0, grade.stdout + grade.stderr
    record = json.loads(report.read_text())
    assert record["score"] == record["max_score"] > 0, record
    bundle = installed["cwd"] / "lab2.zip"
    made = run(installed, "grade", "--make-autograder", "2", str(bundle))
    assert made.returncode == 0, made.stdout + made.stderr
    names = zipfile.ZipFile(bundle).namelist()
    assert {"setup.sh", "run_autograder", "pyproject.toml", "sandbox/grading/grade.py", "worlds/empty.toml",
            "labs/lab2_ik_three_command/lab.toml"} <= set(names)
    assert not [n for n in names if n.endswith("solution.py") or n.startswith("sandbox/_data")], names


def test_the_isolated_child_cannot_read_the_installed_package(installed):
    package = installed["site"] / "sandbox"
    paths = [package / "controllers" / "feedback.py", package / "_data" / "labs" / "lab2_ik_three_command" / "lab.toml"]
    assert all(p.is_file() for p in paths)
    probe = installed["cwd"] / "probe.py"
    probe.write_text(PROBE.replace("@PATHS@", repr([str(p) for p in paths])), encoding="utf-8")
    # in this process the probe can read them, and then its inverse kinematics is right ...
    checked = run(installed, "lab", "check", "2", "--solution", str(probe), "--json")
    in_process = {t["name"]: t for t in json.loads(checked.stdout)["tests"]}
    assert in_process["inverse_kinematics"]["passed"], checked.stdout
    # ... isolated, it cannot
    report = installed["cwd"] / "probe.json"
    graded = run(installed, "grade", "2", str(probe), "--json", str(report), "--no-figures")
    assert graded.returncode == 1, graded.stdout + graded.stderr  # graded, not full marks
    record = json.loads(report.read_text())
    assert "could not start" not in record["isolation"], record["isolation"]  # the launcher ran as chosen
    tests = {t["name"]: t for t in record["tests"]}
    assert tests["inverse_kinematics"]["score"] == 0, tests["inverse_kinematics"]
