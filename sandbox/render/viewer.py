"""A run as one self-contained HTML page: a step-through viewer for the browser.

The page holds the world, the plan and every row of the trajectory as inline JSON, with its
script and style inline too: it loads nothing from the network and opens from disk. It shows the
run tick by tick (play, pause, speed, step ±1 tick, a slider), the robot with its target and the
error terms ρ, α, η drawn as geometry, the requested and applied wheel speeds against the limit,
the controller's phase, and plots of the errors and the wheels with a cursor that follows.

    from sandbox.render.viewer import write_viewer
    write_viewer(trajectory, "renders/run.html", world=world)

Only the standard library and numpy are used here; the page's script is ``viewer_page/viewer.js``.
"""

from __future__ import annotations

import dataclasses
import html
import json
import math
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np

from ..errors import InputError
from ._samples import RunSamples
from ._style import COLORS
from .analysis import contact_points, error_series, run_plan, run_robot

__all__ = [
    "DATA_VERSION", "ViewerError", "open_in_browser", "run_world", "viewer_data", "viewer_html",
    "write_lab_viewer", "write_viewer",
]

if TYPE_CHECKING:  # pragma: no cover
    from ..trajectory import Trajectory
    from ..world import World

# Bumped when the page's data layout changes (the script checks it).
DATA_VERSION = 1


class ViewerError(InputError):
    """A trajectory the viewer cannot show (one line: what and why)."""


def run_world(trajectory: "Trajectory") -> "World":
    """The world a saved run was driven in, from its metadata (``world_source``, scale, poses)."""
    from ..world import WorldError, load_world

    meta = trajectory.meta or {}
    source = meta.get("world_source") or meta.get("world")
    if not isinstance(source, str) or not source or source == "<memory>":
        raise ViewerError("the trajectory does not name the world it was driven in; give the world (--world)")
    try:
        return load_world(source).as_run(meta)
    except WorldError as exc:
        raise ViewerError(f"the trajectory's world cannot be loaded ({exc}); give the world (--world)") from None


def _plain(values: np.ndarray, digits: int | None = None) -> list:
    """A numeric array as nested lists, NaN and ±inf as None (JSON null)."""
    a = np.asarray(values)
    if a.dtype.kind == "b":
        return a.astype(int).tolist()
    a = a.astype(float)
    if digits is not None:
        a = np.round(a, digits)
    out = a.tolist()
    if np.isfinite(a).all():
        return out

    def clean(v):
        if isinstance(v, list):
            return [clean(x) for x in v]
        return v if math.isfinite(v) else None

    return clean(out)


def _sparse(contacts: np.ndarray, xy: np.ndarray, spacing: float) -> np.ndarray:
    """Which contact records to mark: a push touches every physics step, one mark per ``spacing`` [m]
    of each obstacle's contact point is enough (the first of a run of touches is always kept)."""
    keep = np.zeros(len(contacts), dtype=bool)
    last: dict[int, np.ndarray] = {}
    for m, (index, point) in enumerate(zip(contacts[:, 1].astype(int), xy)):
        if index not in last or math.hypot(*(point - last[index])) >= spacing:
            keep[m] = True
            last[index] = point
    return keep


def _obstacles(world: "World") -> list[dict]:
    out = []
    for o in world.obstacles:
        item: dict[str, Any] = {"kind": o.kind, "name": o.name, "movable": o.movable}
        if o.kind == "circle":
            item.update(center=list(o.center), radius=o.radius)
        else:
            item["vertices"] = [list(v) for v in o.vertices]
        if o.movable:
            item["size"] = list(o.size)
        out.append(item)
    return out


def _text(value: Any, limit: int = 80) -> str:
    """Text for the page, printable characters only, cut to ``limit``; the page shows it as text."""
    return "".join(c for c in str(value) if c.isprintable())[:limit]


