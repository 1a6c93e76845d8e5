"""Checked values for the ``sandbox`` command's options and positionals.

Every argument that takes a value gets a :class:`Kind` as its argparse ``type=``: the value is
checked where it is read, and a bad one becomes one line naming the option, the value and what
was expected (with the closest valid name when there is one), exit status 2, no traceback.
:class:`Parser` makes argparse's own errors (an unknown sub-command, a bad choice, a missing
argument) one line too, with a "did you mean".

A kind also carries values it refuses and makes a value it accepts, so the CLI test walks the
parser and checks every option of every command, including ones added later. Standard library
only at import time, so ``sandbox --help`` stays fast; the checks that need the sandbox's own
modules (worlds, labs, planners) import them when they run.
"""

from __future__ import annotations

import argparse
import difflib
import math
import sys
from pathlib import Path
from typing import Any, Callable, Iterable, NoReturn, Sequence

__all__ = [
    "COMMANDS", "EXIT_BAD_INPUT", "ascii_name", "INPUT_FOLDER", "Kind", "LAB", "OUTPUT_FOLDER", "PLANNER", "POSE", "Parser",
    "ROBOT", "SCHEDULER", "SEED", "SIZE", "SPACE", "SUBMISSION", "TRAJECTORY", "VersionAction", "WORLD",
    "did_you_mean", "input_file", "number", "one_of", "output_file", "whole",
]

EXIT_BAD_INPUT = 2


def did_you_mean(value: object, names: Iterable[str]) -> str:
    """``"; did you mean 'maze'?"`` for the name closest to ``value`` (case-insensitive), or ''."""
    names = list(names)
    lowered = {name.lower(): name for name in names}
    close = difflib.get_close_matches(str(value).strip().lower(), list(lowered), n=1, cutoff=0.6)
    return f"; did you mean {lowered[close[0]]!r}?" if close else ""


def one_of(value: object, names: Sequence[str], what: str = "") -> str:
    """``"expected one of a, b, c, got 'x'; did you mean 'a'?"`` (``what``: "a planner (a, b, c)")."""
    listed = f"{what} ({', '.join(names)})" if what else f"one of {', '.join(names)}"
    return f"expected {listed}, got {str(value)!r}{did_you_mean(value, names)}"


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors and a "did you mean" for a mistyped choice or sub-command.

    ``args.prog`` is the command that was run ("sandbox lab check"), for the commands' own errors.
    """

    def __init__(self, *args: Any, **kwargs: Any):
        super().__init__(*args, **kwargs)
        self.set_defaults(prog=self.prog)  # a sub-command's default wins over its parent's

    def parse_args(self, args: Sequence[str] | None = None, namespace: Any = None) -> argparse.Namespace:  # type: ignore[override]
        parsed, extras = self.parse_known_args(args, namespace)
        if extras:
            parser = self._command(getattr(parsed, "prog", self.prog))
            if extras[0].startswith("-"):
                options = sorted({o for a in parser._actions for o in a.option_strings if o.startswith("--")})
                parser.error(f"unknown option {extras[0]!r}: expected one of {', '.join(options)}"
                             f"{did_you_mean(extras[0], options)}")
            parser.error(f"unexpected argument {extras[0]!r}")
        return parsed

    def _command(self, prog: str) -> argparse.ArgumentParser:
        """The (sub-)parser named ``prog`` ("sandbox lab run")."""
        if prog == self.prog:
            return self
        for action in self._actions:
            if isinstance(action, argparse._SubParsersAction):
                for sub in action.choices.values():
                    if prog == sub.prog or prog.startswith(sub.prog + " "):
                        return sub._command(prog) if isinstance(sub, Parser) else sub
        return self

    def error(self, message: str) -> NoReturn:
        print(f"{self.prog}: {message} (see '{self.prog} --help')", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)

    def _check_value(self, action: argparse.Action, value: Any) -> None:
        if action.choices is not None and value not in action.choices:
            names = [str(c) for c in action.choices]
            raise argparse.ArgumentError(action, one_of(value, names))


class VersionAction(argparse.Action):
    """``--version``: the installed package's version (read only when asked for)."""

    def __init__(self, option_strings: Sequence[str], dest: str = argparse.SUPPRESS, **kwargs: Any):
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS,
                         help="print the sandbox's version and exit")

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: Any,
                 option_string: str | None = None) -> None:
        from importlib.metadata import PackageNotFoundError, version

        try:
            text = version("sandbox")
        except PackageNotFoundError:  # run from a source tree that was never installed
            from . import __version__ as text
        print(f"sandbox {text}")
        parser.exit()


def _bad(expected: str, text: str) -> argparse.ArgumentTypeError:
    return argparse.ArgumentTypeError(f"expected {expected}, got {text!r}")


