"""Courses, specs and a CLI runner shared by the instructor-side tests (test_hidden_courses,
test_exit_contract)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# a hidden test lab 2's reference cannot pass: three commands in half a second
RUSHED_LAB2 = """
[courses.rushed]
kind = "three_commands"
position_tolerance = 0.02
heading_tolerance = 0.05
time_limit = 0.5
runs = [{ world = "empty", label = "too little time", start = [0.5, 0.5, 0.0], goal = [1.5, 1.2, 1.5708] }]

[[tests]]
name = "rushed"
check = "reach"
courses = "rushed"
points = 5
"""


def sandbox_cli(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "sandbox", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=600)

