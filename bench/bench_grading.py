"""Cost of grading: one lab-3 submission on ten courses, and a batch of submissions.

(a) The lab-3 reference graded by ``grade_submission`` (isolation included, no figures or videos)
    on ten closed-loop courses: the lab's five public poses and five of its hidden random poses
    (a copy of the lab spec with ``random30`` cut to five runs, in a temporary folder). Prints
    the wall time (first grading, then the median of the repeats), the isolation mode, the cost
    per run and runs/s, the submission's share (start-up, calls, time waiting for it) and the
    same checks run in-process for comparison.
(b) A batch of N submissions (default 100: copies of the reference, some templates and classic
    mistakes) graded by ``grade_batch(jobs=2)`` on the same ten-course lab, into a temporary
    gradebook. Prints the total wall time and the time per submission.

    .venv/bin/python bench/bench_grading.py [--repeats 5] [--batch 100] [--jobs 2] [--figures]
    .venv/bin/python bench/bench_grading.py --quick        # 1 repeat, 6 courses, a batch of 2 (a smoke test)

Targets (the grading issue): (a) under 3 s wall; (b) 100 submissions under 3 minutes on 2 cores.
Nothing here asserts a time.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import statistics
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from sandbox.grading.batch import grade_batch  # noqa: E402
from sandbox.grading.checks import InProcessSubmission, run_checks  # noqa: E402
from sandbox.grading.grade import grade_submission  # noqa: E402
from sandbox.grading.isolation import IsolatedSubmission, Limits, bwrap_status  # noqa: E402
from sandbox.labs import LABS_DIR, load_lab  # noqa: E402

MISTAKES = ROOT / "tests" / "mistakes"
RANDOM_RUNS = 5  # with the five public poses: ten courses


def ten_course_lab(folder: Path, random_runs: int = RANDOM_RUNS) -> Path:
    """A copy of lab 3's folder whose hidden random poses are cut to ``random_runs`` (five: ten
    courses in all)."""
    source = LABS_DIR / "lab3_feedback"
    target = folder / "lab3_feedback"
    shutil.copytree(source, target, ignore=shutil.ignore_patterns("__pycache__"))
    spec = target / "lab.toml"
    text, n = re.subn(r"(random = \{[^}\n]*\bcount = )\d+", rf"\g<1>{random_runs}",
                      spec.read_text(encoding="utf-8"))
    if n != 1:
        raise SystemExit(f"{spec}: expected one 'random = {{ ..., count = N }}' course set, found {n}")
    text = re.sub(r"\d+ random start/goal pairs", f"{random_runs} random start/goal pairs", text)
    spec.write_text(text, encoding="utf-8")
    return target


def runs_of(lab) -> int:
    return sum(len(lab.course_set(name).runs) for name in {t.courses for t in lab.tests if t.courses})


def bench_one(lab_dir: Path, repeats: int) -> None:
    lab = load_lab(lab_dir)
    runs = runs_of(lab)
    reference = lab.solution_path
    print(f"(a) one lab-3 submission (the reference) on {runs} courses, no figures or videos")
    times = []
    for k in range(repeats + 1):
        t0 = time.perf_counter()
        record = grade_submission(lab, reference)
        times.append(time.perf_counter() - t0)
        if record["score"] != record["max_score"]:
            raise SystemExit(f"the reference got {record['score']} / {record['max_score']}")
    first, rest = times[0], times[1:]
    wall = statistics.median(rest)
    mode = record["isolation"].split(" (")[0]
    print(f"  isolation: {mode}")
    print(f"  wall time: first {first:.2f} s, then median {wall:.2f} s (min {min(rest):.2f} s) over {repeats}")
    print(f"  per run:   {wall / runs * 1000:.0f} ms ({runs / wall:.1f} runs/s); score {record['score']:g} / "
          f"{record['max_score']:g}")

    # where the time goes: the submission's process, and the same checks without isolation
    t0 = time.perf_counter()
    with IsolatedSubmission(reference, Limits(), "auto", forbidden=[LABS_DIR, lab_dir]) as student:
        student.start()
        started = time.perf_counter() - t0
        run_checks(lab, student, include_hidden=True)
        stats = student.stats
    isolated = time.perf_counter() - t0
    t0 = time.perf_counter()
    run_checks(lab, InProcessSubmission(reference), include_hidden=True)
    in_process = time.perf_counter() - t0
    print(f"  isolated:  start-up {started * 1000:.0f} ms, {stats.calls} calls, {stats.wall_s:.2f} s waiting for "
          f"the submission ({stats.wall_s / max(stats.calls, 1) * 1e6:.0f} µs per call), "
          f"{stats.cpu_s:.2f} s of its CPU; {isolated:.2f} s in all")
    print(f"  in-process: the same checks in {in_process:.2f} s → isolation costs {isolated - in_process:+.2f} s")
    print(f"  target: under 3 s wall → {'met' if wall < 3.0 else 'NOT met'}")


def make_batch(folder: Path, lab, n: int) -> Counter:
    """n submissions: 1 in 10 a template, 1 in 10 a classic mistake, the rest the reference."""
    mistakes = [MISTAKES / "lab3_alpha_book_sign.py", MISTAKES / "lab3_no_scaling.py"]
    kinds: Counter = Counter()
    for i in range(n):
        if i % 10 == 5:
            source, kind = lab.template_path, "template"
        elif i % 10 == 9:
            source, kind = mistakes[(i // 10) % len(mistakes)], "mistake"
        else:
            source, kind = lab.solution_path, "reference"
        shutil.copy(source, folder / f"student{i:03d}.py")
        kinds[kind] += 1
    return kinds


def bench_batch(lab_dir: Path, n: int, jobs: int, figures: bool, work: Path) -> None:
    lab = load_lab(lab_dir)
    folder = work / "submissions"
    folder.mkdir()
    kinds = make_batch(folder, lab, n)
    out = work / "gradebook"
    what = ", ".join(f"{count} {kind}{'s' if count > 1 else ''}" for kind, count in kinds.items())
    print(f"(b) a batch of {n} lab-3 submissions ({what}) on {runs_of(lab)} courses, "
          f"grade_batch(jobs={jobs}), figures {'on' if figures else 'off'}, {os.cpu_count()} CPUs")
    t0 = time.perf_counter()
    result = grade_batch(lab_dir, folder, out, jobs=jobs, figures=figures, progress=False)
    wall = time.perf_counter() - t0
    rows = (out / "gradebook.csv").read_text().splitlines()[1:]
    scores = Counter(row.split(",")[-3] for row in rows)
    print(f"  wall time: {wall:.1f} s for {result.graded} submissions → {wall / max(result.graded, 1):.2f} s each "
          f"({result.graded / wall * 60:.0f} per minute); {result.failed} could not be graded")
    print(f"  scores:    {', '.join(f'{s} ×{c}' for s, c in sorted(scores.items(), key=lambda x: -float(x[0])))}")
    if n == 100:
        print(f"  target: under 3 minutes → {'met' if wall < 180 else 'NOT met'}")
    else:
        print(f"  target (100 in 3 minutes) extrapolated: {wall / n * 100:.0f} s for 100")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5, help="gradings of (a) after the first (default 5)")
    ap.add_argument("--batch", type=int, default=100, help="submissions in (b) (default 100)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--figures", action="store_true", help="(b): draw the failed runs' figures too")
    ap.add_argument("--quick", action="store_true",
                    help="one repeat, one random pose and a batch of 2: does the benchmark still work?")
    args = ap.parse_args()
    random_runs = RANDOM_RUNS
    if args.quick:
        args.repeats, args.batch, args.jobs, random_runs = 1, 2, 1, 1
    usable, detail = bwrap_status()
    print(f"bubblewrap: {'usable' if usable else 'not usable'} ({detail})")
    with tempfile.TemporaryDirectory(prefix="bench-grading-") as tmp:
        work = Path(tmp)
        lab_dir = ten_course_lab(work, random_runs)
        bench_one(lab_dir, max(1, args.repeats))
        bench_batch(lab_dir, max(1, args.batch), args.jobs, args.figures, work)


if __name__ == "__main__":
    main()
