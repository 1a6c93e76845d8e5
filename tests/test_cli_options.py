"""Every option of every command, found by walking the parser: a bad value is one line naming the
option, the value and what was expected, exit status 2, no traceback; every argument has help.

An option added later is covered as soon as it exists: it must take one of the checked kinds of
sandbox.cli_args (or a fixed set of choices), and each kind says which values it refuses.
The parser runs in-process; a few subprocess cases prove the real exit status.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import pytest

from sandbox.cli import build_parser
from sandbox.cli_args import Kind

ROOT = Path(__file__).resolve().parent.parent
HELP_ACTIONS = (argparse._HelpAction, argparse._VersionAction)


def all_commands(parser: argparse.ArgumentParser, path: tuple[str, ...] = ()):
    """(words, parser) for the top-level parser and every sub-command, depth first."""
    yield path, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from all_commands(sub, path + (name,))


def takes_value(action: argparse.Action) -> bool:
    return action.nargs != 0 and not isinstance(action, (argparse._SubParsersAction, *HELP_ACTIONS))


def name_of(action: argparse.Action) -> str:
    return action.option_strings[-1] if action.option_strings else action.dest


def bad_values(action: argparse.Action) -> tuple[str, ...]:
    if isinstance(action.type, Kind):
        return action.type.bad
    if action.choices is not None:
        return ("no-such-choice",)
    return ()


PARSER = build_parser()
COMMANDS = list(all_commands(PARSER))
CASES = [
    pytest.param(words, name_of(action), bad, id=f"{' '.join(words)} {name_of(action)} {bad!r}")
    for words, parser in COMMANDS for action in parser._actions if takes_value(action)
    for bad in bad_values(action)
]


def positionals(parser: argparse.ArgumentParser) -> list[argparse.Action]:
    return [a for a in parser._actions if not a.option_strings and takes_value(a)]


def required_options(parser: argparse.ArgumentParser, but: str) -> list[argparse.Action]:
    return [a for a in parser._actions if a.required and a.option_strings and name_of(a) != but]


def exclusive_extras(parser: argparse.ArgumentParser) -> set[int]:
    """Options that may not be given with an earlier one of their mutually exclusive group."""
    return {id(a) for group in parser._mutually_exclusive_groups for a in group._group_actions[1:]}


def example(action: argparse.Action, folder: Path) -> str:
    if isinstance(action.type, Kind):
        return action.type.example(folder)
    return str(list(action.choices)[0])


def find(words: tuple[str, ...]) -> argparse.ArgumentParser:
    return dict(COMMANDS)[words]


def parse(argv: list[str], capsys) -> tuple[int, str]:
    """Parse in-process: (exit status, what went to stderr); status 0 when parsing succeeded."""
    try:
        build_parser().parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0), capsys.readouterr().err
    return 0, capsys.readouterr().err


def test_the_walk_finds_every_command():
    names = {" ".join(words) for words, _ in COMMANDS}
    assert {"demo", "plan", "render", "show", "drive", "worlds", "grade", "grade-batch", "lab run", "lab check"} <= names
    assert len(CASES) > 100


def test_every_value_is_checked():
    """No argument takes any text at all: each has a checked kind (with values it refuses) or choices."""
    unchecked = [f"sandbox {' '.join(words)} {name_of(a)}" for words, parser in COMMANDS for a in parser._actions
                 if takes_value(a) and not bad_values(a)]
    assert not unchecked, f"give these a type from sandbox.cli_args: {unchecked}"


@pytest.mark.parametrize("words, option, bad", CASES)
def test_a_bad_value_is_one_line_and_exit_2(words, option, bad, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)  # the kinds' bad values name files of the repository ("pyproject.toml")
    parser = find(words)
    argv = list(words)
    for action in positionals(parser):
        argv.append(bad if action.dest == option else example(action, tmp_path))
    for action in required_options(parser, but=option):
        argv += [action.option_strings[-1], example(action, tmp_path)]
    if option.startswith("-"):
        argv += [option, bad]
    status, err = parse(argv, capsys)
    assert status == 2, f"sandbox {' '.join(argv)} was accepted"
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert option in lines[0] and repr(bad) in lines[0] and "expected" in lines[0], lines[0]


@pytest.mark.parametrize("words", [w for w, _ in COMMANDS if w], ids=" ".join)
def test_every_example_value_is_accepted(words, tmp_path, monkeypatch, capsys):
    """The other side of the bad values: each argument's example parses, all of them together."""
    monkeypatch.chdir(tmp_path)
    parser = find(words)
    argv = list(words) + [example(a, tmp_path) for a in positionals(parser)]
    for action in parser._actions:
        if takes_value(action) and action.option_strings and id(action) not in exclusive_extras(parser):
            argv += [action.option_strings[-1], example(action, tmp_path)]
    assert parse(argv, capsys) == (0, "")


@pytest.mark.parametrize("words", [w for w, _ in COMMANDS], ids=lambda w: " ".join(w) or "sandbox")
def test_help_explains_every_argument(words):
    parser = find(words)
    text = " ".join(parser.format_help().split())
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for choice in action._choices_actions:  # each sub-command's one-line help
                assert choice.help and choice.help in text, choice.dest
            continue
        assert action.help and action.help != argparse.SUPPRESS, f"{' '.join(words)} {name_of(action)} has no help"
        words_of_help = " ".join(action.help.split("%(")[0].split()[:4])
        assert words_of_help in text, f"{' '.join(words)} {name_of(action)}"


@pytest.mark.parametrize("argv, hint", [
    (["shw", "maze"], "did you mean 'show'?"),
    (["show", "maze", "--robot", "turtlebot"], "did you mean 'turtlebot3-burger'?"),
    (["plan", "maze", "--planner", "RRTconect"], "did you mean 'RRTConnect'?"),
    (["show", "mazee"], "did you mean 'maze'?"),
    (["lab", "show", "lab3_fedback"], "did you mean 'lab3_feedback'?"),
    (["grade", "3", "labs", "--isolation", "bwarp"], "did you mean 'bwrap'?"),
    (["lab", "rn", "3"], "did you mean 'run'?"),
    (["lab", "run", "3", "--sed", "1"], "did you mean '--seed'?"),
])
def test_did_you_mean(argv, hint, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    status, err = parse(argv, capsys)
    assert status == 2 and hint in err and len(err.strip().splitlines()) == 1, err


def test_an_unknown_world_and_lab_say_what_exists(capsys):
    status, err = parse(["show", "nowhere"], capsys)
    assert status == 2 and "rosmap_demo" in err and "maze" in err
    status, err = parse(["lab", "show", "9"], capsys)
    assert status == 2 and all(f"lab{n}_" in err for n in (1, 2, 3, 4, 5, 6)), err


def sandbox(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "sandbox", *map(str, args)], capture_output=True, text=True, cwd=cwd)


@pytest.mark.parametrize("args, words", [
    (["render", "empty", "--fps", "0"], "--fps"),
    (["show", "maze", "--robot", "turtlebot"], "--robot"),
    (["grade-batch", "3", "labs", "--jobs", "0"], "--jobs"),
    (["shw"], "did you mean 'show'"),
])
def test_the_real_command_exits_2_with_one_line(args, words):
    result = sandbox(*args)
    assert result.returncode == 2 and result.stdout == ""
    assert len(result.stderr.strip().splitlines()) == 1 and words in result.stderr, result.stderr


def test_version():
    result = sandbox("--version")
    assert result.returncode == 0 and result.stdout.startswith("sandbox ") and result.stdout.split()[1][0].isdigit()
