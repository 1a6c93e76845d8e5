"""What a recorded run says, for the pictures: its robot and plan, the errors to its target per
row, the waypoint being driven to, where each contact happened. Reads a World and a Trajectory;
draws nothing."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Sequence

import numpy as np

from ..geometry import Pose
from ..kinematics import pose_errors
from ..robots import Robot, get_robot

if TYPE_CHECKING:  # pragma: no cover
    from ..trajectory import Trajectory
    from ..world import World
    from ._samples import RunSamples

__all__ = ["box_vertices", "contact_points", "current_waypoints", "error_series", "reference_poses", "run_plan",
           "run_robot"]


def box_vertices(size: Sequence[float], pose: Sequence[float]) -> np.ndarray:
    """The four counter-clockwise corners [m] (4×2) of a box of ``size`` [m] at ``pose`` (x, y, θ)."""
    hw, hh = size[0] / 2.0, size[1] / 2.0
    c, s = math.cos(pose[2]), math.sin(pose[2])
    local = np.array([(-hw, -hh), (hw, -hh), (hw, hh), (-hw, hh)])
    return local @ np.array([[c, s], [-s, c]]) + np.array(pose[:2])


def run_robot(world: "World", trajectory: "Trajectory") -> Robot:
    """The robot of a run: ``meta['robot']`` if it names a preset, else the world's."""
    name = trajectory.meta.get("robot") if trajectory.meta else None
    if isinstance(name, str):
        try:
            return get_robot(name)
        except KeyError:
            pass
    return world.robot


def run_plan(world: "World", trajectory: "Trajectory") -> tuple[np.ndarray | None, np.ndarray]:
    """(planned path N×2 or None, waypoints K×3) from the metadata, else the world's waypoints."""
    meta = trajectory.meta or {}
    path = meta.get("plan_path")
    path_arr = np.asarray(path, dtype=float).reshape(-1, 2) if path is not None and len(path) else None
    wps = meta.get("waypoints")
    if wps is not None and len(wps):
        wp = np.array([list(w) + [math.nan] * (3 - len(w)) for w in wps], dtype=float).reshape(-1, 3)
    elif world.waypoints:
        wp = np.array([tuple(w) for w in world.waypoints], dtype=float)
    else:
        wp = np.zeros((0, 3))
    return path_arr, wp


def reference_poses(world: "World", trajectory: "Trajectory") -> np.ndarray:
    """Per row, the pose the errors are measured to: the controller's target if known, else the goal."""
    ref = np.array(trajectory.target, dtype=float, copy=True).reshape(-1, 3)
    unknown = ~np.isfinite(ref[:, :2]).all(axis=1)
    ref[unknown] = tuple(world.goal)
    return ref


def error_series(world: "World", trajectory: "Trajectory") -> np.ndarray:
    """ρ [m], α [rad], η [rad] per row (N×3), measured to :func:`reference_poses`."""
    ref = reference_poses(world, trajectory)
    out = np.empty((len(trajectory), 3))
    for k, (p, g) in enumerate(zip(trajectory.pose, ref)):
        out[k] = pose_errors(Pose(*p), Pose(*g))
    return out



def current_waypoints(trajectory: "Trajectory", waypoints: np.ndarray, goal: Pose, reach: float) -> np.ndarray:
    """Per row, the index of the waypoint being driven to (len(waypoints) = the goal).

    A finite ``target`` that lies on a waypoint (within 1 mm) names it; otherwise the first
    waypoint, in order, that the robot has not yet come within ``reach`` [m] of.
    """
    return _waypoint_progress(trajectory, waypoints, goal, reach)[0]


def _waypoint_progress(trajectory: "Trajectory", waypoints: np.ndarray, goal: Pose, reach: float,
                       first: int = 0, reached: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """:func:`current_waypoints` for rows ``first`` on, ``reached`` waypoints having been
    reached before; also returns, per row, how many have been reached by then (to go on from)."""
    n, k = len(trajectory), len(waypoints)
    out = np.full(n - first, k, dtype=int)
    done = np.empty(n - first, dtype=int)
    j = reached
    xy = waypoints[:, :2] if k else np.zeros((0, 2))
    for row in range(first, n):
        px, py = trajectory.pose[row, 0], trajectory.pose[row, 1]
        while j < k and math.hypot(xy[j, 0] - px, xy[j, 1] - py) < reach:
            j += 1
        done[row - first] = j
        target = trajectory.target[row]
        if k and np.isfinite(target[:2]).all():
            d = np.hypot(xy[:, 0] - target[0], xy[:, 1] - target[1])
            best = int(np.argmin(d))
            if d[best] < 1e-3:
                out[row - first] = best
                continue
            if math.hypot(target[0] - goal.x, target[1] - goal.y) < 1e-3:
                out[row - first] = k
                continue
        out[row - first] = j
    return out, done

def _nearest_on_polygon(vertices: np.ndarray, p: np.ndarray) -> np.ndarray:
    best, best_d = vertices[0], math.inf
    for a, b in zip(vertices, np.roll(vertices, -1, axis=0)):
        ab = b - a
        t = float(np.clip(np.dot(p - a, ab) / max(float(ab @ ab), 1e-18), 0.0, 1.0))
        q = a + t * ab
        d = float(np.hypot(*(p - q)))
        if d < best_d:
            best, best_d = q, d
    return best


def contact_points(world: "World", trajectory: "Trajectory", samples: "RunSamples") -> np.ndarray:
    """Where each contact happened (M×2 [m]): the point of the obstacle (or arena wall)
    nearest the robot at the contact time; the robot centre if the obstacle is unknown."""
    return _contact_points(world, np.asarray(trajectory.contacts, dtype=float).reshape(-1, 3), samples)


def _contact_points(world: "World", contacts: np.ndarray, samples: "RunSamples") -> np.ndarray:
    out = np.empty((len(contacts), 2))
    movable = [i for i, o in enumerate(world.obstacles) if o.movable]
    xmin, ymin, xmax, ymax = world.bounds
    for m, (t, index, _) in enumerate(contacts):
        x, y, _ = samples.pose_at(t)
        p = np.array([x, y])
        i = int(index)
        q = p
        if i < 0:
            cands = [(x - xmin, (xmin, y)), (xmax - x, (xmax, y)), (y - ymin, (x, ymin)), (ymax - y, (x, ymax))]
            q = np.array(min(cands)[1])
        elif i < len(world.obstacles):
            o = world.obstacles[i]
            if o.kind == "circle":
                v = p - np.asarray(o.center)
                n = float(np.hypot(*v))
                q = np.asarray(o.center) + (v / n * o.radius if n > 0 else 0.0)
            elif o.movable and samples.has_boxes:
                box = samples.boxes_at(t)[movable.index(i)]
                q = _nearest_on_polygon(box_vertices(o.size, box), p)
            else:
                q = _nearest_on_polygon(np.asarray(o.vertices), p)
        out[m] = q
    return out
