"""The pymunk world: the only module that imports pymunk.

Top-down physics (no gravity in the plane). The chassis is a dynamic disc. Each drive wheel
touches the floor through a friction-limited velocity constraint, the pattern of pymunk's
``examples/tank.py``: a :class:`pymunk.PivotJoint` between the chassis (anchored at the wheel's
contact point) and a kinematic "floor patch" body that moves at the wheel's rim velocity, with
``max_bias = 0`` (velocity only, no position correction) and ``max_force`` = μ·N of that wheel.
Below the limit the contact point moves with the rim (no sideways sliding, non-holonomic);
above it the wheel slides. Movable boxes get the same kind of floor friction against the static
body. Motors follow the commanded wheel speeds within the speed and acceleration limits.
"""

from __future__ import annotations

import math
import functools
from dataclasses import dataclass

import pymunk
from pymunk._chipmunk import ffi as _ffi, lib as _lib

from .geometry import Pose, wrap_angle
from .robots import GRAVITY, Robot
from .world import World

__all__ = ["ARENA_WALL", "FIRST_OBSTACLE_TYPE", "PhysicsSettings", "PhysicsWorld", "ROBOT_TYPE"]


ROBOT_TYPE = 1  # collision type of the chassis; obstacle i has type FIRST_OBSTACLE_TYPE + 1 + i
FIRST_OBSTACLE_TYPE = 2  # the arena walls; each obstacle gets its own type so contacts name it cheaply
ARENA_WALL = -1  # obstacle index reported for the arena boundary
_BOUNDARY_THICKNESS = 0.05  # [m] arena walls are slabs outside the bounds
_SLIP_SPEED = 0.002  # [m/s] contact-point speed relative to the rim above which a wheel slips
_SENSOR_FILTER = pymunk.ShapeFilter(categories=0b10, mask=0b01)  # rays see obstacles, not the robot
_SENSOR_FILTER_C = _ffi.new("cpShapeFilter *", tuple(_SENSOR_FILTER))[0]
_OBSTACLE_FILTER = pymunk.ShapeFilter(categories=0b01)
_ROBOT_FILTER = pymunk.ShapeFilter(categories=0b10)


@dataclass(frozen=True)
class PhysicsSettings:
    """Solver settings. Lengths in metres."""

    collision_slop: float = 1e-4  # [m] allowed overlap, kept far below the 2 mm budget
    iterations: int = 20  # solver iterations per step


