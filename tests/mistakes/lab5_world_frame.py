"""Lab 5 with the classic mistake: the sensor bearings are taken in the world frame (the
robot's heading added), so obstacles appear where they would be if the robot faced +x."""

import math


def wrap(angle):
    """Angle wrapped into (−π, π]."""
    return math.atan2(math.sin(angle), math.cos(angle))


def inverse_kinematics(x_dot, theta_dot, r, d):
    """(x_dot [m/s], theta_dot [rad/s]) → (phi_l, phi_r) [rad/s]."""
    return (x_dot - theta_dot * d / 2.0) / r, (x_dot + theta_dot * d / 2.0) / r


def obstacle_points(robot, obs):
    """Every range reading that hit something, as a point (x, y) [m]."""
    points = []
    heading = obs["pose"][2]
    ir = obs["ir"]
    if ir:
        offset, limit = robot["radius"], robot["ir_range"]
        for bearing, distance in zip(robot["ir_bearings"], ir):
            if distance < limit * 0.999:
                reach = offset + distance
                points.append((reach * math.cos(bearing + heading), reach * math.sin(bearing + heading)))
    lidar = obs["lidar"]
    if lidar:
        limit, n = robot["lidar_range"], len(lidar)
        for k, distance in enumerate(lidar):
            if distance < limit * 0.999:
                bearing = 2.0 * math.pi * k / n
                points.append((distance * math.cos(bearing + heading), distance * math.sin(bearing + heading)))
    return points


