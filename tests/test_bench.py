"""Benchmarks are code: each bench/bench_*.py runs in its tiny ``--quick`` mode and must finish
cleanly, so none can rot unnoticed. Nothing here looks at a time."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parent.parent / "bench"
BENCHMARKS = sorted(BENCH.glob("bench_*.py"))


def test_there_are_benchmarks():
    assert len(BENCHMARKS) >= 6


@pytest.mark.parametrize("script", BENCHMARKS, ids=lambda p: p.stem)
def test_benchmark_runs_in_quick_mode(script: Path):
    done = subprocess.run([sys.executable, str(script), "--quick"], cwd=BENCH.parent, capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, f"{script.name} --quick failed:\n{done.stdout[-2000:]}\n{done.stderr[-3000:]}"
    assert "Traceback" not in done.stderr
    assert len(done.stdout.splitlines()) >= 2, done.stdout  # it printed its figures
