"""The ``sandbox grade`` and ``sandbox grade-batch`` commands."""

from __future__ import annotations

import argparse
import time
from pathlib import Path


def cmd_grade(args: argparse.Namespace) -> int:
    from .grade import GradingError

    if args.make_autograder:
        from .autograder import make_autograder

        if args.submission is None:
            raise GradingError("grade --make-autograder LAB OUT.zip: expected the zip's path after the lab")
        print(f"Gradescope autograder bundle: {make_autograder(args.lab, args.submission, args.hidden)}")
        return 0
    if args.submission is None:
        raise GradingError("grade: expected a submission (a .py file or a folder) after the lab")
    from .grade import grade_submission
    from .report import gradescope_failure, gradescope_results, text_report, write_json

    started = time.perf_counter()
    figures = None if args.no_figures else Path(args.figures)
    gradescope_out = Path(args.out or "/autograder/results/results.json")
    try:
        record = grade_submission(args.lab, args.submission, hidden_dir=args.hidden, isolation=args.isolation,
                                  figures_dir=figures, videos=args.videos)
    except GradingError as exc:
        if args.gradescope:  # Gradescope shows the reason instead of "the autograder failed"
            write_json(gradescope_out, gradescope_failure(str(exc), time.perf_counter() - started))
        raise
    elapsed = time.perf_counter() - started
    print(text_report(record))
    if args.json:
        print(f"JSON report: {write_json(args.json, record)}")
    if args.gradescope:
        print(f"Gradescope results: {write_json(gradescope_out, gradescope_results(record, elapsed))}")
    return 0


def cmd_grade_batch(args: argparse.Namespace) -> int:
    from .batch import grade_batch

    result = grade_batch(args.lab, args.folder, args.out, jobs=args.jobs, hidden_dir=args.hidden,
                         isolation=args.isolation, figures=not args.no_figures, backend=args.backend,
                         scheduler=args.scheduler, progress=None if not args.progress else True)
    print(f"gradebook: {result.gradebook} ({result.graded} graded now, {result.skipped} already graded"
          f"{f', {result.failed} could not be graded (see their reports)' if result.failed else ''})")
    print(f"reports:   {Path(args.out) / 'reports'}")
    if result.report is not None:
        print(result.report.text)
        print("class report: " + ", ".join(str(f) for f in result.report.files))
    return 0


def register(add) -> None:
    """Add the grading commands to the ``sandbox`` parser (``add(name, func, help)``)."""
    p = add("grade", cmd_grade, "grade a submission in isolation: report, JSON, Gradescope results")
    p.add_argument("lab", help="lab number or folder name (1-4)")
    p.add_argument("submission", nargs="?", help="a .py file or a folder (with --make-autograder: OUT.zip)")
    p.add_argument("--json", help="also write the machine-readable report here")
    p.add_argument("--gradescope", action="store_true", help="write Gradescope's results.json")
    p.add_argument("--out", help="where --gradescope writes (default /autograder/results/results.json)")
    p.add_argument("--hidden", help="a folder of hidden courses (not in the repository)")
    p.add_argument("--isolation", default="auto", choices=("auto", "bwrap", "rlimits"))
    p.add_argument("--figures", default="renders/grading", help="folder for figures of failed runs")
    p.add_argument("--no-figures", action="store_true")
    p.add_argument("--videos", action="store_true", help="also render a video of each failed run")
    p.add_argument("--make-autograder", action="store_true", help="build the Gradescope bundle LAB OUT.zip")
    p = add("grade-batch", cmd_grade_batch, "grade every submission in a folder into a gradebook (resumable)")
    p.add_argument("lab")
    p.add_argument("folder", help="one .py file or sub-folder per submission")
    p.add_argument("--out", default="renders/gradebook", help="folder for gradebook.csv, reports/ and figures/")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--hidden")
    p.add_argument("--isolation", default="auto", choices=("auto", "bwrap", "rlimits"))
    p.add_argument("--no-figures", action="store_true")
    p.add_argument("--backend", default="local", choices=("local", "dask"))
    p.add_argument("--scheduler", help="a Dask scheduler address (default: a local cluster on 127.0.0.1)")
    p.add_argument("--progress", action="store_true", help="show the progress bar even when not on a terminal")