class Controller:
    """Bug2 to a goal position through unknown obstacles."""

    def __init__(self, robot, goal):
        self.robot = robot
        self.goal = goal
        self.gave_up = False
        radius = robot["radius"]
        self.gap = 0.7 * radius  # [m] kept between the rim and the obstacle being followed
        self.look = 1.2 * radius  # [m] how far ahead an obstacle blocks the way
        self.speed = robot["wheel_radius"] * robot["max_wheel_speed"]  # [m/s] top speed
        self.turn_rate = 2.0 * self.speed / robot["axle_length"]  # [rad/s] top spin rate
        self.side = 1  # +1: turn left at an obstacle and keep it on the right; −1: the mirror image
        self.mode = "go"
        self.start = None  # first pose: one end of the m-line
        self.hit = None  # where the robot met the obstacle it follows
        self.hit_distance = math.inf  # the goal's distance from there
        self.followed = 0.0  # [m] driven since the hit
        self.last = None
        self.backing = 0  # ticks left of backing off after a bump

    # --- geometry -------------------------------------------------------------------------------

    def distance_to_goal(self, pose):
        return math.hypot(self.goal[0] - pose[0], self.goal[1] - pose[1])

    def off_m_line(self, pose):
        """Distance [m] from the m-line (start to goal)."""
        sx, sy = self.start[0], self.start[1]
        gx, gy = self.goal[0], self.goal[1]
        length = math.hypot(gx - sx, gy - sy) or 1.0
        return abs((gx - sx) * (pose[1] - sy) - (gy - sy) * (pose[0] - sx)) / length

    def blocked(self, points, bearing, ahead):
        """Is there an obstacle point within ``ahead`` [m] of the rim along ``bearing`` [rad, robot
        frame], in the corridor the body sweeps (its radius plus a little)?"""
        c, s = math.cos(bearing), math.sin(bearing)
        half = self.robot["radius"] * 1.1
        for x, y in points:
            along = x * c + y * s
            across = -x * s + y * c
            if 0.0 < along < self.robot["radius"] + ahead and abs(across) < half:
                return True
        return False

    # --- the modes ------------------------------------------------------------------------------

    def drive(self, x_dot, theta_dot):
        """Wheel speeds for (x_dot, theta_dot), both wheels scaled down together to the limit."""
        r, d, limit = self.robot["wheel_radius"], self.robot["axle_length"], self.robot["max_wheel_speed"]
        left, right = inverse_kinematics(x_dot, theta_dot, r, d)
        scale = max(1.0, abs(left) / limit, abs(right) / limit)
        return [max(-limit, min(limit, left / scale)), max(-limit, min(limit, right / scale))]

    def go_to_goal(self, pose, points):
        rho = self.distance_to_goal(pose)
        alpha = wrap(math.atan2(self.goal[1] - pose[1], self.goal[0] - pose[0]) - pose[2])
        if rho > self.look and self.blocked(points, alpha if abs(alpha) < 0.5 else 0.0, self.look):
            self.start_following(pose)
            return self.follow(pose, points)
        x_dot = min(self.speed, 1.5 * rho) * max(0.0, math.cos(alpha)) ** 2
        return self.drive(x_dot, 3.0 * alpha)

    def start_following(self, pose):
        self.mode = "follow"
        self.hit = (pose[0], pose[1])
        self.hit_distance = self.distance_to_goal(pose)
        self.followed = 0.0

    def follow(self, pose, points):
        """Keep the nearest obstacle point square to the side (−90° for side +1), ``gap`` from the rim."""
        radius, side = self.robot["radius"], self.side
        if self.blocked(points, 0.0, 0.6 * self.gap):  # a wall right ahead: turn away on the spot
            return self.drive(0.0, side * self.turn_rate * 0.6)
        near = [(math.hypot(x, y), math.atan2(y, x)) for x, y in points if math.hypot(x, y) < radius + 3.0 * self.gap]
        if not near:  # lost the obstacle (rounding its end): arc back towards it
            return self.drive(0.5 * self.speed, -side * 0.5 * self.speed / (radius + self.gap))
        distance, bearing = min(near)
        error_angle = wrap(bearing + side * math.pi / 2.0)  # 0 when the obstacle is square to the side
        error_gap = distance - radius - self.gap  # > 0: too far from it
        theta_dot = 2.5 * error_angle - side * 6.0 * error_gap / radius
        x_dot = 0.6 * self.speed * max(0.2, math.cos(error_angle))
        return self.drive(x_dot, max(-self.turn_rate, min(self.turn_rate, theta_dot)))

    def may_leave(self, pose, points):
        """Bug2's rule: on the m-line, nearer the goal than the hit point, and the way to it clear."""
        if self.followed < 4.0 * self.robot["radius"]:
            return False
        if self.off_m_line(pose) > 0.2 * self.robot["radius"]:
            return False
        if self.distance_to_goal(pose) > self.hit_distance - 0.5 * self.robot["radius"]:
            return False
        alpha = wrap(math.atan2(self.goal[1] - pose[1], self.goal[0] - pose[0]) - pose[2])
        return not self.blocked(points, alpha, self.look)

    def step(self, obs):
        pose = obs["pose"]
        if self.start is None:
            self.start = pose
        if self.last is not None:
            self.followed += math.hypot(pose[0] - self.last[0], pose[1] - self.last[1])
        self.last = pose
        if self.gave_up:
            return [0.0, 0.0]
        points = obstacle_points(self.robot, obs)
        if obs["bumped"]:  # touched something the sensors missed: back off, then go round it
            self.backing = max(self.backing, round(0.3 / obs["dt"]))
            if self.mode == "go":
                self.start_following(pose)
        if self.backing > 0:
            self.backing -= 1
            return self.drive(-0.4 * self.speed, self.side * 0.8 * self.turn_rate if self.backing < 3 else 0.0)
        if self.mode == "follow":
            home = math.hypot(pose[0] - self.hit[0], pose[1] - self.hit[1])
            if self.followed > 8.0 * self.robot["radius"] and home < 1.0 * self.robot["radius"]:
                self.gave_up = True  # all the way round and back: no way to the goal
                return [0.0, 0.0]
            if self.may_leave(pose, points):
                self.mode = "go"
            else:
                return self.follow(pose, points)
        return self.go_to_goal(pose, points)
