"""Hidden courses and tests kept outside the repository: what ``--hidden DIR`` adds to a lab.

DIR holds, in any mix:

* world files (a ``.toml`` with ``bounds``, or a ROS map ``.yaml`` with its image): each is one
  more run of the lab's hidden closed-loop course set, from the world's own start to its own
  goal, fitted to the set's robot (:meth:`sandbox.world.World.fitted_to`);
* lab spec files named for the lab (``<lab folder>.toml``, ``lab<N>.toml`` or
  ``<lab folder>/lab.toml``) with ``[[tests]]`` and, optionally, ``[courses.<name>]`` tables of
  their own: their tests join the lab's, all hidden; a test with the name of one of the lab's
  replaces it. Paths in them resolve from the spec file's own folder. Spec files named for
  another lab are that lab's and are left alone.

Refused in one line, exit status 2: a DIR that is missing or not a folder, one with nothing for
this lab, a file of any other kind, and world files for a lab with no hidden closed-loop test to
join. A world or spec in DIR that cannot be used is the instructor's fault (exit status 3).
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import replace
from pathlib import Path
from types import MappingProxyType

from ..world import WorldError, load_world
from .spec import CLOSED_LOOP_KINDS, Course, Lab, LabError, SpecError, _read_course_set, _read_test, _Reader

__all__ = ["with_hidden"]

MAP_IMAGES = (".pgm", ".png")  # a ROS map's image, beside its .yaml
_LAB_NAME = re.compile(r"lab\d+(_.*)?$")


def _refuse(path: Path, expected: str) -> LabError:
    return LabError(f"{path}: --hidden: {expected}")


def _names_for(lab: Lab) -> tuple[str, ...]:
    return lab.slug, f"lab{lab.number}"


def _sort(lab: Lab, base: Path) -> tuple[list[Path], list[Path]]:
    """(world files, this lab's spec files) in ``base``; anything else is refused."""
    worlds, specs = [], []
    for path in sorted(base.iterdir()):
        if path.name.startswith("."):
            continue
        if path.is_dir():
            if (path / "lab.toml").is_file() and _LAB_NAME.match(path.name):
                if path.name in _names_for(lab):
                    specs.append(path / "lab.toml")
                continue
            raise _refuse(path, "expected world files and lab specs, got a folder that is neither a lab's")
        suffix = path.suffix.lower()
        if suffix in (".yaml", ".yml"):
            worlds.append(path)
        elif suffix in MAP_IMAGES:
            continue  # a map's image: read through its .yaml
        elif suffix == ".toml":
            try:
                data = tomllib.loads(path.read_text(encoding="utf-8"))
            except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
                raise SpecError(f"{path}: TOML: expected a readable TOML file ({' '.join(str(exc).split())})") from None
            if "bounds" in data:
                worlds.append(path)
            elif "tests" in data or "courses" in data:
                if path.stem in _names_for(lab):
                    specs.append(path)
                elif not _LAB_NAME.match(path.stem):
                    raise _refuse(path, f"expected a lab spec named {lab.slug}.toml or lab{lab.number}.toml "
                                        f"(or a world file, with bounds)")
            else:
                raise _refuse(path, "expected a world file (with bounds) or a lab spec (with [[tests]])")
        else:
            raise _refuse(path, f"expected world files (.toml, ROS map .yaml) and lab specs (.toml), "
                                f"got a {suffix or 'suffix-less'} file")
    return worlds, specs


def _with_spec(lab: Lab, path: Path) -> Lab:
    read = _Reader(str(path), path.parent)  # its paths resolve from its own folder
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise read.fail("TOML", f"expected a readable TOML file ({' '.join(str(exc).split())})") from None
    read.table(data, "", {"tests"}, {"courses", "tests"})
    sets = dict(lab.course_sets)
    extra_sets = data.get("courses", {})
    if not isinstance(extra_sets, dict):
        raise read.fail("courses", "expected [courses.<name>] tables")
    for name, value in extra_sets.items():
        if name in sets:
            raise read.fail(f"courses.{name}", "a course set of this name is already in the lab spec")
        sets[name] = _read_course_set(read, name, value, lab.robot, lab.true_pose)
    if not isinstance(data["tests"], list):
        raise read.fail("tests", "expected [[tests]] tables")
    tests = list(lab.tests)
    for i, value in enumerate(data["tests"]):
        spec = _read_test(read, value, i, sets, lab.functions, force_hidden=True)
        same = [k for k, t in enumerate(tests) if t.name == spec.name]
        if same:
            tests[same[0]] = spec  # the hidden version replaces the public test of its name
        else:
            tests.append(spec)
    return replace(lab, course_sets=MappingProxyType(sets), tests=tuple(tests))


def hidden_course_set(lab: Lab) -> str | None:
    """The course set of the lab's first hidden closed-loop test, or None."""
    for test in lab.tests:
        if test.hidden and test.courses and lab.course_set(test.courses).kind in CLOSED_LOOP_KINDS:
            return test.courses
    return None


def _with_worlds(lab: Lab, base: Path, worlds: list[Path]) -> Lab:
    name = hidden_course_set(lab)
    if name is None:
        closed = any(t.courses and lab.course_set(t.courses).kind in CLOSED_LOOP_KINDS for t in lab.tests)
        raise _refuse(base, f"world files are hidden closed-loop courses, and lab {lab.number} has "
                            + ("no hidden closed-loop test for them to join (add one in a lab spec in the folder)"
                               if closed else "no closed-loop tests"))
    course_set = lab.course_set(name)
    robot = course_set.runs[0].robot.name if course_set.runs else lab.robot
    runs = list(course_set.runs)
    for path in worlds:
        try:
            world = load_world(path).fitted_to(robot)
        except WorldError as exc:
            raise SpecError(str(exc)) from None
        runs.append(Course(world.name, world))
    sets = dict(lab.course_sets)
    sets[name] = replace(course_set, runs=tuple(runs))
    return replace(lab, course_sets=MappingProxyType(sets))


def with_hidden(lab: Lab, hidden_dir: str | Path) -> Lab:
    """``lab`` with the hidden courses and tests of ``hidden_dir`` (see the module's text)."""
    base = Path(hidden_dir)
    if not base.is_dir():
        raise _refuse(base, "expected a folder of hidden world files and lab specs, "
                            + ("got a file" if base.exists() else "found nothing there"))
    worlds, specs = _sort(lab, base)
    if not worlds and not specs:
        raise _refuse(base, f"expected world files or a lab spec for {lab.slug} in the folder, found none")
    for path in specs:
        lab = _with_spec(lab, path)
    return _with_worlds(lab, base, worlds) if worlds else lab
