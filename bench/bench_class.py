"""Cost of grading where a class is: failing submissions, and a whole class of them.

(a) Failing lab-3 submissions from tests/corpus/ (η flipped and atan; a stop radius wider than
    the tolerance; a robot that never moves; α and η rocking, the slowest: it keeps creeping
    closer, so its runs go to the limit) graded by ``grade_submission`` on the whole lab (35 runs,
    hidden ones included), isolation included: with the default figures (the worst failed run of
    each failed test), and without. The lab-3 reference graded the same way in the same run is
    the yardstick (the ratio).
(b) A class of N lab-3 submissions (default 100) graded by ``grade_batch(jobs=2)`` with the
    default figures: half right (the reference, and the corpus's good-but-slow), a third partly
    right (the corpus's controllers with one or two mistakes), the rest broken (never moves, a
    syntax error, raises, returns NaN). Prints the wall time, the time per submission, and the
    slowest.

    .venv/bin/python bench/bench_class.py [--class-size 100] [--jobs 2] [--repeats 1]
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
FAILING = ("lab3_eta_flipped_atan", "lab3_stop_short", "lab3_never_moves", "lab3_rocking")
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


def one_failing(repeats: int, folder: Path, names: tuple[str, ...]) -> None:
    lab = load_lab(3)
    _, ref = timed(lambda: grade_submission(lab, lab.solution_path), repeats)
    record = grade_submission(lab, lab.solution_path)
    print(f"(a) failing lab-3 submissions, 35 runs each, isolation {record['isolation'].split(' (')[0]}, "
          f"median of {repeats}; target ≤ 5 s")
    print(f"    {'reference (yardstick)':34} {ref:6.2f} s            score {record['score']:g}")
    for name in names:
        path = CORPUS / f"{name}.py"
        _, bare = timed(lambda: grade_submission(lab, path), repeats)
        drawn = []

        def with_figures():
            graded = grade_submission(lab, path, figures_dir=folder / f"figures{len(drawn)}")
            drawn.append((graded["score"], sum(len(t["figures"]) for t in graded["tests"])))
        _, fig = timed(with_figures, repeats)
        score, figures = drawn[-1]
        print(f"    {name:34} {bare:6.2f} s no figures ({bare / ref:.2f}×), {fig:6.2f} s with {figures} "
              f"figure(s) ({fig / ref:.2f}×)  score {score:g}")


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
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--quick", action="store_true", help="one grading each and a class of 4")
    args = parser.parse_args(argv)
    if args.quick:
        args.class_size, args.repeats = 4, 1
    print(f"isolation: {'bwrap' if bwrap_status()[0] else 'rlimits'}; load average {os.getloadavg()[0]:.1f}")
    with tempfile.TemporaryDirectory(prefix="bench-class-") as tmp:
        names = FAILING[:1] if args.quick else FAILING
        one_failing(args.repeats, Path(tmp), names)
        a_class(args.class_size, args.jobs, Path(tmp))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
