"""Lab 4 reference solution: a state machine that drives the feedback controller through waypoints.

Plain Python (the grader runs it on its own, without the sandbox package). Conventions: x right,
y up, z out of the table, θ counter-clockwise from +x; metres, seconds, radians.

States: "driving" towards waypoint i, "arrived" (the last waypoint reached in position and
heading), "stuck" (no progress for a while: stop rather than push against a wall). The goal
criterion per waypoint: a pass-through waypoint (heading None) counts as passed within
PASS_DISTANCE or once the robot crosses the line through it square to its leg; the last one is
the goal pose, reached with the go-to-pose law of lab 3. When a course withholds the true pose
(obs["pose"] is None after the first tick) the controller keeps its own estimate from the encoders.
"""

import math

# the go-to-pose law of lab 3
P1, P2, P3 = 1.5, 3.0, 3.0  # gains [1/s]
MAX_FORWARD_FRACTION = 0.8  # cap on ẋ as a fraction of the top speed
MIN_FORWARD_FRACTION = 0.08  # floor on ẋ while driving to the goal
TURN_THRESHOLD = 0.6  # [rad] |α| above this: turn on the spot first
HEADING_BLEND_DISTANCE = 0.08  # [m] within this, η takes over from α
ARRIVE_DISTANCE = 0.004  # [m]
LEAVE_DISTANCE = 0.008  # [m]
ARRIVE_HEADING = 0.02  # [rad]
MIN_TURN_RATE_FRACTION = 0.05

# the state machine
PASS_DISTANCE = 0.01  # [m] a gentle pass-through waypoint counts as passed within this
SLOW_DOWN_DISTANCE = 0.06  # [m] approach a sharp corner like a goal from this distance
SHARP_TURN = 0.35  # [rad] a change of direction above this is a sharp corner
STUCK_TIME = 6.0  # [s] without STUCK_PROGRESS less left to do → stuck
STUCK_PROGRESS = 0.01  # [m] of distance, or of turning at the robot's own turn rate


def wrap(angle):
    """An angle in radians wrapped into (−π, π]."""
    wrapped = math.fmod(angle + math.pi, 2.0 * math.pi)
    if wrapped <= 0.0:
        wrapped += 2.0 * math.pi
    return wrapped - math.pi


def inverse_kinematics(x_dot, theta_dot, r, d):
    half_turn = theta_dot * d / 2.0
    return (x_dot - half_turn) / r, (x_dot + half_turn) / r


def scale_to_limit(left, right, limit):
    largest = max(abs(left), abs(right))
    if largest <= limit:
        return left, right
    factor = limit / largest  # min/max below only catch rounding one ulp above the limit
    return max(-limit, min(limit, left * factor)), max(-limit, min(limit, right * factor))


def odometry_from_encoders(pose, delta_ticks_l, delta_ticks_r, ticks_per_rev, r, d):
    """Lab 1: dead reckoning from encoder increments (midpoint rule)."""
    x, y, theta = pose
    s_l = r * 2.0 * math.pi * delta_ticks_l / ticks_per_rev
    s_r = r * 2.0 * math.pi * delta_ticks_r / ticks_per_rev
    distance, turn = (s_l + s_r) / 2.0, (s_r - s_l) / d
    mid = theta + turn / 2.0
    return [x + distance * math.cos(mid), y + distance * math.sin(mid), wrap(theta + turn)]


