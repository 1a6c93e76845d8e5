"""The :class:`World` (bounds, obstacles, start, goal, waypoints, settings) and its TOML format.

World files are TOML: it is in the standard library (``tomllib``), it takes comments, and it
has no implicit typing (YAML reads ``no`` as false and ``1e3`` as a string). The format is
documented in ``worlds/README.md``. Every error names the file, the field and what was expected.
Finding a world by name and reading ROS maps is :mod:`sandbox.world`'s (import from there).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from .contracts import short_repr
from .errors import FieldError
from .fields import FieldReader
from .geometry import Pose, circle_signed_distances, is_convex, polygon_area, polygon_signed_distances, wrap_angle
from .robots import Robot, get_robot

__all__ = ["OBSTACLE_KINDS", "Obstacle", "World", "WorldError", "WorldSettings", "parse_world", "read_text",
           "world_from_dict"]

OBSTACLE_KINDS = ("rect", "polygon", "circle", "wall", "box")


class WorldError(FieldError):
    """A world file that cannot be used. ``str()`` is one line: file, field, what was expected."""


@dataclass(frozen=True)
class Obstacle:
    """One obstacle. Polygonal kinds (rect, polygon, wall, box) carry counter-clockwise
    ``vertices`` [m]; a circle carries ``center`` and ``radius`` [m]. Boxes are movable."""

    kind: str
    index: int
    name: str
    vertices: tuple[tuple[float, float], ...] = ()
    center: tuple[float, float] = (0.0, 0.0)
    radius: float = 0.0
    angle: float = 0.0  # [rad], rect and box
    size: tuple[float, float] = (0.0, 0.0)  # [m], rect and box
    mass: float = 0.0  # [kg], boxes only
    friction: float = 0.0  # box–floor friction coefficient μ, boxes only

    @property
    def movable(self) -> bool:
        return self.kind == "box"

    @property
    def label(self) -> str:
        return f"obstacles[{self.index}]" + (f" '{self.name}'" if self.name else "")

    def signed_distance(self, points: np.ndarray) -> np.ndarray:
        """Signed distance [m] from N points (N×2): negative inside."""
        if self.kind == "circle":
            return circle_signed_distances(points, self.center, self.radius)
        return polygon_signed_distances(points, np.asarray(self.vertices))

    def extent(self) -> tuple[float, float, float, float]:
        """Axis-aligned bounding box (xmin, ymin, xmax, ymax) [m]."""
        if self.kind == "circle":
            (cx, cy), r = self.center, self.radius
            return cx - r, cy - r, cx + r, cy + r
        v = np.asarray(self.vertices)
        return float(v[:, 0].min()), float(v[:, 1].min()), float(v[:, 0].max()), float(v[:, 1].max())


@dataclass(frozen=True)
class WorldSettings:
    """Per-world settings, with units."""

    physics_hz: int = 200  # physics steps per second
    control_hz: int = 20  # controller calls per second
    time_limit: float = 60.0  # [s] for a run on this course
    position_tolerance: float = 0.01  # [m] goal reached when within this distance...
    heading_tolerance: float = 0.05  # [rad] ...and this heading error
    encoder_noise: float = 0.0  # std of encoder noise [ticks per control period]
    safety_margin: float = 0.01  # [m] extra clearance the planner keeps beyond the footprint
    plan_through_boxes: bool = False  # the planner treats movable boxes as free space (to be pushed)


@dataclass(frozen=True)
class World:
    """A validated obstacle course. Bounds are (xmin, ymin, xmax, ymax) [m]."""

    name: str
    description: str
    bounds: tuple[float, float, float, float]
    obstacles: tuple[Obstacle, ...]
    start: Pose
    goal: Pose
    robot_name: str = "e-puck"
    waypoints: tuple[Pose, ...] = ()
    settings: WorldSettings = field(default_factory=WorldSettings)
    source: str = "<memory>"
    scale: float = 1.0  # how much this course was scaled from its file (see ``scaled``)

    @property
    def robot(self) -> Robot:
        return get_robot(self.robot_name)

    @property
    def size(self) -> tuple[float, float]:
        xmin, ymin, xmax, ymax = self.bounds
        return xmax - xmin, ymax - ymin

    def clearance(self, points: np.ndarray, include_movable: bool = True) -> np.ndarray:
        """Distance [m] from N points (N×2) to the nearest obstacle or arena wall; negative inside."""
        points = np.atleast_2d(np.asarray(points, dtype=float))
        xmin, ymin, xmax, ymax = self.bounds
        best = np.minimum.reduce(
            [points[:, 0] - xmin, xmax - points[:, 0], points[:, 1] - ymin, ymax - points[:, 1]]
        )
        for obstacle in self.obstacles:
            if include_movable or not obstacle.movable:
                best = np.minimum(best, obstacle.signed_distance(points))
        return best

    def nearest_obstacle(self, point: tuple[float, float]) -> tuple[str, float]:
        """(label, signed distance [m]) of the obstacle or wall nearest a point."""
        p = np.array([point], dtype=float)
        xmin, ymin, xmax, ymax = self.bounds
        best = ("the arena wall", float(min(p[0, 0] - xmin, xmax - p[0, 0], p[0, 1] - ymin, ymax - p[0, 1])))
        for obstacle in self.obstacles:
            d = float(obstacle.signed_distance(p)[0])
            if d < best[1]:
                best = (obstacle.label, d)
        return best

    def placement_problem(self, pose: Pose, radius: float) -> str | None:
        """What is wrong with a robot of ``radius`` [m] at ``pose`` (outside the bounds, or its
        footprint over an obstacle or wall), as "expected …"; None when it may stand there."""
        xmin, ymin, xmax, ymax = self.bounds
        if not (xmin <= pose.x <= xmax and ymin <= pose.y <= ymax):
            return f"expected a position inside the bounds {list(self.bounds)}, got ({pose.x:g}, {pose.y:g})"
        what, distance = self.nearest_obstacle((pose.x, pose.y))
        if distance < radius:
            return (f"expected the robot's footprint (radius {radius * 1000:.0f} mm) clear of obstacles; "
                    f"at ({pose.x:g}, {pose.y:g}) it overlaps {what}")
        return None

    def with_robot(self, robot_name: str) -> "World":
        """The same course for another robot preset (validated again for its footprint)."""
        world = replace(self, robot_name=get_robot(robot_name).name)
        _check_poses(world, world.source)
        return world

    def with_poses(self, start: Pose | None = None, goal: Pose | None = None) -> "World":
        """The same course from another start and/or to another goal (validated again)."""
        world = replace(self, start=start or self.start, goal=goal or self.goal)
        _check_poses(world, world.source)
        return world

    def as_run(self, meta: dict) -> "World":
        """This course as a recorded run had it: scaled, with the run's start, goal and robot
        (``Trajectory.meta`` keys world_scale, start, goal, robot)."""
        world = self.scaled(meta["world_scale"] / self.scale) if meta.get("world_scale", self.scale) != self.scale else self
        changes: dict[str, Any] = {}
        for key in ("start", "goal"):
            if isinstance(meta.get(key), (list, tuple)) and len(meta[key]) == 3:
                changes[key] = Pose(*map(float, meta[key]))
        if isinstance(meta.get("robot"), str):
            changes["robot_name"] = meta["robot"]
        return replace(world, **changes) if changes else world

    def scaled(self, factor: float) -> "World":
        """Every length multiplied by ``factor`` (bounds, obstacles, poses, tolerances); the time
        limit grows with it. Masses are kept."""
        k = float(factor)
        if not (math.isfinite(k) and k > 0):
            raise ValueError(f"scale factor must be a positive number, got {factor!r}")

        def pose(p: Pose) -> Pose:
            return Pose(p.x * k, p.y * k, p.theta)

        def obstacle(o: Obstacle) -> Obstacle:
            return replace(o, vertices=tuple((x * k, y * k) for x, y in o.vertices),
                           center=(o.center[0] * k, o.center[1] * k), radius=o.radius * k,
                           size=(o.size[0] * k, o.size[1] * k))

        s = self.settings
        settings = replace(s, time_limit=s.time_limit * k, position_tolerance=s.position_tolerance * k,
                           safety_margin=s.safety_margin * k)
        return replace(self, bounds=tuple(b * k for b in self.bounds), obstacles=tuple(map(obstacle, self.obstacles)),
                       start=pose(self.start), goal=pose(self.goal), waypoints=tuple(map(pose, self.waypoints)),
                       settings=settings, name=self.name if k == 1 else f"{self.name}×{k:.3g}",
                       scale=self.scale * k)

    def fitted_to(self, robot_name: str) -> "World":
        """This course for another robot, scaled by the ratio of footprints when the robot is
        larger than the course's own, and with the time limit stretched for a slower robot."""
        robot = get_robot(robot_name)
        own = self.robot
        factor = max(1.0, robot.radius / own.radius)
        world = self.scaled(factor) if factor > 1.0 else self
        slower = max(1.0, own.max_speed / robot.max_speed)
        world = replace(world, robot_name=robot.name,
                        settings=replace(world.settings, time_limit=world.settings.time_limit * slower))
        _check_poses(world, world.source)
        return world

    def summary(self) -> str:
        """A few human-readable lines about this course."""
        w, h = self.size
        kinds: dict[str, int] = {}
        for o in self.obstacles:
            kinds[o.kind] = kinds.get(o.kind, 0) + 1
        obstacle_text = ", ".join(f"{n} {k}" for k, n in sorted(kinds.items())) or "none"
        s = self.settings
        lines = [
            f"{self.name}: {self.description}",
            f"  file:       {self.source}",
            f"  arena:      {w:.2f} m × {h:.2f} m, bounds [{', '.join(f'{b:.4g}' for b in self.bounds)}] m",
            f"  robot:      {self.robot.describe()}",
            f"  start:      {self.start}",
            f"  goal:       {self.goal}",
            f"  obstacles:  {len(self.obstacles)} ({obstacle_text})",
            f"  waypoints:  {len(self.waypoints)}" + (" (fixed in the file)" if self.waypoints else " (planned)"),
            f"  rates:      physics {s.physics_hz} Hz, control {s.control_hz} Hz; time limit {s.time_limit:.0f} s",
            f"  tolerance:  {s.position_tolerance * 1000:.3g} mm, {s.heading_tolerance:.3g} rad",
        ]
        return "\n".join(lines)


