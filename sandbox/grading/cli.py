"""The ``sandbox grade`` and ``sandbox grade-batch`` commands.

Exit status of ``grade`` (and of ``lab check``): 0 every test passed; 1 graded, not full marks (a
file that does not load is graded too: 0 points, the reason in the report); 2 the command could
not run (a bad option, a missing file); 3 the instructor's side is at fault (a bad spec or course).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

__all__ = ["EXIT_NOT_FULL_MARKS", "EXIT_PASSED", "FIGURES_DIR", "GRADESCOPE_ROOT", "cmd_grade", "figure_policy", "cmd_grade_batch", "gradescope_results_path",
           "internal_error", "register"]

EXIT_PASSED, EXIT_NOT_FULL_MARKS = 0, 1
GRADESCOPE_ROOT = Path("/autograder")  # Gradescope's layout: source/, submission/, results/
FIGURES_DIR = "renders/grading"  # where ``grade`` draws figures of failed runs unless --figures says


def gradescope_results_path(out: str | None, root: Path = GRADESCOPE_ROOT) -> Path:
    """Where ``--gradescope`` writes: ``--out``, or Gradescope's own results file when this runs
    inside Gradescope's layout (``/autograder/source`` and ``/autograder/submission``)."""
    from .grade import GradingError

    if out:
        return Path(out)
    if (root / "source").is_dir() and (root / "submission").is_dir():
        return root / "results" / "results.json"
    raise GradingError(f"--gradescope: expected --out FILE (this is not Gradescope's layout: no "
                       f"{root / 'source'} and {root / 'submission'})")


def _gradescope_failure(exc: BaseException, elapsed: float) -> dict:
    """results.json for a grading that did not happen: the student's fault (exit 2) or not (exit 3)."""
    from .report import gradescope_config_failure, gradescope_failure

    error = internal_error(exc)
    if getattr(error, "exit_status", None) == 3:
        return gradescope_config_failure(str(error), elapsed)
    return gradescope_failure(str(error), elapsed)


def internal_error(exc: BaseException) -> BaseException:
    """``exc`` itself when it is an error we expect (one line, exit status 2, or 3 for a spec
    fault); anything else is the grader's own failure: one line naming the exception and where it
    came from, exit status 3 — not the student's fault."""
    from ..errors import InputError
    from .grade import InstructorError

    if isinstance(exc, InputError):
        return exc
    import traceback

    frames = traceback.extract_tb(exc.__traceback__)
    where = f" ({Path(frames[-1].filename).name}, line {frames[-1].lineno})" if frames else ""
    return InstructorError(f"the grader failed, not the submission: {type(exc).__name__}: "
                           f"{' '.join(str(exc).split())}{where}")