class PhysicsWorld:
    """The pymunk model of one world and one robot. Step it with :meth:`step`."""

    def __init__(self, world: World, robot: Robot, settings: PhysicsSettings = PhysicsSettings()):
        self.world, self.robot = world, robot
        space = pymunk.Space()
        space.gravity = (0.0, 0.0)
        space.collision_slop = settings.collision_slop
        space.iterations = settings.iterations
        self.space = space

        self.boxes: list[pymunk.Body] = []
        self._add_boundary()
        for obstacle in world.obstacles:
            if obstacle.movable:
                self._add_box(obstacle)
            else:
                self._add_static(obstacle)

        self.chassis = self._add_robot(world.start)
        self._contact_events: list[tuple[float, int, float]] = []
        self._bumped = False
        self.time = 0.0
        for index in range(ARENA_WALL, len(world.obstacles)):
            space.on_collision(ROBOT_TYPE, FIRST_OBSTACLE_TYPE + 1 + index, post_solve=self._on_contact, data=index)

        # motor state: the wheel speeds actually turning [rad/s], their targets, and shaft angles
        self.wheel_speed = [0.0, 0.0]
        self.target_speed = [0.0, 0.0]
        self.wheel_angle = [0.0, 0.0]
        self._ray_info = _ffi.new("cpSegmentQueryInfo *")  # reused by every ray

    # --- construction ------------------------------------------------------------------------

    def _static_shape(self, shape: pymunk.Shape, index: int) -> None:
        shape.collision_type = FIRST_OBSTACLE_TYPE + 1 + index
        shape.filter = _OBSTACLE_FILTER
        shape.friction = 0.5
        shape.elasticity = 0.0
        self.space.add(shape)

    def _add_boundary(self) -> None:
        xmin, ymin, xmax, ymax = self.world.bounds
        t = _BOUNDARY_THICKNESS
        slabs = [
            (xmin - t, ymin - t, xmax + t, ymin),
            (xmin - t, ymax, xmax + t, ymax + t),
            (xmin - t, ymin, xmin, ymax),
            (xmax, ymin, xmax + t, ymax),
        ]
        body = self.space.static_body
        for x0, y0, x1, y1 in slabs:
            self._static_shape(pymunk.Poly(body, [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]), ARENA_WALL)

    def _add_static(self, obstacle) -> None:
        body = self.space.static_body
        if obstacle.kind == "circle":
            shape = pymunk.Circle(body, obstacle.radius, obstacle.center)
        else:
            shape = pymunk.Poly(body, obstacle.vertices)
        self._static_shape(shape, obstacle.index)

    def _add_box(self, obstacle) -> None:
        w, h = obstacle.size
        body = pymunk.Body(obstacle.mass, pymunk.moment_for_box(obstacle.mass, (w, h)))
        body.position = obstacle.center
        body.angle = obstacle.angle
        shape = pymunk.Poly.create_box(body, (w, h))
        shape.friction = 0.5
        self.space.add(body)
        self._static_shape(shape, obstacle.index)
        # floor friction of the box: linear (pivot) and angular (gear) velocity constraints to the floor
        normal = obstacle.mass * GRAVITY
        pivot = pymunk.PivotJoint(self.space.static_body, body, (0, 0), (0, 0))
        pivot.max_bias = 0.0
        pivot.max_force = obstacle.friction * normal
        gear = pymunk.GearJoint(self.space.static_body, body, 0.0, 1.0)
        gear.max_bias = 0.0
        # friction torque of a uniformly loaded rectangle ≈ μ·N·(mean distance to the centre)
        gear.max_force = obstacle.friction * normal * (w + h) / 4.0
        self.space.add(pivot, gear)
        self.boxes.append(body)

    def _add_robot(self, start: Pose) -> pymunk.Body:
        robot = self.robot
        moment = pymunk.moment_for_circle(robot.mass, 0.0, robot.radius)
        chassis = pymunk.Body(robot.mass, moment)
        chassis.position = (start.x, start.y)
        chassis.angle = start.theta
        shape = pymunk.Circle(chassis, robot.radius)
        shape.collision_type = ROBOT_TYPE
        shape.filter = _ROBOT_FILTER
        shape.friction = 0.3
        shape.elasticity = 0.0
        self.space.add(chassis, shape)

        half = robot.axle_length / 2.0
        self.wheel_offsets = ((0.0, half), (0.0, -half))  # left, right, in the chassis frame
        self.floor_patches: list[pymunk.Body] = []
        self.wheel_contacts: list[pymunk.PivotJoint] = []
        for offset in self.wheel_offsets:
            patch = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            patch.position = chassis.local_to_world(offset)
            contact = pymunk.PivotJoint(patch, chassis, (0.0, 0.0), offset)
            contact.max_bias = 0.0
            contact.max_force = robot.wheel_friction_force
            self.space.add(patch, contact)
            self.floor_patches.append(patch)
            self.wheel_contacts.append(contact)
        return chassis

    # --- stepping ------------------------------------------------------------------------------

    def _on_contact(self, arbiter: pymunk.Arbiter, space: pymunk.Space, index: int) -> None:
        ix, iy = arbiter.total_impulse
        self._contact_events.append((self.time, index, math.hypot(ix, iy)))
        self._bumped = True

    def set_wheel_targets(self, left: float, right: float) -> tuple[bool, bool]:
        """Set the motor targets [rad/s], saturated at the speed limit; returns which were clipped."""
        limit = self.robot.max_wheel_speed
        self.target_speed = [min(max(left, -limit), limit), min(max(right, -limit), limit)]
        return abs(left) > limit, abs(right) > limit

    def step(self, dt: float, count: int = 1) -> None:
        """Advance ``count`` physics steps of ``dt`` [s]: motors, wheel contacts, then pymunk."""
        r = self.robot.wheel_radius
        max_change = self.robot.max_wheel_accel * dt
        speed = self.wheel_speed
        angle = self.wheel_angle
        target_l, target_r = self.target_speed
        cos, sin = math.cos, math.sin
        # The hot loop calls Chipmunk through pymunk's own cffi handles: the Python property
        # wrappers cost more than the physics step itself. pymunk is pinned to 7.x for this.
        get_angle, set_velocity, space_step = _lib.cpBodyGetAngle, _lib.cpBodySetVelocity, self.space.step
        space = self.space
        if ("step" not in vars(space) and not (space._bodies_to_check or space._add_later or space._remove_later
                                                or space._post_step_callbacks)):
            # pymunk's own step with nothing for it to check, add, remove or call back afterwards:
            # Chipmunk's step itself (our contact callbacks only record, they change nothing in the space)
            space_step = functools.partial(_lib.cpSpaceStep, space._space)
        chassis = self.chassis._body
        patch_l, patch_r = (p._body for p in self.floor_patches)
        for _ in range(count):
            wl, wr = speed
            if wl != target_l:
                wl += min(max(target_l - wl, -max_change), max_change)
            if wr != target_r:
                wr += min(max(target_r - wr, -max_change), max_change)
            speed[0], speed[1] = wl, wr
            angle[0] += wl * dt
            angle[1] += wr * dt
            heading = get_angle(chassis)
            c, s = cos(heading), sin(heading)
            vl, vr = r * wl, r * wr
            set_velocity(patch_l, (c * vl, s * vl))
            set_velocity(patch_r, (c * vr, s * vr))
            space_step(dt)
            self.time += dt

    # --- reading the state ---------------------------------------------------------------------

    @property
    def pose(self) -> Pose:
        """The chassis pose; θ wrapped to (−π, π] (pymunk's body angle keeps counting turns)."""
        x, y = self.chassis.position
        return Pose(x, y, wrap_angle(self.chassis.angle))

    def wheel_slip(self) -> tuple[bool, bool]:
        """Whether each wheel's contact point is sliding relative to its rim velocity."""
        chassis = self.chassis
        heading = chassis.angle
        c, s = math.cos(heading), math.sin(heading)
        r = self.robot.wheel_radius
        result = []
        for offset, w in zip(self.wheel_offsets, self.wheel_speed):
            vx, vy = chassis.velocity_at_local_point(offset)
            rim = r * w
            result.append(math.hypot(vx - c * rim, vy - s * rim) > _SLIP_SPEED)
        return result[0], result[1]

    def take_contacts(self) -> tuple[bool, list[tuple[float, int, float]]]:
        """(bumped since the last call, contact events since the last call), then clear them."""
        bumped, events = self._bumped, self._contact_events
        self._bumped, self._contact_events = False, []
        return bumped, events

    def box_poses(self) -> list[tuple[float, float, float]]:
        return [(b.position.x, b.position.y, b.angle) for b in self.boxes]

    def raycast(self, angles: tuple[float, ...], max_range: float, origin_offset: float = 0.0) -> tuple[float, ...]:
        """Range [m] along each bearing (robot frame, rad) to the first obstacle; ``max_range`` if none.

        Rays start ``origin_offset`` [m] from the centre (the sensor sits on the rim) and ranges are
        measured from there.
        """
        x, y = self.chassis.position
        heading = self.chassis.angle
        # Space.segment_query_first's own C call, without the Python objects it builds per ray
        query, space, info, null = _lib.cpSpaceSegmentQueryFirst, self.space._space, self._ray_info, _ffi.NULL
        cos, sin = math.cos, math.sin
        ranges = []
        for a in angles:
            c, s = cos(heading + a), sin(heading + a)
            x0, y0 = x + c * origin_offset, y + s * origin_offset
            hit = query(space, (x0, y0), (x0 + c * max_range, y0 + s * max_range), 0.0, _SENSOR_FILTER_C, info)
            ranges.append(max_range if hit == null else info.alpha * max_range)
        return tuple(ranges)