def read_text(path: Path) -> str:
    """A world (or map) file's text; a missing or unreadable file is a one-line WorldError."""
    try:
        return path.read_text(encoding="utf-8")
    except OSError as exc:
        raise WorldError(str(path), "file", f"expected a readable file ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise WorldError(str(path), "file", "expected UTF-8 text") from None


def parse_world(text: str, source: str = "<string>", default_name: str = "world") -> World:
    """Parse and validate the TOML text of a world file."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise WorldError(source, "TOML", f"expected valid TOML ({exc})") from None
    return world_from_dict(data, source=source, default_name=default_name)


_TOP_KEYS = {"name", "description", "robot", "bounds", "start", "goal", "waypoints", "obstacles", "settings"}
_POSE_KEYS = {"x", "y", "heading_deg"}
_OBSTACLE_KEYS = {
    "rect": ({"type", "center", "size"}, {"name", "angle_deg"}),
    "box": ({"type", "center", "size", "mass"}, {"name", "angle_deg", "friction"}),
    "circle": ({"type", "center", "radius"}, {"name"}),
    "polygon": ({"type", "points"}, {"name"}),
    "wall": ({"type", "from", "to"}, {"name", "thickness"}),
}
_SETTINGS_TYPES = {
    "physics_hz": int,
    "control_hz": int,
    "time_limit": float,
    "position_tolerance": float,
    "heading_tolerance": float,
    "encoder_noise": float,
    "safety_margin": float,
    "plan_through_boxes": bool,
}


class _Reader(FieldReader):
    """The field reader, plus the world file's pose table."""

    def __init__(self, source: str):
        super().__init__(source, WorldError)

    def pose(self, value: Any, where: str, heading_required: bool = True) -> Pose:
        """{x, y, heading_deg} → Pose; a waypoint may leave its heading out (then θ is NaN)."""
        required = {"x", "y", "heading_deg"} if heading_required else {"x", "y"}
        table = self.table(value, where, required, _POSE_KEYS - required)
        x = self.number(table["x"], f"{where}.x")
        y = self.number(table["y"], f"{where}.y")
        if "heading_deg" not in table:
            return Pose(x, y, math.nan)
        heading = self.number(table["heading_deg"], f"{where}.heading_deg")
        return Pose(x, y, wrap_angle(math.radians(heading)))


def world_from_dict(data: dict, source: str = "<dict>", default_name: str = "world") -> World:
    """Validate a parsed world table and build the :class:`World`."""
    read = _Reader(source)
    read.table(data, "", {"bounds", "start", "goal"}, _TOP_KEYS)
    name = read.string(data.get("name", default_name), "name")
    description = read.string(data.get("description", ""), "description")
    robot_name = read.string(data.get("robot", "e-puck"), "robot")
    try:
        robot_name = get_robot(robot_name).name
    except KeyError as exc:
        raise read.fail("robot", str(exc.args[0]).replace(f"unknown robot {robot_name!r}: ", "")) from None

    bounds_value = data["bounds"]
    if not isinstance(bounds_value, list) or len(bounds_value) != 4:
        raise read.fail("bounds", f"expected [xmin, ymin, xmax, ymax] in metres, got {short_repr(bounds_value)}")
    bounds = tuple(read.number(v, f"bounds[{i}]") for i, v in enumerate(bounds_value))
    if bounds[2] <= bounds[0] or bounds[3] <= bounds[1]:
        raise read.fail("bounds", f"expected xmax > xmin and ymax > ymin, got {list(bounds)}")

    settings = _read_settings(read, data.get("settings", {}))
    obstacles_value = data.get("obstacles", [])
    if not isinstance(obstacles_value, list):
        raise read.fail("obstacles", f"expected an array of tables ([[obstacles]]), got {short_repr(obstacles_value)}")
    obstacles = tuple(_read_obstacle(read, o, i) for i, o in enumerate(obstacles_value))

    start = read.pose(data["start"], "start")
    goal = read.pose(data["goal"], "goal")
    waypoints_value = data.get("waypoints", [])
    if not isinstance(waypoints_value, list):
        raise read.fail("waypoints", f"expected an array of {{x, y[, heading_deg]}} tables, got {short_repr(waypoints_value)}")
    waypoints = tuple(read.pose(w, f"waypoints[{i}]", heading_required=False) for i, w in enumerate(waypoints_value))

    world = World(
        name=name,
        description=description,
        bounds=bounds,  # type: ignore[arg-type]
        obstacles=obstacles,
        start=start,
        goal=goal,
        robot_name=robot_name,
        waypoints=waypoints,
        settings=settings,
        source=source,
    )
    for obstacle in obstacles:
        xmin, ymin, xmax, ymax = obstacle.extent()
        eps = 1e-9
        if xmin < bounds[0] - eps or ymin < bounds[1] - eps or xmax > bounds[2] + eps or ymax > bounds[3] + eps:
            raise read.fail(f"{obstacle.label}", f"expected inside the bounds {list(bounds)}, extends to "
                            f"[{xmin:.3g}, {ymin:.3g}, {xmax:.3g}, {ymax:.3g}]")
    _check_poses(world, source)
    return world


def _read_settings(read: _Reader, value: Any) -> WorldSettings:
    table = read.table(value, "settings", set(), set(_SETTINGS_TYPES))
    values: dict[str, Any] = {}
    for key, kind in _SETTINGS_TYPES.items():
        if key in table:
            where = f"settings.{key}"
            if kind is bool:
                values[key] = read.boolean(table[key], where)
            elif kind is int:
                values[key] = read.integer(table[key], where, minimum=1)
            elif key in ("encoder_noise", "safety_margin"):
                values[key] = read.number(table[key], where, nonnegative=True)
            else:
                values[key] = read.number(table[key], where, positive=True)
    settings = WorldSettings(**values)
    if settings.physics_hz % settings.control_hz != 0:
        raise read.fail("settings.control_hz", f"expected a divisor of physics_hz ({settings.physics_hz}), got {settings.control_hz}")
    return settings


def _read_obstacle(read: _Reader, value: Any, index: int) -> Obstacle:
    where = f"obstacles[{index}]"
    if not isinstance(value, dict):
        raise read.fail(where, f"expected a table, got {short_repr(value)}")
    kind = value.get("type")
    if kind not in OBSTACLE_KINDS:
        raise read.fail(f"{where}.type", f"expected one of {', '.join(OBSTACLE_KINDS)}, got {short_repr(kind)}")
    required, optional = _OBSTACLE_KEYS[kind]
    read.table(value, where, required, optional)
    name = read.string(value.get("name", ""), f"{where}.name")
    common = dict(kind=kind, index=index, name=name)

    if kind == "circle":
        center = read.point(value["center"], f"{where}.center")
        radius = read.number(value["radius"], f"{where}.radius", positive=True)
        return Obstacle(center=center, radius=radius, **common)
    if kind in ("rect", "box"):
        center = read.point(value["center"], f"{where}.center")
        size = read.point(value["size"], f"{where}.size")
        if size[0] <= 0 or size[1] <= 0:
            raise read.fail(f"{where}.size", f"expected [width, height] > 0 in metres, got {list(size)}")
        angle = math.radians(read.number(value.get("angle_deg", 0.0), f"{where}.angle_deg"))
        vertices = _rectangle(center, size, angle)
        extra: dict[str, Any] = {}
        if kind == "box":
            extra["mass"] = read.number(value["mass"], f"{where}.mass", positive=True)
            extra["friction"] = read.number(value.get("friction", 0.5), f"{where}.friction", nonnegative=True)
        return Obstacle(vertices=vertices, center=center, angle=angle, size=size, **common, **extra)
    if kind == "wall":
        a = read.point(value["from"], f"{where}.from")
        b = read.point(value["to"], f"{where}.to")
        thickness = read.number(value.get("thickness", 0.01), f"{where}.thickness", positive=True)
        length = math.dist(a, b)
        if length <= 0:
            raise read.fail(f"{where}.to", "expected a point different from 'from'")
        center = ((a[0] + b[0]) / 2, (a[1] + b[1]) / 2)
        angle = math.atan2(b[1] - a[1], b[0] - a[0])
        return Obstacle(vertices=_rectangle(center, (length, thickness), angle), center=center,
                        angle=angle, size=(length, thickness), **common)
    # polygon
    points_value = value["points"]
    if not isinstance(points_value, list) or len(points_value) < 3:
        raise read.fail(f"{where}.points", f"expected at least three [x, y] points, got {short_repr(points_value)}")
    points = np.array([read.point(p, f"{where}.points[{i}]") for i, p in enumerate(points_value)])
    area = polygon_area(points)
    if abs(area) < 1e-10:
        raise read.fail(f"{where}.points", "expected a polygon with a positive area")
    if not is_convex(points):
        raise read.fail(f"{where}.points", "expected a convex polygon; split a concave shape into several polygons")
    if area < 0:
        points = points[::-1]
    center = tuple(points.mean(axis=0))
    return Obstacle(vertices=tuple(map(tuple, points.tolist())), center=center, **common)  # type: ignore[arg-type]


def _rectangle(center: tuple[float, float], size: tuple[float, float], angle: float) -> tuple[tuple[float, float], ...]:
    """The four counter-clockwise corners [m] of a rotated rectangle."""
    c, s = math.cos(angle), math.sin(angle)
    hw, hh = size[0] / 2, size[1] / 2
    corners = [(-hw, -hh), (hw, -hh), (hw, hh), (-hw, hh)]
    return tuple((center[0] + c * x - s * y, center[1] + s * x + c * y) for x, y in corners)


def _check_poses(world: World, source: str) -> None:
    """Start, goal and waypoints must lie in the bounds with the robot's footprint clear of obstacles."""
    named = [("start", world.start), ("goal", world.goal)] + [(f"waypoints[{i}]", w) for i, w in enumerate(world.waypoints)]
    for label, pose in named:
        problem = world.placement_problem(pose, world.robot.radius)
        if problem:
            raise WorldError(source, label, problem)