class WaypointController:
    """``step(obs) -> [φ̇_L, φ̇_R]`` through ``waypoints`` ([x, y, θ or None]; the last is the goal)."""

    def __init__(self, robot, waypoints):
        if not waypoints:
            raise ValueError("need at least one waypoint")
        self.robot = robot
        self.r, self.d = robot["wheel_radius"], robot["axle_length"]
        self.limit = robot["max_wheel_speed"]
        self.v_max = self.r * self.limit
        self.w_max = 2.0 * self.r * self.limit / self.d
        self.waypoints = [list(w) for w in waypoints]
        self.index = 0  # the waypoint we drive to
        self.state = "driving"
        self.previous = None  # where the current leg began (set on the first tick)
        self.aligning = False
        self.best, self.best_time = math.inf, 0.0
        self.pose = None  # our pose estimate when the course withholds the true pose
        self.last_ticks = None

    @property
    def target(self):
        return self.waypoints[self.index]

    # --- pose: the true one, or dead reckoning --------------------------------------------------

    def _pose(self, obs):
        ticks = obs["encoders"]
        if obs["pose"] is not None:
            self.pose = list(obs["pose"])
        elif self.pose is None:
            raise ValueError("no pose on the first tick: cannot start dead reckoning")
        else:
            dl, dr = ticks[0] - self.last_ticks[0], ticks[1] - self.last_ticks[1]
            robot = self.robot
            self.pose = odometry_from_encoders(self.pose, dl, dr, robot["encoder_ticks_per_rev"], self.r, self.d)
        self.last_ticks = list(ticks)
        return self.pose

    # --- the feedback law of lab 3, with a pass-through mode ----------------------------------

    def _feedback(self, pose, goal, final, aligning):
        """(φ̇_L, φ̇_R, phase). ``goal[2]`` None: position only. ``final`` False: a point driven
        through at cruising speed, without slowing down."""
        x, y, theta = pose
        dx, dy = goal[0] - x, goal[1] - y
        rho = math.hypot(dx, dy)
        alpha = wrap(math.atan2(dy, dx) - theta) if rho > 0.0 else 0.0
        has_heading = final and goal[2] is not None
        eta = wrap(goal[2] - theta) if has_heading else 0.0
        w_min = MIN_TURN_RATE_FRACTION * self.w_max
        close = rho < (LEAVE_DISTANCE if aligning else ARRIVE_DISTANCE)
        if final and close:
            if not has_heading or abs(eta) < ARRIVE_HEADING:
                return 0.0, 0.0, "done"
            x_dot, theta_dot, phase = 0.0, math.copysign(max(abs(P3 * eta), w_min), eta), "align"
        elif abs(alpha) > TURN_THRESHOLD:
            x_dot, theta_dot, phase = 0.0, math.copysign(max(abs(P2 * alpha), w_min), alpha), "turn"
        else:
            if final:
                x_dot = min(P1 * rho, MAX_FORWARD_FRACTION * self.v_max)
                x_dot = max(x_dot, MIN_FORWARD_FRACTION * self.v_max)
            else:
                x_dot = MAX_FORWARD_FRACTION * self.v_max
            x_dot *= math.cos(alpha)
            # α's weight falls near the goal but comes back when the bearing error grows again
            weight = min(1.0, max(rho / HEADING_BLEND_DISTANCE, 2.0 * abs(alpha) / TURN_THRESHOLD)) \
                if has_heading else 1.0
            theta_dot = P2 * alpha * weight + P3 * eta * (1.0 - weight)
            phase = "drive"
        left, right = inverse_kinematics(x_dot, theta_dot, self.r, self.d)
        left, right = scale_to_limit(left, right, self.limit)
        return left, right, phase

    # --- the state machine --------------------------------------------------------------------

    def _passed(self, pose):
        """Within PASS_DISTANCE, or beyond the line through the waypoint square to its leg."""
        tx, ty = self.target[0], self.target[1]
        # a sharp corner is passed only close to its vertex, so the robot does not cut it
        near = ARRIVE_DISTANCE if self._corner_is_sharp() else PASS_DISTANCE
        if math.hypot(tx - pose[0], ty - pose[1]) < near:
            return True
        lx, ly = tx - self.previous[0], ty - self.previous[1]
        return lx * (pose[0] - tx) + ly * (pose[1] - ty) > 0.0

    def _corner_is_sharp(self):
        if self.index + 1 >= len(self.waypoints):
            return True
        a, b, c = self.previous, self.target, self.waypoints[self.index + 1]
        h1 = math.atan2(b[1] - a[1], b[0] - a[0])
        h2 = math.atan2(c[1] - b[1], c[0] - b[0])
        return abs(wrap(h2 - h1)) > SHARP_TURN

    def _remaining(self, pose, target, final, distance):
        """What is left of this leg [m]: the distance plus the turning still needed, a radian
        weighing what the robot drives in the time it takes to turn it (v_max / ω_max). So a
        slow robot turning on the spot makes progress. Far off, the turning is the bearing
        error plus (for the goal) the turn from the arrival direction to the goal heading; close
        to the goal it is the heading error, never more than the far measure."""
        has_heading = final and target[2] is not None
        if has_heading and distance < 2 * LEAVE_DISTANCE:
            turn = abs(wrap(target[2] - pose[2]))
        else:
            bearing = math.atan2(target[1] - pose[1], target[0] - pose[0])
            turn = abs(wrap(bearing - pose[2]))
            if has_heading:
                turn += abs(wrap(target[2] - bearing))
        return distance + turn * self.v_max / self.w_max

    def step(self, obs):
        pose = self._pose(obs)
        if self.previous is None:
            self.previous = pose[:2]
        if self.state in ("arrived", "stuck"):
            return [0.0, 0.0]
        last = len(self.waypoints) - 1
        while self.index < last and self._passed(pose):
            self.previous = self.target[:2]
            self.index += 1
            self.best = math.inf
        final = self.index == last
        target = self.target
        distance = math.hypot(target[0] - pose[0], target[1] - pose[1])
        progress = self._remaining(pose, target, final, distance)
        if progress < self.best - STUCK_PROGRESS:
            self.best, self.best_time = progress, obs["t"]
        elif obs["t"] - self.best_time > STUCK_TIME:
            self.state = "stuck"
            return [0.0, 0.0]
        # A pass-through waypoint before a sharp corner is approached like a goal (slowing down),
        # so the robot turns near the planned vertex instead of cutting the corner.
        slow = final or (distance < SLOW_DOWN_DISTANCE and self._corner_is_sharp())
        goal = target if final else [target[0], target[1], None]
        left, right, phase = self._feedback(pose, goal, slow, self.aligning)
        if not final and phase == "done":
            # close enough to a pass-through point: it counts as passed on the next tick
            left, right, phase = self._feedback(pose, goal, False, False)
        self.aligning = final and phase in ("align", "done")
        if final and phase == "done":
            self.state = "arrived"
        return [left, right]
