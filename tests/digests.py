"""Behaviour digests: sha256 of trajectories, reports, rendered frames and CLI output for a fixed
set of seeded runs, so a refactor can show it changed nothing (bit for bit).

    .venv/bin/python tests/digests.py                 # print the digests (JSON)
    .venv/bin/python tests/digests.py --against main  # the same at another commit, and compare

``--against REV`` checks REV out into a temporary git worktree, runs this script there (its own
copy of ``sandbox``, worlds and labs first on ``sys.path``) and lists every digest that differs.
Exit status 0 when all agree, 1 otherwise. Not collected by pytest: it runs for minutes and its
figures change whenever someone means to change a picture or a report.
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import io
import json
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

# The arrays of a trajectory, in a fixed order (names as in sandbox/trajectory.py COLUMNS).
ARRAYS = ("t", "pose", "requested", "applied", "saturated", "encoders", "slip", "bumped", "target", "estimate",
          "contacts", "boxes")


def _root() -> Path:
    """The checkout whose ``sandbox`` is imported: paths in outputs are written relative to it."""
    import sandbox

    return Path(sandbox.__file__).resolve().parent.parent


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:16]


def _trajectory_digest(trajectory) -> str:
    h = hashlib.sha256()
    for name in ARRAYS:
        a = getattr(trajectory, name)
        h.update(name.encode() + str(a.dtype).encode() + str(a.shape).encode() + a.tobytes())
    return h.hexdigest()[:16]


def _meta(trajectory) -> dict:
    meta = trajectory.meta
    return meta.to_dict() if hasattr(meta, "to_dict") else dict(meta)


def _cli(argv: list[str]) -> str:
    from sandbox.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(argv)
    text = f"status {status}\n{out.getvalue()}\n{err.getvalue()}".replace(str(_root()), "<checkout>")
    return re.sub(r"in [0-9.]+ (ms|s) \(", "in … (", text)  # the planner's wall-clock time


def collect(tmp: Path) -> dict[str, str]:
    import numpy as np

    from sandbox import labs
    from sandbox.pipeline import plan_and_follow
    from sandbox.render.frame import FrameRenderer
    from sandbox.render.summary import summary_png_bytes
    from sandbox.trajectory import Trajectory
    from sandbox.world import load_world

    root = _root()
    digests: dict[str, str] = {}
    meta: dict[str, dict] = {}
    runs = {}
    for number in (1, 2, 3, 4):
        run = labs.run_lab_course(number)
        runs[number] = run
        traj = run.result.trajectory
        digests[f"lab{number} run trajectory"] = _trajectory_digest(traj)
        digests[f"lab{number} run message"] = _sha(run.result.message.encode())
        meta[f"lab{number}"] = _meta(traj)
    for name in ("cluttered", "maze"):
        course = plan_and_follow(load_world(name), seed=0)
        digests[f"pipeline {name} trajectory"] = _trajectory_digest(course.run.trajectory)
        digests[f"pipeline {name} plan path"] = _sha(np.asarray(course.plan.path).tobytes()) if course.plan else "-"
        meta[f"pipeline {name}"] = _meta(course.run.trajectory)
        runs[name] = (load_world(name), course.run.trajectory)
    # reports: the references and classic mistakes, in process
    mistakes = root / "tests" / "mistakes"
    for number, path in [(1, None), (2, None), (3, None), (4, None), (1, mistakes / "lab1_swapped_r_d.py"),
                         (2, mistakes / "lab2_alpha_book_sign.py"), (3, mistakes / "lab3_no_scaling.py"),
                         (3, mistakes / "lab3_raises.py"), (3, mistakes / "syntax_error.py")]:
        report = labs.check_lab(number, path)
        key = f"lab{number} check {path.name if path else 'reference'}"
        digests[key + " json"] = _sha(json.dumps(report.to_dict(), sort_keys=True).encode())
        digests[key + " text"] = _sha(report.summary().encode())
    # one isolated grade (the rlimits launcher: what every machine has)
    from sandbox.grading.grade import grade_submission

    record = grade_submission(2, mistakes / "lab2_atan.py", isolation="rlimits")
    digests["grade lab2_atan json"] = _sha(json.dumps(record, sort_keys=True).encode())
    # frames, summary figure, save/load round trip
    for number in (3, 4):
        course = runs[number].course
        traj = runs[number].result.trajectory
        renderer = FrameRenderer(course.world.as_run(_meta(traj)), traj, size=(480, 360))
        for at in (0.0, traj.duration / 2, traj.duration):
            digests[f"lab{number} frame t={at:.2f}"] = _sha(renderer.frame_rgba(at).tobytes())
        renderer.close()
        digests[f"lab{number} summary png"] = _sha(summary_png_bytes(traj, course.world))
        path = traj.save(tmp / f"lab{number}.npz")
        loaded = Trajectory.load(path)
        digests[f"lab{number} reloaded trajectory"] = _trajectory_digest(loaded)
        meta[f"lab{number} reloaded"] = _meta(loaded)
    world, traj = runs["cluttered"]
    renderer = FrameRenderer(world, traj, size=(640, 480))
    digests["pipeline cluttered frame mid"] = _sha(renderer.frame_rgba(traj.duration / 2).tobytes())
    renderer.close()
    # the CLI's words
    for argv in (["worlds"], ["show", "maze"], ["drive", "empty"], ["lab", "list"], ["lab", "run", "1"],
                 ["lab", "run", "3"], ["lab", "check", "2"], ["demo", "--no-render"], ["lab", "show", "3"]):
        digests["cli " + " ".join(argv)] = _sha(_cli(argv).encode())
    meta_text = json.dumps(meta, sort_keys=True, default=str).replace(str(_root()), "<checkout>")
    digests["meta (all runs)"] = _sha(meta_text.encode())
    return dict(sorted(digests.items())) | {"_meta": meta_text}


def _at(rev: str, python: str) -> dict[str, str]:
    here = Path(__file__).resolve().parent.parent
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "tree"
        subprocess.run(["git", "-C", str(here), "worktree", "add", "--detach", "-q", str(tree), rev], check=True)
        try:
            env = dict(os.environ, PYTHONPATH=str(tree))
            out = subprocess.run([python, str(Path(__file__).resolve())], cwd=tree, env=env, check=True,
                                 capture_output=True, text=True).stdout
        finally:
            subprocess.run(["git", "-C", str(here), "worktree", "remove", "--force", str(tree)], check=True)
    return json.loads(out)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--against", metavar="REV", help="compare with the digests at this git revision")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        mine = collect(Path(tmp))
    if not args.against:
        print(json.dumps(mine, indent=1))
        return 0
    theirs = _at(args.against, sys.executable)
    differ = [k for k in sorted(set(mine) | set(theirs)) if mine.get(k) != theirs.get(k) and k != "_meta"]
    for key in differ:
        print(f"DIFFERS  {key}: {theirs.get(key)} at {args.against}, {mine.get(key)} here")
    if mine.get("_meta") != theirs.get("_meta"):
        print(f"meta at {args.against}: {theirs.get('_meta')}\nmeta here: {mine.get('_meta')}")
    print(f"{len(mine) - 1 - len(differ)} of {len(mine) - 1} digests agree with {args.against}")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