class Kind:
    """An argument's kind of value: ``Kind(text)`` checks and converts a command-line value.

    ``bad``: values it refuses (the CLI test gives each to every argument of this kind);
    ``example(folder)``: a value it accepts, making a file or folder in ``folder`` if it needs one.
    """

    def __init__(self, name: str, check: Callable[[str], Any], bad: Sequence[str],
                 good: str | Callable[[Path], str]):
        self.__name__ = name  # argparse names the kind in its fallback message
        self._check, self.bad, self._good = check, tuple(bad), good

    def __call__(self, text: str) -> Any:
        return self._check(text)

    def example(self, folder: Path) -> str:
        return self._good(folder) if callable(self._good) else self._good

    def __repr__(self) -> str:
        return f"Kind({self.__name__})"


# --- numbers -------------------------------------------------------------------------------------


def number(above: float | None = None, at_least: float | None = None, at_most: float | None = None,
           unit: str = "") -> Kind:
    """A finite float in a range; ``unit`` is named in the message ("a number > 0 s")."""
    limits = []
    if above is not None:
        limits.append(f"> {above:g}")
    if at_least is not None:
        limits.append(f"≥ {at_least:g}")
    if at_most is not None:
        limits.append(f"≤ {at_most:g}")
    expected = "a number" + (" " + " and ".join(limits) if limits else "") + (f" {unit}" if unit else "")

    def check(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise _bad(expected, text) from None
        if (not math.isfinite(value) or (above is not None and value <= above)
                or (at_least is not None and value < at_least) or (at_most is not None and value > at_most)):
            raise _bad(expected, text)
        return value

    bad = ["abc", "nan", "inf"]
    bad += [f"{v:g}" for v in (above, None if at_least is None else at_least - 1,
                               None if at_most is None else at_most + 1) if v is not None]
    good = above + 1 if above is not None else at_least if at_least is not None else 1.0
    return Kind("number", check, bad, f"{good if at_most is None else min(good, at_most):g}")


def whole(at_least: int, at_most: int | None = None) -> Kind:
    """An integer in [at_least, at_most]."""
    expected = f"a whole number ≥ {at_least}" + (f" and ≤ {at_most}" if at_most is not None else "")

    def check(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise _bad(expected, text) from None
        if value < at_least or (at_most is not None and value > at_most):
            raise _bad(expected, text)
        return value

    bad = ["abc", "1.5", str(at_least - 1)] + ([str(at_most + 1)] if at_most is not None else [])
    return Kind("whole", check, bad, str(at_least))


#: A simulation or planning seed; OMPL takes 0 ≤ seed < 2³¹ − 1 (see planning.py), so every seed does.
SEED = whole(0, 2**31 - 2)


def _size(text: str) -> tuple[int, int]:
    expected = "WIDTHxHEIGHT in pixels from 64x48 to 3840x2160, e.g. 800x600"
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise _bad(expected, text) from None
    if not (64 <= width <= 3840 and 48 <= height <= 2160):
        raise _bad(expected, text)
    return width, height


SIZE = Kind("size", _size, ("big", "800", "10x10", "8000x600"), "320x240")


def _pose(text: str) -> tuple[float, float, float]:
    expected = "X,Y,HEADING_DEG (metres, metres, degrees), e.g. 0.2,0.5,90"
    try:
        x, y, heading = (float(v) for v in text.split(","))
    except ValueError:
        raise _bad(expected, text) from None
    if not all(math.isfinite(v) for v in (x, y, heading)):
        raise _bad(expected, text)
    return x, y, heading


#: A pose on the command line → (x [m], y [m], heading [deg]).
POSE = Kind("pose", _pose, ("1,2", "a,b,c", "0,0,inf"), "0.3,0.3,90")


# --- names ---------------------------------------------------------------------------------------


def _robot(text: str) -> str:
    from .robots import PRESETS, get_robot

    try:
        return get_robot(text).name
    except KeyError:
        raise argparse.ArgumentTypeError(one_of(text, list(PRESETS), "a robot preset")) from None


ROBOT = Kind("robot", _robot, ("turtlebot", "r2d2"), "sparki")


def _planner(text: str) -> str:
    from .planning import PLANNER_NAMES, PLANNERS

    key = text.strip().lower()
    if key not in PLANNERS:
        raise argparse.ArgumentTypeError(one_of(text, PLANNER_NAMES, "a planner"))
    return PLANNERS[key]


PLANNER = Kind("planner", _planner, ("A*", "RRTconect"), "RRTstar")


def _space(text: str) -> str:
    from .planning import SPACES, PlanningError, resolve_space

    try:
        return resolve_space(text)
    except PlanningError:
        raise argparse.ArgumentTypeError(one_of(text, SPACES, "a state space")) from None


SPACE = Kind("space", _space, ("se3", "dubin"), "se2")

_WORLD_SUFFIXES = (".toml", ".yaml", ".yml")


def _world(text: str) -> str:
    from .world import WorldError, builtin_world_names, resolve_world_path

    path = Path(text)
    if path.is_dir() or (path.suffix and path.suffix.lower() not in _WORLD_SUFFIXES):
        raise _bad("a built-in world's name, a .toml world file or a ROS map .yaml", text)
    try:
        resolve_world_path(text)  # a missing or broken file is the world reader's to report, when it is read
    except WorldError:
        names = builtin_world_names()
        raise argparse.ArgumentTypeError(f"expected a built-in world ({', '.join(names)}) or a .toml or .yaml file, "
                                         f"got {text!r}{did_you_mean(text, names)}") from None
    return text


#: A built-in world's name or a world/map file (it is read, and checked in full, when used).
WORLD = Kind("world", _world, ("nowhere", "mazee", "README.md"), "empty")


def _lab(text: str) -> str:
    from .labs import LABS_DIR, LabError, lab_directory

    try:
        lab_directory(text, LABS_DIR)  # the name only: a broken spec is the command's to report (exit 3)
    except LabError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


#: A lab by number, folder name or path to its folder.
LAB = Kind("lab", _lab, ("9", "lab9", "feedbak"), "3")


# --- files and folders ---------------------------------------------------------------------------


def _suffixes(suffixes: Sequence[str]) -> str:
    """('.mp4', '.gif', '.png') → 'a .mp4, .gif or .png'."""
    return "a " + (suffixes[0] if len(suffixes) == 1 else ", ".join(suffixes[:-1]) + " or " + suffixes[-1])


def output_file(*suffixes: str) -> Kind:
    """A file to write, of one of ``suffixes`` (its folder is made when it is written)."""
    expected = f"{_suffixes(suffixes)} file"

    def check(text: str) -> str:
        if Path(text).suffix.lower() not in suffixes or Path(text).is_dir():
            raise _bad(expected, text)
        return text

    return Kind("output file", check, ("out.txt", "."), lambda folder: str(folder / f"out{suffixes[0]}"))


def _output_folder(text: str) -> str:
    if not text.strip():
        raise _bad("a folder (it is made if missing)", text)
    if Path(text).exists() and not Path(text).is_dir():
        raise _bad("a folder (it is made if missing), not a file", text)
    return text


def _a_folder(folder: Path) -> str:
    (folder / "a-folder").mkdir(exist_ok=True)
    return str(folder / "a-folder")


OUTPUT_FOLDER = Kind("output folder", _output_folder, ("pyproject.toml", ""), _a_folder)


def input_file(*suffixes: str, what: str = "") -> Kind:
    """An existing file of one of ``suffixes``; ``what`` describes it ("a saved trajectory (.npz)")."""
    expected = what or f"{_suffixes(suffixes)} file"

    def check(text: str) -> str:
        path = Path(text)
        if path.suffix.lower() not in suffixes or path.is_dir():
            raise _bad(expected, text)
        if not path.is_file():
            raise _bad("an existing file", text)
        return text

    def good(folder: Path) -> str:
        path = folder / f"example{suffixes[0]}"
        path.write_text("")
        return str(path)

    return Kind("input file", check, ("no-such-file" + suffixes[0], "pyproject.toml", "."), good)


#: A trajectory saved by ``--save`` (``Trajectory.save``).
TRAJECTORY = input_file(".npz", what="a saved trajectory (.npz), e.g. from `sandbox drive --save`")


def _input_folder(text: str) -> str:
    if not Path(text).is_dir():
        raise _bad("an existing folder", text)
    return text


INPUT_FOLDER = Kind("input folder", _input_folder, ("no-such-folder", "pyproject.toml"), _a_folder)


def _submission(text: str) -> str:
    path = Path(text)
    if not text.strip() or path.is_file() and path.suffix.lower() not in (".py", ".zip"):
        raise _bad("a submission (a .py file or a folder), or with --make-autograder the bundle's OUT.zip", text)
    return text  # a missing submission is the grader's to report: with --gradescope it still writes results


#: ``sandbox grade``'s second positional: a submission, or the bundle to write with --make-autograder.
SUBMISSION = Kind("submission", _submission, ("pyproject.toml", "README.md", ""), _a_folder)


def _scheduler(text: str) -> str:
    import re

    if not re.fullmatch(r"([a-z][a-z0-9+]*://)?[\w.\-\[\]:]+:\d{1,5}", text.strip()):
        raise _bad("a Dask scheduler address, e.g. tcp://10.0.0.5:8786", text)
    return text.strip()


SCHEDULER = Kind("scheduler", _scheduler, ("not an address", "tcp://host"), "tcp://127.0.0.1:8786")


def _commands(text: str) -> str:
    from .contracts import ContractError, wheel_commands

    try:
        wheel_commands(text)
    except ContractError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


#: Open-loop wheel commands 'left,right,seconds;…' (rad/s, rad/s, s); kept as text, read when driven.
COMMANDS = Kind("commands", _commands, ("1,2", "1,2,0", "x,y,z"), "3,3,1")


def ascii_name(text: str) -> str:
    """``text`` as a portable file-name part: ASCII letters, digits, ``.``, ``_`` and ``-`` only.

    >>> ascii_name("doorway×3"), ascii_name("Ünïcode sölution")
    ('doorway-x3', 'Unicode-solution')
    """
    import unicodedata

    text = unicodedata.normalize("NFKD", str(text).replace("×", "-x"))
    kept = "".join(c if c.isascii() and (c.isalnum() or c in "._-") else ("" if unicodedata.combining(c) else "-")
                   for c in text)
    return "-".join(part for part in kept.split("-") if part) or "run"
