"""Cost of grading where a class is: failing submissions, and a whole class of them.

(a) One failing lab-3 submission (tests/corpus/lab3_rocking.py: α and η fight, most runs fail)
    graded by ``grade_submission`` on the whole lab (35 runs, hidden ones included), isolation
    included: with the default figures (the worst failed run of each failed test), and without.
    The lab-3 reference graded the same way in the same run is the yardstick (the ratio).
(b) A class of N lab-3 submissions (default 100) graded by ``grade_batch(jobs=2)`` with the
    default figures: half right (the reference, and the corpus's good-but-slow), a third partly
    right (the corpus's controllers with one or two mistakes), the rest broken (never moves, a
    syntax error, raises, returns NaN). Prints the wall time, the time per submission, and the
    slowest.

    .venv/bin/python bench/bench_class.py [--class-size 100] [--jobs 2] [--repeats 3]
    .venv/bin/python bench/bench_class.py --quick      # one grading each, a class of 4 (a smoke test)

Targets (issue 16): (a) ≤ 5 s; (b) ≤ 3 minutes on 2 cores. Nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from sandbox.grading.batch import grade_batch  # noqa: E402
from sandbox.grading.grade import grade_submission  # noqa: E402
from sandbox.grading.isolation import bwrap_status  # noqa: E402
from sandbox.labs import load_lab  # noqa: E402

CORPUS = ROOT / "tests" / "corpus"
MISTAKES = ROOT / "tests" / "mistakes"
FAILING = CORPUS / "lab3_rocking.py"
RIGHT = ("solution", "lab3_good_but_slow")
PARTLY = ("lab3_eta_flipped_atan", "lab3_eta_dropped_clip", "lab3_book_alpha_constant_speed", "lab3_stop_short",
          "lab3_rocking", "lab3_full_speed_circles", "lab3_position_only", "lab3_full_axle_no_slowdown",
          "lab3_clip_uncapped", "lab3_ik_times_r_no_wrap")
BROKEN = (CORPUS / "lab3_never_moves.py", MISTAKES / "syntax_error.py", MISTAKES / "lab3_raises.py",
          MISTAKES / "lab3_bad_output.py")


def timed(fn, repeats: int) -> tuple[float, float]:
    """(the first wall time, the median of ``repeats``) [s]."""
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        fn()
        times.append(time.perf_counter() - started)
    return times[0], statistics.median(times)


def one_failing(repeats: int, folder: Path) -> None:
    lab = load_lab(3)
    reference = lab.solution_path
    ref_first, ref = timed(lambda: grade_submission(lab, reference), repeats)
    bare_first, bare = timed(lambda: grade_submission(lab, FAILING), repeats)
    figs = []

    def with_figures():
        record = grade_submission(lab, FAILING, figures_dir=folder / f"figures{len(figs)}")
        figs.append(sum(len(t["figures"]) for t in record["tests"]))
    fig_first, fig = timed(with_figures, repeats)
    record = grade_submission(lab, FAILING)
    runs = 35
    print(f"(a) one failing lab-3 submission ({FAILING.name}: {record['score']:g}/{record['max_score']:g}), "
          f"{runs} runs, isolation {record['isolation']}, median of {repeats}")
    print(f"    reference (yardstick)        {ref:6.2f} s  (first {ref_first:.2f} s)")
    print(f"    failing, no figures          {bare:6.2f} s  (first {bare_first:.2f} s)  {bare / ref:.2f}× the reference")
    print(f"    failing, default figures     {fig:6.2f} s  (first {fig_first:.2f} s)  {fig / ref:.2f}× the reference, "
          f"{figs[-1]} figure(s)   target ≤ 5 s")


def make_class(folder: Path, size: int) -> Path:
    """``size`` submissions: half right, a third partly right, the rest broken."""
    lab = load_lab(3)
    sources = {"solution": lab.solution_path} | {name: CORPUS / f"{name}.py" for name in RIGHT[1:] + PARTLY}
    right, partly = size // 2, size // 3
    plan = ([sources[RIGHT[k % len(RIGHT)]] for k in range(right)]
            + [sources[PARTLY[k % len(PARTLY)]] for k in range(partly)]
            + [BROKEN[k % len(BROKEN)] for k in range(size - right - partly)])
    out = folder / "class"
    out.mkdir()
    for k, source in enumerate(plan):
        shutil.copy(source, out / f"student{k:03d}_{source.stem}.py")
    return out


def a_class(size: int, jobs: int, folder: Path) -> None:
    submissions = make_class(folder, size)
    started = time.perf_counter()
    result = grade_batch(3, submissions, folder / "out", jobs=jobs, progress=False)
    wall = time.perf_counter() - started
    reports = sorted((folder / "out" / "reports").glob("*.txt"))
    figures = list((folder / "out" / "figures").rglob("*.png"))
    print(f"(b) a class of {size} lab-3 submissions ({size // 2} right, {size // 3} partly, "
          f"{size - size // 2 - size // 3} broken), grade_batch(jobs={jobs}), default figures, {os.cpu_count()} CPUs")
    print(f"    {result.graded} graded in {wall:.1f} s = {wall / 60:.2f} min ({wall / max(1, size):.2f} s per "
          f"submission), {len(reports)} reports, {len(figures)} figures   target ≤ 3 min")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--class-size", type=int, default=100)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help="one grading each and a class of 4")
    args = parser.parse_args(argv)
    if args.quick:
        args.class_size, args.repeats = 4, 1
    print(f"isolation: {'bwrap' if bwrap_status()[0] else 'rlimits'}; load average {os.getloadavg()[0]:.1f}")
    with tempfile.TemporaryDirectory(prefix="bench-class-") as tmp:
        one_failing(args.repeats, Path(tmp))
        a_class(args.class_size, args.jobs, Path(tmp))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