def cmd_grade(args: argparse.Namespace) -> int:
    from .grade import GradingError

    if args.make_autograder:
        from .autograder import can_self_check, make_autograder

        for flag, value in (("--json", args.json), ("--gradescope", args.gradescope), ("--out", args.out),
                            ("--no-figures", args.no_figures), ("--all-figures", args.all_figures),
                            ("--figures", args.figures), ("--videos", args.videos), ("--verbose", args.verbose)):
            if value:
                raise GradingError(f"{flag}: not used with --make-autograder (the bundle grades on Gradescope)")
        if args.submission is None or not args.submission.lower().endswith(".zip"):
            raise GradingError(f"grade --make-autograder LAB OUT.zip: expected the bundle's .zip path after the lab, "
                               f"got {args.submission!r}")
        print(f"Gradescope autograder bundle: {make_autograder(args.lab, args.submission, args.hidden)}")
        from ..labs import load_lab

        if not can_self_check(load_lab(args.lab)):
            print("  not self-checked: this installed package has no reference solution to grade it with "
                  "(build the bundle from the repository to have it checked)")
        return 0
    if args.submission is None:
        raise GradingError("grade: expected a submission (a .py file or a folder) after the lab")
    from .grade import draw_figures, grade_report, plan_figures
    from .report import gradescope_results, text_report, write_json
    from .safe_text import clean_data

    started = time.perf_counter()
    policy = figure_policy(args)
    if args.figures is not None and policy == "none":
        raise GradingError(f"--figures {args.figures}: not used with --no-figures (expected one of them)")
    if args.videos and policy == "none":
        raise GradingError("--videos: not used with --no-figures (videos are drawn for the figures' runs)")
    if args.out and not args.gradescope:
        raise GradingError(f"--out {args.out}: expected only with --gradescope (the JSON report has --json)")
    gradescope_out = gradescope_results_path(args.out) if args.gradescope else None
    # where the results go must take them before the grading starts, not after it
    outputs = [("--json", args.json and Path(args.json).parent), ("--gradescope", gradescope_out and Path(gradescope_out).parent)]
    if policy != "none" and args.figures:
        outputs.append(("--figures", Path(args.figures)))
    for flag, folder in outputs:
        if folder:
            writable_folder(flag, folder)
    try:
        report, record = grade_report(args.lab, args.submission, hidden_dir=args.hidden, isolation=args.isolation,
                                      robot=args.robot, trusted=args.trusted_code)
        figures = plan_figures(report, record, Path(args.figures or FIGURES_DIR) / record["submission"], policy,
                               args.videos)
        record = clean_data(record)
    except Exception as exc:
        if gradescope_out is not None:  # Gradescope shows the reason instead of "the autograder failed"
            write_json(gradescope_out, _gradescope_failure(exc, time.perf_counter() - started))
        raise internal_error(exc) from None
    elapsed = time.perf_counter() - started
    print(text_report(record, verbose=args.verbose), flush=True)
    if args.json:
        print(f"JSON report: {write_json(args.json, record)}")
    if args.gradescope:
        print(f"Gradescope results: {write_json(gradescope_out, gradescope_results(record, elapsed))}")
    draw_figures(figures, args.videos)  # after the report: the grade does not wait for the pictures
    return EXIT_PASSED if record.get("passed") else EXIT_NOT_FULL_MARKS


def writable_folder(flag: str, folder: Path) -> None:
    """Make ``folder`` (and its parents) and check a file can be written there; GradingError naming
    ``flag`` when not."""
    from .grade import GradingError

    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".sandbox-write-check-"):
            pass
    except OSError as exc:
        raise GradingError(f"{flag} {folder}: expected a folder the results can be written to "
                           f"({exc.strerror or exc})") from None


def figure_policy(args: argparse.Namespace) -> str:
    """--no-figures, --all-figures or the default (the worst failed run of each failed test)."""
    from .grade import GradingError

    if args.no_figures and args.all_figures:
        raise GradingError("--no-figures and --all-figures: expected at most one of them")
    return "none" if args.no_figures else "all" if args.all_figures else "worst"


def cmd_grade_batch(args: argparse.Namespace) -> int:
    from .batch import grade_batch
    from .grade import GradingError

    if args.scheduler and args.backend != "dask":
        raise GradingError(f"--scheduler {args.scheduler}: only used with --backend dask")
    result = grade_batch(args.lab, args.folder, args.out, jobs=args.jobs, hidden_dir=args.hidden,
                         isolation=args.isolation, trusted=args.trusted_code, figures=figure_policy(args),
                         backend=args.backend,
                         scheduler=args.scheduler, progress=None if not args.progress else True)
    print(f"gradebook: {result.gradebook} ({result.graded} graded now, {result.skipped} already graded"
          f"{f', {result.failed} could not be graded (see their reports)' if result.failed else ''})")
    print(f"reports:   {Path(args.out) / 'reports'}")
    if result.report is not None:
        print(result.report.text)
        print("class report: " + ", ".join(str(f) for f in result.report.files))
    return 0


def _isolation_options(p: argparse.ArgumentParser, isolation_help: str) -> None:
    p.add_argument("--isolation", default="auto", choices=("auto", "bwrap", "landlock", "rlimits"),
                   help=isolation_help)
    p.add_argument("--trusted-code", action="store_true",
                   help="the code is trusted: grade it even where no kernel boundary is available")