def viewer_data(world: "World", trajectory: "Trajectory", *, title: str | None = None,
                estimates: Mapping[str, np.ndarray] | None = None,
                commands: Sequence[Sequence[float]] | None = None, outcome: str | None = None) -> dict:
    """Everything the page shows, as plain JSON-able data (angles [rad], lengths [m], speeds [rad/s]).

    ``estimates`` maps the names of odometry functions to their N×3 pose estimates (one row per
    trajectory row); by default the trajectory's own ``estimate`` column is shown when it has one.
    ``commands`` are the (φ̇_L, φ̇_R, duration) commands of an open-loop or three-command run
    (default: the metadata's). ``outcome`` defaults to the metadata's; an open-loop run has none.
    """
    n = len(trajectory)
    if n == 0:
        raise ViewerError("the trajectory is empty (no rows)")
    meta = dict(trajectory.meta or {})
    world = world.as_run(meta)  # the run's own start and goal
    target = np.array(trajectory.target, dtype=float)
    if n > 1 and not np.isfinite(target[-1, :2]).all():
        # the last row is the state reached, with no command (nor target) of its own: it keeps the last one
        target[-1] = target[-2]
        trajectory = dataclasses.replace(trajectory, target=target)
    robot = run_robot(world, trajectory)
    path, waypoints = run_plan(world, trajectory)
    if np.isfinite(target[:, :2]).any():
        errors = error_series(world, trajectory)
        errors[~np.isfinite(target[:, 2]) & np.isfinite(target[:, 0]), 2] = math.nan  # pass-through: no heading
    else:  # an open-loop drive aims at nothing: no error terms to show
        errors = np.full((n, 3), math.nan)
    if estimates is None:
        own = np.asarray(trajectory.estimate, dtype=float)
        estimates = {"estimate": own} if np.isfinite(own[:, :2]).any() else {}
    est = {}
    for name, rows in estimates.items():
        rows = np.asarray(rows, dtype=float).reshape(-1, 3)
        if len(rows) != n:
            raise ViewerError(f"estimates {name!r}: expected {n} rows (one per trajectory row), got {len(rows)}")
        est[_text(name, 40)] = _plain(rows)
    if commands is None:
        commands = meta.get("commands") or []
    n_box = sum(o.movable for o in world.obstacles)
    boxes = np.asarray(trajectory.boxes, dtype=float)
    settings = world.settings
    controller = meta.get("controller")
    contacts = np.asarray(trajectory.contacts, dtype=float).reshape(-1, 3)
    contact_xy = contact_points(world, trajectory, RunSamples(world, trajectory))
    keep = _sparse(contacts, contact_xy, robot.radius)
    contacts, contact_xy = contacts[keep], contact_xy[keep]
    outcome = outcome or meta.get("outcome") or ("open loop: no goal" if controller == "open loop" else "")
    return {
        "version": DATA_VERSION,
        "title": _text(title or f"{world.name} · {robot.name}" + (f" · {controller}" if controller else "")),
        "outcome": _text(outcome),
        "aims": bool(np.isfinite(target[:, :2]).any()),
        "world": {
            "name": _text(world.name), "bounds": list(world.bounds), "obstacles": _obstacles(world),
            "start": _plain(np.array(tuple(world.start))), "goal": _plain(np.array(tuple(world.goal))),
            "position_tolerance": settings.position_tolerance, "heading_tolerance": settings.heading_tolerance,
        },
        "robot": {"name": robot.name, "radius": robot.radius, "axle": robot.axle_length,
                  "wheel_radius": robot.wheel_radius, "wheel_width": robot.wheel_width,
                  "max_wheel_speed": robot.max_wheel_speed, "max_wheel_accel": robot.max_wheel_accel},
        "plan": {"path": _plain(path) if path is not None else [], "waypoints": _plain(waypoints)},
        "run": {
            "t": _plain(trajectory.t), "pose": _plain(trajectory.pose), "target": _plain(target),
            "requested": _plain(trajectory.requested), "applied": _plain(trajectory.applied),
            "saturated": _plain(trajectory.saturated), "accel_limited": _plain(trajectory.accel_limited),
            "slip": _plain(trajectory.slip), "bumped": _plain(trajectory.bumped),
            "phase": [_text(p, 24) for p in np.asarray(trajectory.phase).tolist()],
            "errors": _plain(errors),
            "boxes": _plain(boxes) if n_box and boxes.shape == (n, n_box, 3) else [],
            "contacts": _plain(contacts),
            "contact_xy": _plain(contact_xy),
        },
        "colors": dict(COLORS),
        "estimates": est,
        "commands": [_plain(np.asarray(c, dtype=float)) for c in commands],
        "info": {k: _text(meta[k]) for k in ("robot", "controller", "lab", "course", "seed", "planner") if k in meta},
    }


def _asset(name: str) -> str:
    return resources.files(__package__).joinpath("viewer_page", name).read_text(encoding="utf-8")


def viewer_html(data: dict) -> str:
    """The page for :func:`viewer_data`'s ``data``: one HTML document, script, style and data inline."""
    payload = json.dumps(data, separators=(",", ":"), allow_nan=False, ensure_ascii=True)
    # inside <script> only "</" and "<!--" could end or confuse the element: "<" never appears raw
    payload = payload.replace("<", "\\u003c")
    page = _asset("page.html")
    return (page.replace("{{TITLE}}", html.escape(data["title"]))
                .replace("{{STYLE}}", _asset("viewer.css"))
                .replace("{{DATA}}", payload)
                .replace("{{SCRIPT}}", _asset("viewer.js")))


def write_viewer(trajectory: "Trajectory", path: str | Path, world: "World | None" = None, *,
                 title: str | None = None, estimates: Mapping[str, np.ndarray] | None = None,
                 commands: Sequence[Sequence[float]] | None = None, outcome: str | None = None) -> Path:
    """Write the viewer page of a run to ``path`` (``.html``); the world defaults to the one the
    trajectory's metadata names. Returns the path."""
    world = world if world is not None else run_world(trajectory)
    page = viewer_html(viewer_data(world, trajectory, title=title, estimates=estimates, commands=commands,
                                   outcome=outcome))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(page, encoding="utf-8")
    return path


def open_in_browser(path: str | Path) -> bool:
    """Open a page in the default browser when there is one; False when there is none."""
    import webbrowser

    try:
        return webbrowser.open(Path(path).resolve().as_uri())
    except webbrowser.Error:
        return False


def write_lab_viewer(lab_run, path: str | Path, title: str | None = None) -> Path:
    """The viewer page of a lab run (:class:`sandbox.labs.LabRun`): its course, and the student's
    own part — the odometry estimates of every function, the three commands returned."""
    trajectory = lab_run.trajectory
    if trajectory is None:
        raise ViewerError(f"the run has no trajectory to show ({lab_run.error or 'it did not run'})")
    estimates = dict(lab_run.estimates) if lab_run.estimates else None
    commands = lab_run.commands or None
    outcome = None if lab_run.course_set.kind == "open_loop" else lab_run.result.outcome
    return write_viewer(trajectory, path, world=lab_run.course.world, title=title, estimates=estimates,
                        commands=commands, outcome=outcome)
