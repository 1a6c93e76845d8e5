"""Each lab's reference checked once per test session (hidden tests included), for the tests in
several files that read the same report (tests/test_labs.py, tests/test_obstacles.py)."""

from __future__ import annotations

import functools

from sandbox import labs


@functools.cache
def reference_report(number: int):
    return labs.check_lab(number, include_hidden=True)