def register(add) -> None:
    """Add the grading commands to the ``sandbox`` parser (``add(name, func, help)``)."""
    from .. import cli_args as kinds

    isolation_help = ("the kernel boundary around the student's code: bwrap (bubblewrap namespaces), landlock "
                      "(Landlock, seccomp and a uid of its own, where namespaces are not available), rlimits (no "
                      "boundary on files: only with --trusted-code) or auto (bwrap, else landlock, else refuse) "
                      "(default: %(default)s)")
    p = add("grade", cmd_grade, "grade a submission in isolation: report, JSON, Gradescope results")
    p.add_argument("lab", type=kinds.LAB, help="lab number, folder name or path (`sandbox lab list`)")
    p.add_argument("submission", nargs="?", type=kinds.SUBMISSION,
                   help="a .py file or a folder (with --make-autograder: OUT.zip)")
    p.add_argument("--json", type=kinds.output_file(".json"), help="also write the machine-readable report here")
    p.add_argument("--gradescope", action="store_true", help="write Gradescope's results.json")
    p.add_argument("--out", type=kinds.output_file(".json"),
                   help="where --gradescope writes (needed outside Gradescope's /autograder layout)")
    p.add_argument("--hidden", type=kinds.INPUT_FOLDER,
                   help="a folder of hidden world files and lab specs (not in the repository; labs/README.md)")
    p.add_argument("--robot", type=kinds.ROBOT, metavar="NAME",
                   help="grade every course with this robot, the course fitted to it (scaled up, more time)")
    _isolation_options(p, isolation_help)
    p.add_argument("--figures", type=kinds.OUTPUT_FOLDER, metavar="DIR",
                   help=f"folder for figures of failed runs: they go into DIR/SUBMISSION/, one "
                        f"<course set>-<run>.png and .html per run, the run counted from 0 as in its label "
                        f"(default: {FIGURES_DIR})")
    p.add_argument("--no-figures", action="store_true", help="draw no figures of failed runs")
    p.add_argument("--all-figures", action="store_true",
                   help="a figure of every failed run (default: the worst failed run of each failed test)")
    p.add_argument("--videos", action="store_true", help="also render a video of each failed run")
    p.add_argument("--make-autograder", action="store_true", help="build the Gradescope bundle LAB OUT.zip")
    p.add_argument("-v", "--verbose", action="store_true",
                   help="print the isolation in full (the --json report always has it)")
    p = add("grade-batch", cmd_grade_batch, "grade every submission in a folder into a gradebook (resumable)")
    p.add_argument("lab", type=kinds.LAB, help="lab number, folder name or path (`sandbox lab list`)")
    p.add_argument("folder", type=kinds.INPUT_FOLDER, help="one .py file or sub-folder per submission")
    p.add_argument("--out", type=kinds.OUTPUT_FOLDER, default="renders/gradebook",
                   help="folder for gradebook.csv, reports/ and figures/SUBMISSION/ (default: %(default)s)")
    p.add_argument("--jobs", type=kinds.whole(1, 256), default=2,
                   help="submissions graded at the same time (default: %(default)s)")
    p.add_argument("--hidden", type=kinds.INPUT_FOLDER,
                   help="a folder of hidden world files and lab specs (not in the repository; labs/README.md)")
    _isolation_options(p, isolation_help)
    p.add_argument("--no-figures", action="store_true", help="draw no figures of failed runs")
    p.add_argument("--all-figures", action="store_true",
                   help="a figure of every failed run (default: the worst failed run of each failed test)")
    p.add_argument("--backend", default="local", choices=("local", "dask"),
                   help="local processes, or a Dask cluster (pip install 'sandbox[cluster]') (default: %(default)s)")
    p.add_argument("--scheduler", type=kinds.SCHEDULER,
                   help="a Dask scheduler address, with --backend dask (default: a local cluster on 127.0.0.1)")
    p.add_argument("--progress", action="store_true", help="show the progress bar even when not on a terminal")
